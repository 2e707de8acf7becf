"""Sweeps on a real local Ray cluster (``ray start --head`` on 127.0.0.1): a 2-trial
sweep of 2-update runs, and a trial whose worker is killed being retried and resuming
from its checkpoint."""

import csv
import json
import os
import secrets
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

PORT = 6391
ADDRESS = f"127.0.0.1:{PORT}"


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    ray = str(Path(sys.executable).parent / "ray")
    # Ray clusters require a shared token (token authentication is on by default): one
    # for this cluster, which the sweeps started below inherit.
    token = tmp_path_factory.mktemp("ray") / "auth_token"
    token.write_text(secrets.token_hex(32))
    os.environ["RAY_AUTH_TOKEN_PATH"] = str(token)
    subprocess.run([ray, "start", "--head", "--num-cpus", "2", "--node-ip-address", "127.0.0.1",
                    "--port", str(PORT), "--include-dashboard", "false",
                    "--disable-usage-stats"], check=True, capture_output=True)
    yield ADDRESS
    subprocess.run([ray, "stop", "--force"], capture_output=True)


def write_sweep(tmp_path: Path, **fields) -> Path:
    lines = [f"{k} = {json.dumps(v)}" for k, v in fields.items()]
    path = tmp_path / "sweep.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def rows(path: Path) -> list:
    return list(csv.DictReader(open(path))) if path.exists() else []


def test_a_two_trial_sweep_writes_both_runs_and_the_summary(cluster, tmp_path):
    sweep = write_sweep(tmp_path, name="two", out="out", trainer="endonav",
                        env="free-cylinder", steps=40960, seeds=[1, 2], stop_after_updates=2)
    subprocess.run([sys.executable, "-m", "endonav.sweep", "--config", str(sweep),
                    "--address", cluster], check=True, timeout=600)
    out = tmp_path / "out"
    for seed in (1, 2):
        metrics = rows(out / f"seed{seed}" / "metrics.csv")
        assert [r["update"] for r in metrics] == ["1", "2"]
        assert json.loads((out / f"seed{seed}" / "run.json").read_text())["seed"] == seed
    summary = rows(out / "summary.csv")
    assert sorted(r["trial"] for r in summary) == ["seed1", "seed2"]
    assert all(r["updates"] == "2" for r in summary)
    assert (out / "summary.png").stat().st_size > 1000


def test_a_killed_worker_is_retried_and_resumes_from_its_checkpoint(cluster, tmp_path):
    updates = 5
    sweep = write_sweep(tmp_path, name="kill", out="out", trainer="endonav",
                        env="free-cylinder", steps=2048 * updates, seeds=[3], max_failures=2)
    proc = subprocess.Popen([sys.executable, "-m", "endonav.sweep", "--config", str(sweep),
                             "--address", cluster])
    run = tmp_path / "out" / "seed3"
    deadline = time.time() + 300
    while len(rows(run / "metrics.csv")) < 2:
        assert time.time() < deadline and proc.poll() is None, "the trial never got going"
        time.sleep(1)
    pid = int((tmp_path / "out" / "seed3.worker.pid").read_text())
    os.kill(pid, signal.SIGKILL)
    assert proc.wait(timeout=600) == 0
    metrics = rows(run / "metrics.csv")
    assert [int(r["update"]) for r in metrics] == list(range(1, updates + 1))
    info = json.loads((run / "run.json").read_text())
    assert len(info["resumed"]) >= 1, "the retry resumed the run folder"
    summary = rows(tmp_path / "out" / "summary.csv")
    assert summary[0]["resumes"] != "0" and summary[0]["updates"] == str(updates)
    new_pid = int((tmp_path / "out" / "seed3.worker.pid").read_text())
    assert new_pid != pid
