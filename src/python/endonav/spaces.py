"""The paper's observation (Eq. 5) and action (Eq. 6) spaces, from the task's settings."""

import numpy as np
from gymnasium import spaces


def observation_space(settings: dict) -> spaces.Box:
    """Eq. 5 as a float32 Box: tip (mm), four tendon values (mm), the last axial motion
    (mm), target (mm), step count. Positions are bounded by how far any point of the robot
    can get from the actuation box (its length plus the insertion range)."""
    p = settings["position_bound_mm"]
    t = settings["tendon_limit_mm"]
    a = settings["insert_step_mm"]
    low = [-p] * 3 + [-t] * 4 + [-a] + [-p] * 3 + [0.0]
    high = [p] * 3 + [t] * 4 + [a] + [p] * 3 + [float(settings["max_steps"])]
    return spaces.Box(np.array(low, np.float32), np.array(high, np.float32), dtype=np.float32)


def action_space() -> spaces.Box:
    """Eq. 6: four tendon increments and one insertion increment, each in [-1, 1]."""
    return spaces.Box(-1.0, 1.0, shape=(5,), dtype=np.float32)


def as_action(action, which: str = "action") -> list:
    """A checked action as a flat list: shape (5,), finite (the simulator clips to [-1, 1])."""
    a = np.asarray(action, dtype=np.float32)
    if a.shape != (5,):
        raise ValueError(
            f"{which} must have shape (5,) (4 tendons, 1 insertion), got {a.shape}"
        )
    return a.tolist()


def episode_seed(rng: np.random.Generator) -> int:
    """The seed of the simulator's episode (its target and noise), drawn from the
    environment's Gymnasium generator."""
    return int(rng.integers(0, 2**63 - 1))


def target_option(options) -> "list | None":
    """The ``target_mm`` of reset's options, checked: three numbers (mm); None without it."""
    unknown = sorted(set(options or {}) - {"target_mm"})
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}: only 'target_mm' is known")
    if not options:
        return None
    t = np.asarray(options["target_mm"], dtype=np.float64)
    if t.shape != (3,):
        raise ValueError(f"target_mm must be (x, y, z) in mm, got shape {t.shape}")
    return t.tolist()
