"""The `endonav` command installed with the wheel and `endonav.train`, endonav's own
trainer from Python."""

import csv
import json
import subprocess
import sys

import pytest

import endonav


def test_the_command_is_the_rust_binarys(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "endonav", "sim", "--cables", "3,-7,-7,-7", "--steps", "5", "--json"],
        capture_output=True, text=True, check=True,
    ).stdout
    report = json.loads(out)
    assert report["steps"] == 5 and report["tendon_values_mm"][0] > 0


def test_bad_input_exits_2_with_its_message():
    proc = subprocess.run(
        [sys.executable, "-m", "endonav", "sim", "--mesh", "/no/robot.msh"],
        capture_output=True, text=True,
    )
    assert proc.returncode == 2
    assert "endonav: mesh /no/robot.msh: cannot read" in proc.stderr


def test_train_runs_endonavs_trainer_and_writes_its_run_folder(tmp_path):
    run = endonav.train(env="pendulum", out=str(tmp_path / "run"), steps=4096, seed=3,
                        config=None, stop_after_updates=2)
    rows = list(csv.DictReader(open(run / "metrics.csv")))
    assert len(rows) == 2
    info = json.loads((run / "run.json").read_text())
    assert info["seed"] == 3
    with pytest.raises(endonav.EndonavError, match="already holds a run") as err:
        endonav.train(env="pendulum", out=str(run), steps=4096)
    assert err.value.code == 2
