"""One navigation environment in Gymnasium's ``Env`` shape over the Rust simulator."""

from typing import Optional

import gymnasium as gym
import numpy as np

from ._endonav import EnvBatch
from .spaces import action_space, as_action, episode_seed, observation_space, target_option

RENDER_FPS = 30


class NavigationEnv(gym.Env):
    """The paper's navigation MDP on one simulated robot.

    Keyword arguments: ``task`` (free-cylinder, free-sphere, stomach or stomach-deep),
    ``tolerance_mm`` (default: the task's, 3 / 20 / 5 mm), ``mesh`` (Gmsh MSH 4.1 robot,
    mm), ``stomach`` (OBJ or STL wall, mm), ``action_noise`` (the paper's disturbance,
    percent of the action range, drawn per step from the episode's seed), ``max_steps``
    (default 128), ``render_mode`` (None or "rgb_array") and ``width``/``height`` of
    rendered frames.

    ``info`` holds ``distance_mm``, ``success``, the wall load (``wall_force_n``,
    ``wall_max_force_n``, ``wall_contacts``) and, when the simulation failed, ``error``:
    that step truncates the episode.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS}

    def __init__(
        self,
        task: str = "free-cylinder",
        tolerance_mm: Optional[float] = None,
        mesh: Optional[str] = None,
        stomach: Optional[str] = None,
        action_noise: float = 0.0,
        max_steps: Optional[int] = None,
        render_mode: Optional[str] = None,
        width: int = 640,
        height: int = 480,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self._core = EnvBatch(
            task, 1, tolerance_mm, mesh, stomach, action_noise, max_steps, 1
        )
        self.settings = dict(self._core.settings())
        self.observation_space = observation_space(self.settings)
        self.action_space = action_space()
        self.render_mode = render_mode
        self.width, self.height = int(width), int(height)

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """A new episode from rest. ``options={"target_mm": (x, y, z)}`` replaces the drawn
        target (mm, world frame) with one of your own."""
        super().reset(seed=seed)
        obs, info = self._core.reset(0, episode_seed(self.np_random))
        target = target_option(options)
        if target is not None:
            obs, info = self._core.set_target(0, target)
        return np.array(obs, dtype=np.float32), info

    def step(self, action):
        [(obs, reward, terminated, truncated, info)] = self._core.step(
            [as_action(action)], [None]
        )
        return np.array(obs, dtype=np.float32), float(reward), terminated, truncated, info

    def render(self) -> Optional[np.ndarray]:
        if self.render_mode != "rgb_array":
            return None
        h, w, rgb = self._core.render(0, self.width, self.height)
        return np.frombuffer(rgb, dtype=np.uint8).reshape(h, w, 3).copy()

    def close(self) -> None:
        pass

    def __repr__(self) -> str:
        return f"NavigationEnv(task={self.settings['task']!r})"


