"""Sweeps of training runs as Ray Tune trials: a grid of seeds × settings, each trial one
run folder of endonav's trainer (or of Stable-Baselines3), collected into one table and
one plot.

    python -m endonav.sweep --config assets/configs/sweep.toml [--address auto]

The TOML file (see ``assets/configs/sweep.toml``)::

    name = "pi1-lr"                 # the sweep's name (Ray's experiment name)
    out = "runs/sweep-pi1-lr"       # run folders, summary.csv, summary.png (relative to the TOML)
    trainer = "endonav"             # or "sb3"
    env = "free-cylinder"           # free-cylinder, free-sphere, stomach (pendulum: endonav only)
    steps = 1200000                 # environment steps per run
    seeds = [1, 2]
    config = "navigation.toml"      # endonav's PPO settings the grid overrides (optional)
    cpus_per_trial = 1              # Ray resources, and the trainer's threads
    max_failures = 3                # retries of a trial whose worker died
    stop_after_updates = 2          # optional: cut every run short (smoke tests)
    [grid]                          # PpoConfig fields, each a list (sb3: learning_rate only)
    learning_rate = [3e-4, 1e-4]

Each trial checkpoints every update (``--checkpoint-every 1``); a trial whose worker is
killed is retried by Ray and resumes from its run folder's checkpoint (``endonav train
--resume``), so on a multi-machine cluster ``out`` must be on storage every node sees.
SB3 trials restart from scratch. ``--address auto`` joins a running cluster (``ray start``
or ``ray up``); without it Ray starts a local one.
"""

import argparse
import csv
import ctypes
import itertools
import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

SUMMARY_COLUMNS = ["trial", "trainer", "seed", "settings", "updates", "global_step",
                   "episodic_return", "success_rate", "final_distance_mm", "SPS", "wall_s",
                   "resumes"]


class SweepError(ValueError):
    """A sweep file that cannot be run; the message names the field."""


def load(path: Path) -> dict:
    """Reads and checks a sweep file; paths in it become absolute (relative to it)."""
    try:
        spec = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SweepError(f"--config {path}: no such file") from None
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"--config {path}: {e}") from None
    known = {"name", "out", "trainer", "env", "steps", "seeds", "config", "cpus_per_trial",
             "max_failures", "stop_after_updates", "grid", "tolerance_mm"}
    unknown = sorted(set(spec) - known)
    if unknown:
        raise SweepError(f"--config {path}: unknown field(s) {', '.join(unknown)}")
    for field in ("name", "out", "env", "steps", "seeds"):
        if field not in spec:
            raise SweepError(f"--config {path}: '{field}' is required")
    spec.setdefault("trainer", "endonav")
    if spec["trainer"] not in ("endonav", "sb3"):
        raise SweepError(f"--config {path}: trainer must be 'endonav' or 'sb3'")
    grid = spec.setdefault("grid", {})
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise SweepError(f"--config {path}: grid.{key} must be a non-empty list")
    if spec["trainer"] == "sb3" and set(grid) - {"learning_rate"}:
        raise SweepError(f"--config {path}: sb3 trials take grid.learning_rate only")
    base = path.resolve().parent
    spec["out"] = str((base / spec["out"]).resolve())
    if "config" in spec:
        spec["config"] = str((base / spec["config"]).resolve())
    spec.setdefault("cpus_per_trial", 1)
    spec.setdefault("max_failures", 3)
    return spec


def trials(spec: dict) -> list:
    """One trial per seed and grid point, named by both."""
    keys = sorted(spec["grid"])
    out = []
    for point in itertools.product(*(spec["grid"][k] for k in keys)):
        settings = dict(zip(keys, point))
        for seed in spec["seeds"]:
            label = "-".join(f"{k}={v}" for k, v in settings.items())
            name = f"seed{seed}" + (f"-{label}" if label else "")
            out.append({"name": name, "seed": int(seed), "settings": settings})
    return out


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    return json.dumps(str(v))


def trial_config(spec: dict, trial: dict, run_dir: Path) -> Path:
    """The endonav PPO settings of a trial: the sweep's base file, its grid point and the
    trial's threads, as one TOML beside the run folder."""
    base = tomllib.loads(Path(spec["config"]).read_text()) if "config" in spec else {}
    base.update(trial["settings"])
    base["threads"] = int(spec["cpus_per_trial"])
    path = run_dir.parent / f"{run_dir.name}.toml"
    path.write_text("".join(f"{k} = {toml_value(v)}\n" for k, v in sorted(base.items())))
    return path


def _die_with_parent() -> None:
    # The trainer dies with the Ray worker: a killed worker leaves no orphan writing the
    # run folder while the retry resumes it.
    ctypes.CDLL("libc.so.6").prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def command(spec: dict, trial: dict, run_dir: Path) -> list:
    """The trial's command: a fresh run, or the resume of its checkpoint."""
    steps = str(spec["steps"])
    if spec["trainer"] == "sb3":
        if run_dir.exists():
            shutil.rmtree(run_dir)
        lr = trial["settings"].get("learning_rate", 3e-4)
        return [sys.executable, "-m", "endonav.examples.sb3_ppo", "--steps", steps,
                "--out", str(run_dir), "--seed", str(trial["seed"]), "--env", spec["env"],
                "--threads", str(spec["cpus_per_trial"]), "--learning-rate", str(lr)]
    endonav = [sys.executable, "-m", "endonav", "train", "--steps", steps,
               "--checkpoint-every", "1"]
    if "stop_after_updates" in spec:
        endonav += ["--stop-after-updates", str(spec["stop_after_updates"])]
    if (run_dir / "checkpoint").exists():
        return endonav + ["--resume", str(run_dir)]
    if run_dir.exists():
        shutil.rmtree(run_dir)  # killed before its first checkpoint: start again
    cmd = endonav + ["--env", spec["env"], "--out", str(run_dir), "--seed", str(trial["seed"]),
                     "--config", str(trial_config(spec, trial, run_dir))]
    if "tolerance_mm" in spec:
        cmd += ["--tolerance-mm", str(spec["tolerance_mm"])]
    return cmd


def last_row(run_dir: Path) -> dict:
    path = run_dir / "metrics.csv"
    rows = list(csv.DictReader(open(path))) if path.exists() else []
    return rows[-1] if rows else {}


def run_trial(params: dict) -> None:
    """A Ray Tune trial: runs (or resumes) the trainer and reports its last update."""
    from ray import tune

    spec, trial = params["spec"], params["trial"]
    run_dir = Path(spec["out"]) / trial["name"]
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    (run_dir.parent / f"{trial['name']}.worker.pid").write_text(str(os.getpid()))
    cmd = command(spec, trial, run_dir)
    proc = subprocess.run(cmd, preexec_fn=_die_with_parent, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()[-2000:]}")
    row = last_row(run_dir)
    tune.report({k: float(row[k]) for k in ("global_step", "episodic_return", "success_rate")
                 if row.get(k) not in (None, "", "nan")})


def resumes(run_dir: Path) -> int:
    try:
        return len(json.loads((run_dir / "run.json").read_text()).get("resumed", []))
    except (OSError, ValueError):
        return 0


def summarise(spec: dict) -> Path:
    """summary.csv (one row per trial, from its metrics.csv) and summary.png."""
    out = Path(spec["out"])
    rows = []
    for trial in trials(spec):
        run_dir = out / trial["name"]
        last = last_row(run_dir)
        rows.append({
            "trial": trial["name"], "trainer": spec["trainer"], "seed": trial["seed"],
            "settings": json.dumps(trial["settings"], sort_keys=True),
            "updates": last.get("update", ""), "global_step": last.get("global_step", ""),
            "episodic_return": last.get("episodic_return", ""),
            "success_rate": last.get("success_rate", ""),
            "final_distance_mm": last.get("final_distance_mm", ""),
            "SPS": last.get("SPS", ""), "wall_s": last.get("wall_s", ""),
            "resumes": resumes(run_dir),
        })
    summary = out / "summary.csv"
    tmp = summary.with_suffix(".csv.partial")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=SUMMARY_COLUMNS)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, summary)
    curves = ",".join(f"{r['trial']}={out / r['trial'] / 'metrics.csv'}" for r in rows
                      if (out / r["trial"] / "metrics.csv").exists())
    if curves:
        subprocess.run([sys.executable, "-m", "endonav", "plot", "--metrics", curves,
                        "--out", str(out / "summary.png")], check=True, capture_output=True)
    return summary


def sweep(spec: dict, address=None) -> Path:
    """Runs every trial on Ray Tune and writes the summary."""
    try:
        import ray
        from ray import tune
    except ImportError as e:
        raise SystemExit(f"endonav.sweep needs Ray Tune ({e}): pip install \"endonav[ray]\"") from e

    ray.init(address=address, include_dashboard=False, log_to_driver=False)
    try:
        space = {"spec": spec, "trial": tune.grid_search(trials(spec))}
        tuner = tune.Tuner(
            tune.with_resources(run_trial, {"cpu": spec["cpus_per_trial"]}),
            param_space=space,
            run_config=tune.RunConfig(
                name=spec["name"],
                storage_path=str(Path(spec["out"]) / "ray"),
                failure_config=tune.FailureConfig(max_failures=spec["max_failures"]),
                verbose=1,
            ),
        )
        results = tuner.fit()
        failed = [r for r in results if r.error]
        summary = summarise(spec)
        if failed:
            raise RuntimeError(f"{len(failed)} trial(s) failed: {failed[0].error}")
        return summary
    finally:
        ray.shutdown()


def main() -> None:
    p = argparse.ArgumentParser(description="Ray Tune sweeps of endonav training runs")
    p.add_argument("--config", type=Path, required=True, help="sweep TOML")
    p.add_argument("--address", default=None, help="Ray cluster address ('auto': a running one)")
    a = p.parse_args()
    try:
        spec = load(a.config)
    except SweepError as e:
        print(f"endonav.sweep: {e}", file=sys.stderr)
        sys.exit(2)
    summary = sweep(spec, a.address)
    print(summary.read_text(), end="")
    print(f"summary: {summary} and {summary.with_suffix('.png')}")


if __name__ == "__main__":
    main()
