"""The vector environment against Gymnasium's own SyncVectorEnv over the same
environments and seeds: the same observations, rewards, ends and infos at every step,
through many autoresets (NEXT_STEP), and the same results on one thread as on several."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import endonav

N = 4
# Short episodes and a tolerance some steps reach, so that episodes end by termination
# and by truncation many times in a short test.
KWARGS = {"max_steps": 7, "tolerance_mm": 40.0, "action_noise": 15.0}


def sync_reference(env_id):
    return SyncVectorEnv(
        [lambda: gym.make(env_id, **KWARGS) for _ in range(N)],
        autoreset_mode=AutoresetMode.NEXT_STEP,
    )


def same_infos(a, b):
    assert set(a) == set(b)
    for key in a:
        assert np.array_equal(a[key], b[key]), key


@pytest.mark.parametrize("env_id", ["endonav/FreeCylinder-v0", "endonav/Stomach-v0"])
def test_steps_exactly_as_sync_vector_env(env_id):
    ours = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", **KWARGS)
    assert isinstance(ours.unwrapped, endonav.NavigationVecEnv)
    ref = sync_reference(env_id)
    assert ours.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert ours.single_observation_space == ref.single_observation_space
    assert ours.action_space == ref.action_space
    obs_a, info_a = ours.reset(seed=11)
    obs_b, info_b = ref.reset(seed=11)
    assert np.array_equal(obs_a, obs_b)
    same_infos(info_a, info_b)
    rng = np.random.default_rng(3)
    ends = terminations = 0
    for step in range(60):
        if step == 30:
            # A reset without a seed mid-run continues each environment's generator.
            obs_a, info_a = ours.reset()
            obs_b, info_b = ref.reset()
            assert np.array_equal(obs_a, obs_b)
        actions = rng.uniform(-1, 1, (N, 5)).astype(np.float32)
        a = ours.step(actions)
        b = ref.step(actions)
        for x, y, name in zip(a[:4], b[:4], ["obs", "reward", "terminated", "truncated"]):
            assert x.dtype == y.dtype and np.array_equal(x, y), f"{name} at step {step}"
        same_infos(a[4], b[4])
        ends += int(np.sum(a[2] | a[3]))
        terminations += int(np.sum(a[2]))
    assert ends >= 2 * N and terminations > 0, "the test must cross autoresets of both kinds"
    ours.close()
    ref.close()


def test_thread_count_does_not_change_the_results():
    runs = []
    for threads in (1, 3):
        env = endonav.NavigationVecEnv(N, task="free-sphere", threads=threads, **KWARGS)
        env.reset(seed=4)
        rng = np.random.default_rng(0)
        out = [env.step(rng.uniform(-1, 1, (N, 5)))[0] for _ in range(12)]
        runs.append(np.stack(out))
    assert np.array_equal(runs[0], runs[1])


def test_bad_batches_raise():
    env = endonav.NavigationVecEnv(2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 5\)"):
        env.step(np.zeros((3, 5)))
    bad = np.zeros((2, 5))
    bad[1, 4] = np.nan
    with pytest.raises(ValueError, match=r"action of environment 1\[4\] is NaN"):
        env.step(bad)
    with pytest.raises(ValueError, match="reset got 3 seeds for 2 environments"):
        env.reset(seed=[1, 2, 3])
