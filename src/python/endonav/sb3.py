"""Stable-Baselines3 on endonav: :class:`SB3VecEnv` is SB3's ``VecEnv`` over N simulators
stepped on Rust threads (SB3's own rule: an environment that ends is reset in the same
step, its last observation in ``info["terminal_observation"]``, a time limit marked by
``info["TimeLimit.truncated"]``), and :class:`MetricsCallback` writes endonav's
``metrics.csv`` (one row per update, the schema of ``endonav train``), so SB3 runs plot
and compare with ``endonav plot`` like endonav's own.

Needs ``pip install "endonav[sb3]"`` (stable-baselines3 and torch).
"""

import csv
import time
from pathlib import Path
from typing import Optional

import numpy as np
from gymnasium.utils import seeding

try:
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv
except ImportError as e:  # shown to users without the extra
    raise ImportError(f"endonav.sb3 needs Stable-Baselines3 ({e}): pip install \"endonav[sb3]\"") from e

from ._endonav import EnvBatch
from .spaces import action_space, as_action, episode_seed, observation_space

# endonav train's metrics.csv columns (rl::metrics::UpdateMetrics).
METRICS_COLUMNS = [
    "update", "global_step", "episodes", "wall_s", "episodic_return", "episodic_length",
    "success_rate", "final_distance_mm", "learning_rate", "value_loss", "policy_loss",
    "entropy", "old_approx_kl", "approx_kl", "clipfrac", "explained_variance", "SPS",
    "sim_errors",
]


class SB3VecEnv(VecEnv):
    """``num_envs`` environments of ``task``; the keyword arguments are
    :class:`endonav.NavigationEnv`'s, plus ``threads`` (0: all cores)."""

    def __init__(self, num_envs: int, task: str = "free-cylinder", tolerance_mm=None,
                 mesh=None, stomach=None, action_noise: float = 0.0, max_steps=None,
                 threads: int = 0):
        self._core = EnvBatch(task, int(num_envs), tolerance_mm, mesh, stomach,
                              action_noise, max_steps, threads)
        self.settings = dict(self._core.settings())
        self.render_mode = None
        super().__init__(int(num_envs), observation_space(self.settings), action_space())
        self._rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        self._actions: Optional[np.ndarray] = None
        self._returns = np.zeros(self.num_envs)
        self._lengths = np.zeros(self.num_envs, dtype=np.int64)

    def _reset_one(self, i: int) -> np.ndarray:
        self._returns[i], self._lengths[i] = 0.0, 0
        obs, _ = self._core.reset(i, episode_seed(self._rngs[i]))
        return np.asarray(obs, np.float32)

    def reset(self) -> np.ndarray:
        for i in range(self.num_envs):
            if self._seeds[i] is not None:
                self._rngs[i] = seeding.np_random(self._seeds[i])[0]
        self._reset_seeds()
        return np.stack([self._reset_one(i) for i in range(self.num_envs)])

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, 5)

    def step_wait(self):
        actions = [as_action(a, f"action of environment {i}") for i, a in enumerate(self._actions)]
        results = self._core.step(actions, [None] * self.num_envs)
        observations = np.zeros((self.num_envs, 12), np.float32)
        rewards = np.zeros(self.num_envs, np.float32)
        dones = np.zeros(self.num_envs, bool)
        infos = []
        for i, (obs, reward, terminated, truncated, info) in enumerate(results):
            info = dict(info)
            observations[i] = obs
            rewards[i] = reward
            self._returns[i] += reward
            self._lengths[i] += 1
            if terminated or truncated:
                dones[i] = True
                info["terminal_observation"] = np.asarray(obs, np.float32)
                info["TimeLimit.truncated"] = truncated and not terminated
                info["episode"] = {"r": float(self._returns[i]), "l": int(self._lengths[i])}
                observations[i] = self._reset_one(i)
            infos.append(info)
        return observations, rewards, dones, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name, indices=None):
        return [getattr(self, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name, value, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        raise AttributeError(f"SB3VecEnv has no per-environment method {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._get_indices(indices))


class MetricsCallback(BaseCallback):
    """Writes ``metrics.csv`` in endonav's schema: one row per PPO update, with the
    episodes that ended during its rollout and the losses SB3 logged for it."""

    def __init__(self, path: Path):
        super().__init__()
        self.path = Path(path)
        self.rows = 0
        self.episodes = 0
        self._ended: list = []
        self._start = time.perf_counter()
        self._rollout_steps = 0

    def _on_training_start(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "w", newline="") as f:
            csv.writer(f).writerow(METRICS_COLUMNS)
        self._start = time.perf_counter()

    def _on_step(self) -> bool:
        for done, info in zip(self.locals["dones"], self.locals["infos"]):
            if done:
                self._ended.append(info)
        return True

    def _on_rollout_start(self) -> None:
        # SB3 trains after a rollout: its losses are logged when the next one starts.
        if self.num_timesteps > 0:
            self._write_row()

    def _on_training_end(self) -> None:
        self._write_row()

    def _write_row(self) -> None:
        logged = self.model.logger.name_to_value
        ended, self._ended = self._ended, []
        self.episodes += len(ended)
        wall_s = time.perf_counter() - self._start
        mean = lambda xs: float(np.mean(xs)) if xs else float("nan")  # noqa: E731
        self.rows += 1
        row = {
            "update": self.rows,
            "global_step": self.num_timesteps,
            "episodes": self.episodes,
            "wall_s": round(wall_s, 3),
            "episodic_return": mean([i["episode"]["r"] for i in ended]),
            "episodic_length": mean([i["episode"]["l"] for i in ended]),
            "success_rate": mean([float(i.get("success", False)) for i in ended]),
            "final_distance_mm": mean([i["distance_mm"] for i in ended]),
            "learning_rate": logged.get("train/learning_rate", float("nan")),
            "value_loss": logged.get("train/value_loss", float("nan")),
            "policy_loss": logged.get("train/policy_gradient_loss", float("nan")),
            "entropy": -logged.get("train/entropy_loss", float("nan")),
            "old_approx_kl": float("nan"),
            "approx_kl": logged.get("train/approx_kl", float("nan")),
            "clipfrac": logged.get("train/clip_fraction", float("nan")),
            "explained_variance": logged.get("train/explained_variance", float("nan")),
            "SPS": round(self.num_timesteps / max(wall_s, 1e-9), 1),
            "sim_errors": sum(1 for i in ended if "error" in i),
        }
        with open(self.path, "a", newline="") as f:
            csv.writer(f).writerow([row[c] for c in METRICS_COLUMNS])
