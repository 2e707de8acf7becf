"""N navigation environments as one Gymnasium ``VectorEnv``, stepped on Rust threads with
the GIL released.

It behaves exactly as ``gymnasium.vector.SyncVectorEnv`` over N :class:`NavigationEnv`
with the same seeds (``tests/python/test_vector.py`` checks it step for step): the
NEXT_STEP autoreset rule (the step after an episode ends resets that environment, with
reward 0, and returns its first observation), ``reset(seed=s)`` seeding environment i
with ``s + i``, and infos batched with their ``_key`` masks.
"""

from typing import Optional

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._endonav import EnvBatch
from .envs import RENDER_FPS
from .spaces import action_space, as_action, episode_seed, observation_space, target_option


class NavigationVecEnv(VectorEnv):
    """``num_envs`` environments of one task; the other keyword arguments are
    :class:`NavigationEnv`'s, plus ``threads`` (0: all cores)."""

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": RENDER_FPS,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int,
        task: str = "free-cylinder",
        tolerance_mm: Optional[float] = None,
        mesh: Optional[str] = None,
        stomach: Optional[str] = None,
        action_noise: float = 0.0,
        max_steps: Optional[int] = None,
        render_mode: Optional[str] = None,
        width: int = 640,
        height: int = 480,
        threads: int = 0,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self._core = EnvBatch(
            task, int(num_envs), tolerance_mm, mesh, stomach, action_noise, max_steps, threads
        )
        self.settings = dict(self._core.settings())
        self.num_envs = int(num_envs)
        self.single_observation_space = observation_space(self.settings)
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = render_mode
        self.width, self.height = int(width), int(height)
        self._rngs: list = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)

    def _rng(self, i: int, seed: Optional[int] = None) -> np.random.Generator:
        # As gymnasium.Env.reset: a seed replaces the generator; otherwise the first use
        # makes an unseeded one.
        if seed is not None or self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random(seed)
        return self._rngs[i]

    def reset(self, *, seed=None, options: Optional[dict] = None):
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(
                    f"reset got {len(seeds)} seeds for {self.num_envs} environments"
                )
        target = target_option(options)
        observations, infos = [], {}
        for i, s in enumerate(seeds):
            obs, info = self._core.reset(i, episode_seed(self._rng(i, s)))
            if target is not None:
                obs, info = self._core.set_target(i, target)
            observations.append(obs)
            infos = self._add_info(infos, info, i)
        self._autoreset[:] = False
        return np.array(observations, dtype=np.float32), infos

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.float32)
        if actions.shape != (self.num_envs, 5):
            raise ValueError(
                f"actions must have shape ({self.num_envs}, 5), got {actions.shape}"
            )
        reset_seeds = [
            episode_seed(self._rng(i)) if self._autoreset[i] else None
            for i in range(self.num_envs)
        ]
        checked = [as_action(a, f"action of environment {i}") for i, a in enumerate(actions)]
        results = self._core.step(checked, reset_seeds)
        observations = np.array([r[0] for r in results], dtype=np.float32)
        rewards = np.array([r[1] for r in results], dtype=np.float64)
        terminations = np.array([r[2] for r in results], dtype=np.bool_)
        truncations = np.array([r[3] for r in results], dtype=np.bool_)
        infos = {}
        for i, r in enumerate(results):
            infos = self._add_info(infos, r[4], i)
        self._autoreset = np.logical_or(terminations, truncations)
        return observations, rewards, terminations, truncations, infos

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        frames = []
        for i in range(self.num_envs):
            h, w, rgb = self._core.render(i, self.width, self.height)
            frames.append(np.frombuffer(rgb, dtype=np.uint8).reshape(h, w, 3).copy())
        return tuple(frames)

    def close_extras(self, **kwargs) -> None:
        pass
