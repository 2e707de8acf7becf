"""Stable-Baselines3 PPO with the paper's settings on endonav/FreeCylinder-v0.

    python -m endonav.examples.sb3_ppo --steps 1200000 --out runs/sb3-pi1 --seed 1

The settings are those endonav's own trainer uses for π1 (assets/configs/navigation.toml
over rl::PpoConfig's defaults): 8 environments × 256 steps per rollout, minibatch 512,
10 epochs, learning rate 3e-4 annealed linearly to 0, γ 0.99, λ 0.95, clip 0.2, no entropy
bonus, value coefficient 0.5, gradient norm 0.5, actor 128-64 and critic 256-256 with tanh,
initial log std -0.5, observations and rewards normalised (VecNormalize). The run folder
gets endonav's ``metrics.csv`` (``endonav plot --metrics`` draws it), ``model.zip``,
``vecnormalize.pkl`` and ``summary.json`` (steps, wall time, environment steps/s).

Measured on the 2-core development machine at commit 121482b, one run each, 16 384 steps
(the last two commands of tests/python/heavy.sh): this example 202.5 environment steps/s,
``endonav train`` with the same settings 278.3 steps/s. Both step the simulators on Rust
threads; the difference is the PPO update (torch against burn).
"""

import argparse
import json
import time
from pathlib import Path

try:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize
except ImportError as e:  # shown to users without the extra
    raise SystemExit(f"this example needs Stable-Baselines3 and torch ({e}): pip install \"endonav[sb3]\"") from e

from endonav.sb3 import MetricsCallback, SB3VecEnv


def paper_ppo(env, seed: int, learning_rate: float = 3e-4) -> PPO:
    """PPO with the paper's settings (see the module docs)."""
    return PPO(
        "MlpPolicy",
        env,
        learning_rate=lambda progress: learning_rate * progress,
        n_steps=256,
        batch_size=512,
        n_epochs=10,
        gamma=0.99,
        gae_lambda=0.95,
        clip_range=0.2,
        ent_coef=0.0,
        vf_coef=0.5,
        max_grad_norm=0.5,
        policy_kwargs={
            "net_arch": {"pi": [128, 64], "vf": [256, 256]},
            "activation_fn": torch.nn.Tanh,
            "log_std_init": -0.5,
        },
        seed=seed,
        device="cpu",
        verbose=0,
    )


def train(steps: int, out: Path, seed: int = 1, envs: int = 8, threads: int = 0,
          task: str = "free-cylinder", tolerance_mm=None, learning_rate: float = 3e-4) -> dict:
    """Trains and writes the run folder; returns the summary."""
    out.mkdir(parents=True, exist_ok=True)
    venv = SB3VecEnv(envs, task=task, tolerance_mm=tolerance_mm, threads=threads)
    venv.seed(seed)
    env = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=0.99)
    model = paper_ppo(env, seed, learning_rate)
    callback = MetricsCallback(out / "metrics.csv")
    start = time.perf_counter()
    model.learn(total_timesteps=steps, callback=callback, log_interval=None)
    wall_s = time.perf_counter() - start
    model.save(out / "model.zip")
    env.save(str(out / "vecnormalize.pkl"))
    summary = {
        "trainer": "stable-baselines3 PPO",
        "task": task,
        "seed": seed,
        "envs": envs,
        "steps": int(model.num_timesteps),
        "updates": callback.rows,
        "wall_s": round(wall_s, 2),
        "steps_per_s": round(model.num_timesteps / wall_s, 1),
        "torch_threads": torch.get_num_threads(),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=1_200_000, help="environment steps")
    p.add_argument("--out", type=Path, default=Path("runs/sb3-free-cylinder"))
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--envs", type=int, default=8)
    p.add_argument("--threads", type=int, default=0, help="simulator threads (0: all cores)")
    p.add_argument("--env", default="free-cylinder", help="free-cylinder, free-sphere, stomach or stomach-deep")
    p.add_argument("--tolerance-mm", type=float, default=None)
    p.add_argument("--learning-rate", type=float, default=3e-4, help="annealed linearly to 0")
    a = p.parse_args()
    if a.steps < 1:
        p.error("--steps must be at least 1")
    summary = train(a.steps, a.out, a.seed, a.envs, a.threads, a.env, a.tolerance_mm,
                    a.learning_rate)
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
