#!/usr/bin/env bash
# The Python tests that need torch: Stable-Baselines3 on endonav and Ray Tune sweeps on a
# real local Ray cluster. torch from PyPI brings gigabytes of GPU libraries, so these are
# not in .ci/run. From a fresh virtual environment:
#   tests/python/heavy.sh [VENV]      (default: a new one under a temporary folder)
# It installs the package with its sb3 and ray extras, runs every binding test (none may
# be skipped), then measures SB3's and endonav's trainer steps/s in one run.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv="${1:-$(mktemp -d)/venv}"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q ".[test,sb3,ray]"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
chmod 0700 "$XDG_RUNTIME_DIR"
root="$PWD"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
ENDONAV_NO_SKIP=1 "$venv/bin/python" -m pytest "$root/tests/python" -q -p no:cacheprovider
echo "== environment steps/s, one run each on this machine: SB3 PPO and endonav train (8 envs, 16384 steps)"
"$venv/bin/python" -m endonav.examples.sb3_ppo --steps 16384 --out "$work/sb3" --seed 1 | grep -E '"steps_per_s"|"wall_s"'
"$venv/bin/endonav" train --env free-cylinder --config "$root/assets/configs/navigation.toml" --out "$work/endonav" --steps 16384 --seed 1 >/dev/null
python3 -c "import csv,sys; r=list(csv.DictReader(open(sys.argv[1]))); print('endonav train: wall_s', r[-1]['wall_s'], 'steps_per_s', round(int(r[-1]['global_step'])/float(r[-1]['wall_s']),1))" "$work/endonav/metrics.csv"
