"""endonav: a tendon-driven flexible robotic endoscope simulated with FEM, as Gymnasium
environments.

Importing the package registers the paper's three environments, the Fig. 8 band and the
stomach task that can be won:

- ``endonav/FreeCylinder-v0``: targets on the side of a cylinder reachable by bending (E_f1);
- ``endonav/FreeSphere-v0``: targets in a ball holding the Fig. 8 circle (E_f2);
- ``endonav/Stomach-v0``: targets on the reachable stomach wall, with contact (E_s);
- ``endonav/FreeCircle-v0``: targets on a band about the 40 mm circle at z = -108 mm that
  the Fig. 8 policy traces, 2 mm tolerance (every ``reset`` starts at rest: ``endonav
  train`` chains its episodes, Gymnasium's do not);
- ``endonav/StomachDeep-v0``: the stomach with insertion up to 200 mm, into the body of the
  stomach, and targets the body's radius plus 1 mm off the reachable wall.

Each takes ``tolerance_mm``, ``mesh`` (a Gmsh MSH 4.1 robot, mm), ``stomach`` (an OBJ or
STL wall, mm; the stomach environments only), ``action_noise`` (percent), ``max_steps`` and
``render_mode="rgb_array"``. ``gymnasium.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")`` gives :class:`NavigationVecEnv`, which steps
the N simulators on Rust threads with the GIL released.

:func:`train` runs endonav's own PPO trainer (the ``endonav train`` command, also
installed as the ``endonav`` command).
"""

from ._endonav import OBSERVATION_LAYOUT, __version__
from .envs import NavigationEnv
from .training import EndonavError, run_command, train
from .vector import NavigationVecEnv

TASKS = {
    "endonav/FreeCylinder-v0": "free-cylinder",
    "endonav/FreeSphere-v0": "free-sphere",
    "endonav/Stomach-v0": "stomach",
    "endonav/FreeCircle-v0": "free-circle",
    "endonav/StomachDeep-v0": "stomach-deep",
}


def _register() -> None:
    import gymnasium

    for env_id, task in TASKS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="endonav.envs:NavigationEnv",
            vector_entry_point="endonav.vector:NavigationVecEnv",
            kwargs={"task": task},
        )


_register()

__all__ = [
    "OBSERVATION_LAYOUT",
    "TASKS",
    "EndonavError",
    "NavigationEnv",
    "NavigationVecEnv",
    "__version__",
    "run_command",
    "train",
]
