"""Stable-Baselines3 on endonav: SB3's own environment checker, and a short PPO run with
the paper's settings through the example (two updates)."""

import csv
import json
import subprocess
import sys

import numpy as np
from stable_baselines3.common.env_checker import check_env

import endonav
from endonav.sb3 import SB3VecEnv


def test_sb3s_env_checker_passes():
    check_env(endonav.NavigationEnv(task="free-cylinder"), warn=True)


def test_sb3_vec_env_resets_an_ended_episode_in_the_same_step():
    env = SB3VecEnv(2, max_steps=3)
    env.seed(5)
    first = env.reset()
    for _ in range(3):
        obs, rewards, dones, infos = env.step(np.zeros((2, 5), np.float32))
    assert dones.all()
    assert all(i["TimeLimit.truncated"] for i in infos)
    assert all(i["terminal_observation"][11] == 3 for i in infos)
    assert np.all(obs[:, 11] == 0), "the returned observation is the new episode's"
    env.seed(5)
    assert np.array_equal(env.reset(), first), "seeded resets repeat"


def test_the_example_trains_two_updates(tmp_path):
    out = tmp_path / "sb3"
    subprocess.run([sys.executable, "-m", "endonav.examples.sb3_ppo", "--steps", "4096",
                    "--out", str(out), "--seed", "2"], check=True)
    rows = list(csv.DictReader(open(out / "metrics.csv")))
    assert [int(r["global_step"]) for r in rows] == [2048, 4096]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == 4096 and summary["steps_per_s"] > 0
    assert (out / "model.zip").exists() and (out / "vecnormalize.pkl").exists()
    # endonav's own plotting reads the SB3 run's metrics.csv.
    subprocess.run([sys.executable, "-m", "endonav", "plot", "--metrics",
                    str(out / "metrics.csv"), "--out", str(tmp_path / "sb3.png")], check=True)
    assert (tmp_path / "sb3.png").stat().st_size > 1000
