"""The four registered environments under Gymnasium's own checker, and what a user relies
on besides: seeded episodes, the info keys, the task's options (a Gmsh robot, a stomach
wall, action noise) and Python exceptions with the command line's messages."""

import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import endonav

ENV_IDS = list(endonav.TASKS)
SHIPPED_STOMACH = str(Path(__file__).resolve().parents[2] / "assets/stomach/stomach.obj")


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_env_checker_passes_without_warnings(env_id):
    env = gym.make(env_id, render_mode="rgb_array", width=96, height=64)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (64, 96, 3) and frame.dtype == np.uint8
    # The robot and the scene are drawn: the frame is not one flat colour.
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10
    env.close()


def test_spaces_are_the_papers():
    env = gym.make("endonav/FreeCylinder-v0")
    assert env.observation_space.shape == (12,) and env.observation_space.dtype == np.float32
    assert env.action_space.shape == (5,) and env.action_space.dtype == np.float32
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    # Tendon values are clamped to [-7, 7] mm (the paper), the step count to 128.
    assert np.all(env.observation_space.high[3:7] == 7.0)
    assert env.observation_space.high[11] == 128


def rollout(env, seed, steps=40, action_seed=0):
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 5))
        out.append(np.append(obs, reward))
        if terminated or truncated:
            break
    return np.concatenate(out)


def test_a_seed_gives_the_same_episode_and_another_seed_another_target():
    env = gym.make("endonav/FreeSphere-v0")
    a, b = rollout(env, 5), rollout(env, 5)
    assert np.array_equal(a, b)
    _, info5 = env.reset(seed=5)
    obs6, _ = env.reset(seed=6)
    obs5, _ = env.reset(seed=5)
    assert not np.array_equal(obs5[8:11], obs6[8:11]), "the target is drawn from the seed"


def test_free_circle_targets_lie_on_the_band_about_the_fig8_circle():
    # The band the Fig. 8 policy trains on: radius 40 mm, z in [-112, -104] mm (the docs).
    env = gym.make("endonav/FreeCircle-v0")
    heights = []
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        x, y, z = obs[8:11]
        assert np.hypot(x, y) == pytest.approx(40.0, abs=1e-3)
        assert -112.0 - 1e-3 <= z <= -104.0 + 1e-3
        heights.append(z)
    assert np.ptp(heights) > 2.0, "targets are spread over the band's height"


def test_info_reports_distance_success_and_wall_load():
    env = gym.make("endonav/Stomach-v0")
    obs, info = env.reset(seed=2)
    tip, target = obs[0:3], obs[8:11]
    assert info["distance_mm"] == pytest.approx(np.linalg.norm(tip - target), abs=1e-3)
    assert set(info) >= {"distance_mm", "success", "wall_force_n", "wall_max_force_n", "wall_contacts"}
    assert "error" not in info
    assert info["wall_force_n"] == 0.0 and not info["success"]


def test_a_large_tolerance_is_reached_and_terminates():
    # Every target of E_f1 lies within 75 mm of the straight tip at (0, 0, -120) mm
    # (radius 25 mm, z in [-190, -115] mm): with a 200 mm tolerance the first step succeeds.
    env = gym.make("endonav/FreeCylinder-v0", tolerance_mm=200.0)
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(np.zeros(5, np.float32))
    assert terminated and not truncated and info["success"]
    # Rf - mu1 * d - mu2 * 1 (Eq. 7).
    assert reward == pytest.approx(1000 - 8 * info["distance_mm"] - 1, abs=1e-6)


def test_max_steps_truncates():
    env = gym.make("endonav/FreeCylinder-v0", max_steps=3, tolerance_mm=0.01)
    env.reset(seed=0)
    flags = [env.step(np.zeros(5))[3] for _ in range(3)]
    assert flags == [False, False, True]


def test_action_noise_changes_the_motion_and_is_seeded():
    quiet = rollout(gym.make("endonav/FreeCylinder-v0"), 1, steps=10)
    noisy = gym.make("endonav/FreeCylinder-v0", action_noise=30.0)
    a, b = rollout(noisy, 1, steps=10), rollout(noisy, 1, steps=10)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, quiet)


def test_a_gmsh_robot_replaces_the_generated_one(root):
    mesh = root / "tests/fixtures/gmsh_robot_groups.msh"
    env = gym.make("endonav/FreeCylinder-v0", mesh=str(mesh))
    obs, _ = env.reset(seed=0)
    # The fixture's robot hangs 120 mm below the box, as the generated one does.
    assert obs[2] == pytest.approx(-120.0, abs=0.5)
    for _ in range(20):
        obs, *_ = env.step(np.array([1, 0, -1, 0, 0], np.float32))
    assert abs(obs[0]) > 1.0, "the tendons bend the loaded robot"


def test_a_stomach_file_is_used(root):
    wall = root / "assets/stomach/stomach.obj"
    env = gym.make("endonav/Stomach-v0", stomach=str(wall))
    obs, info = env.reset(seed=0)
    assert info["distance_mm"] > 0


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"mesh": "/no/such/robot.msh"}, FileNotFoundError, "mesh /no/such/robot.msh: cannot read"),
        ({"stomach": SHIPPED_STOMACH}, ValueError, "--stomach only applies to --env stomach"),
        ({"tolerance_mm": -1.0}, ValueError, "tolerance must be positive"),
        ({"action_noise": 150.0}, ValueError, "action_noise must be a percentage"),
        ({"render_mode": "ansi"}, ValueError, "render_mode must be None or 'rgb_array'"),
        ({"colour": "red"}, TypeError, "colour"),
    ],
)
def test_bad_options_raise_with_the_command_lines_message(kwargs, error, message):
    with pytest.raises(error, match=message.replace("(", r"\(")):
        gym.make("endonav/FreeCylinder-v0", **kwargs)


def test_a_missing_or_damaged_file_raises_the_loaders_message(root):
    with pytest.raises(FileNotFoundError, match="cannot read /no/wall.stl"):
        gym.make("endonav/Stomach-v0", stomach="/no/wall.stl")
    bad = root / "tests/fixtures/bad_version.msh"
    with pytest.raises(ValueError, match="MSH version 5.0 is not supported"):
        gym.make("endonav/FreeCylinder-v0", mesh=str(bad))
    with pytest.raises(ValueError, match="unknown task 'pendulum'"):
        endonav.NavigationEnv(task="pendulum")


@pytest.mark.parametrize(
    "action, message",
    [
        (np.zeros(4), r"action must have shape \(5,\)"),
        (np.zeros((1, 5)), r"action must have shape \(5,\)"),
        ([0, 0, np.nan, 0, 0], r"action\[2\] is NaN"),
        ([0, 0, 0, np.inf, 0], r"action\[3\] is inf"),
    ],
)
def test_bad_actions_raise_and_leave_the_episode_running(action, message):
    env = endonav.NavigationEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)
    obs, *_ = env.step(np.zeros(5))
    assert obs[11] == 1, "the refused action was not applied"


def test_reset_can_set_the_target_and_refuses_bad_options():
    env = gym.make("endonav/FreeCylinder-v0")
    obs, info = env.reset(seed=0, options={"target_mm": [10.0, -5.0, -140.0]})
    assert np.allclose(obs[8:11], [10.0, -5.0, -140.0])
    assert info["distance_mm"] == pytest.approx(np.linalg.norm(obs[0:3] - obs[8:11]), abs=1e-3)
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"goal": 1})
    with pytest.raises(ValueError, match=r"target_mm must be \(x, y, z\)"):
        env.reset(options={"target_mm": [1, 2]})
    with pytest.raises(ValueError, match="finite"):
        env.reset(options={"target_mm": [1, 2, float("nan")]})
