# An example `ray up` cluster of machines you already have (Ray's "local" provider): the
# head and the workers each get this repository and the package with its ray extra.
#   ray up assets/configs/ray-cluster.yaml
#   ray attach assets/configs/ray-cluster.yaml -- \
#     "cd ~/endonav && ~/endonav-venv/bin/python -m endonav.sweep --config assets/configs/sweep.toml --address auto"
# The sweep's `out` folder must be on storage every node sees (NFS here): a retried trial
# resumes from its run folder's checkpoint, which may be on another node.
cluster_name: endonav
provider:
  type: local
  head_ip: 10.0.0.10
  worker_ips: [10.0.0.11, 10.0.0.12]
auth:
  ssh_user: endonav
  ssh_private_key: ~/.ssh/id_ed25519
file_mounts:
  "~/endonav": "."
  # Ray's token authentication: the same token on every node (`ray get-auth-token --generate`).
  "~/.ray/auth_token": "~/.ray/auth_token"
setup_commands:
  - sudo apt-get install -y -qq python3-venv mesa-vulkan-drivers curl build-essential
  - command -v cargo || (curl -sSf https://sh.rustup.rs | sh -s -- -y)
  - python3 -m venv ~/endonav-venv && cd ~/endonav && . ~/.cargo/env && ~/endonav-venv/bin/pip install -q ".[ray]"
  # The runs folder on shared storage (adapt to your NFS server).
  - mkdir -p ~/endonav/runs && (mountpoint -q ~/endonav/runs || sudo mount -t nfs 10.0.0.10:/srv/endonav-runs ~/endonav/runs)
head_start_ray_commands:
  - ~/endonav-venv/bin/ray stop
  - ~/endonav-venv/bin/ray start --head --port=6379 --autoscaling-config=~/ray_bootstrap_config.yaml
worker_start_ray_commands:
  - ~/endonav-venv/bin/ray stop
  - ~/endonav-venv/bin/ray start --address=$RAY_HEAD_IP:6379
