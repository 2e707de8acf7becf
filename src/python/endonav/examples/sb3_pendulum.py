"""Stable-Baselines3 PPO on Gymnasium's Pendulum-v1 with RL-Zoo's tuned hyperparameters:
the reference endonav's own Pendulum check (``assets/configs/pendulum.toml``) is held to.

    python -m endonav.examples.sb3_pendulum --seeds 0,1,2,3,4
    python -m endonav.examples.sb3_pendulum --n-steps 512 --learning-rate 7e-4  # endonav's

For each seed it trains 100 000 steps (4 environments × 1024 steps a rollout, 10 epochs,
minibatch 64, γ 0.9, λ 0.95, lr 1e-3, clip 0.2, gSDE resampled every 4 steps, SB3's 64-64
networks) and prints the first step count at which a rollout's episodes average above
−400 and above −200: the measure endonav's Pendulum table in ``cargo doc`` (``endonav::rl``)
uses. One torch thread per run. ``--n-steps`` and ``--learning-rate`` change the two values
endonav's ``pendulum.toml`` retunes, so SB3 can be measured with them too.
"""

import argparse

import numpy as np

try:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
except ImportError as e:  # shown to users without the extra
    raise SystemExit(f"this example needs Stable-Baselines3 and torch ({e}): pip install \"endonav[sb3]\"") from e


class RolloutReturns(BaseCallback):
    """The mean return of the episodes that ended in each rollout, with its step count."""

    def __init__(self):
        super().__init__()
        self.ended: list = []
        self.rows: list = []

    def _on_step(self) -> bool:
        self.ended += [i["episode"]["r"] for i in self.locals["infos"] if "episode" in i]
        return True

    def _on_rollout_end(self) -> None:
        mean = float(np.mean(self.ended)) if self.ended else float("nan")
        self.rows.append((self.num_timesteps, mean))
        self.ended = []


def run(seed: int, steps: int = 100_000, n_steps: int = 1024, learning_rate: float = 1e-3) -> dict:
    """One seed: the steps to −400 and −200 (None if never) and the last rollout's mean."""
    torch.set_num_threads(1)
    env = make_vec_env("Pendulum-v1", n_envs=4, seed=seed)
    model = PPO("MlpPolicy", env, n_steps=n_steps, batch_size=64, gae_lambda=0.95, gamma=0.9,
                n_epochs=10, ent_coef=0.0, learning_rate=learning_rate, clip_range=0.2, use_sde=True,
                sde_sample_freq=4, seed=seed, device="cpu", verbose=0)
    returns = RolloutReturns()
    model.learn(total_timesteps=steps, callback=returns)
    first = lambda threshold: next((s for s, r in returns.rows if r > threshold), None)  # noqa: E731
    return {"seed": seed, "to_400": first(-400), "to_200": first(-200), "last": returns.rows[-1][1]}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", default="0,1,2,3,4", help="comma-separated seeds")
    p.add_argument("--steps", type=int, default=100_000)
    p.add_argument("--n-steps", type=int, default=1024, help="steps per environment a rollout")
    p.add_argument("--learning-rate", type=float, default=1e-3)
    a = p.parse_args()
    results = [run(int(s), a.steps, a.n_steps, a.learning_rate) for s in a.seeds.split(",")]
    for r in results:
        print(f"seed {r['seed']}: to -400 {r['to_400']}, to -200 {r['to_200']}, last {r['last']:.0f}")
    reached = sorted(r["to_200"] for r in results if r["to_200"] is not None)
    if reached:
        print(f"to -200: median {reached[len(reached) // 2]} of the {len(reached)} seeds that got there")


if __name__ == "__main__":
    main()
