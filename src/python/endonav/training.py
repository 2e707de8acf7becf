"""endonav's own trainer and commands from Python, run as the ``endonav`` command in a
child process: its Ctrl+C handling and its threads stay out of the interpreter, and a
failure raises :class:`EndonavError` with the command's own message."""

import subprocess
import sys
from pathlib import Path
from typing import Optional, Sequence


class EndonavError(RuntimeError):
    """An ``endonav`` command failed; ``code`` is its exit code (2: bad input)."""

    def __init__(self, message: str, code: int):
        super().__init__(message)
        self.code = code


def run_command(args: Sequence[str], capture: bool = True) -> str:
    """Runs ``endonav ARGS...`` and returns what it printed on stdout. Its stderr
    (progress lines) passes through; its last line is the error's message on failure."""
    cmd = [sys.executable, "-m", "endonav", *map(str, args)]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE if capture else None, stderr=subprocess.PIPE, text=True
    )
    last = ""
    assert proc.stderr is not None
    for line in proc.stderr:
        sys.stderr.write(line)
        if line.strip():
            last = line.strip()
    out = proc.stdout.read() if proc.stdout is not None else ""
    code = proc.wait()
    if code != 0:
        message = last.removeprefix("endonav: ") or f"endonav exited with code {code}"
        raise EndonavError(message, code)
    return out


def train(
    env: str = "free-cylinder",
    out: Optional[str] = None,
    steps: Optional[int] = None,
    seed: int = 1,
    config: Optional[str] = None,
    tolerance_mm: Optional[float] = None,
    resume: Optional[str] = None,
    stop_after_updates: Optional[int] = None,
    checkpoint_every: Optional[int] = None,
    extra: Sequence[str] = (),
) -> Path:
    """``endonav train`` with these options; returns the run folder."""
    args = ["train", "--env", env, "--seed", seed]
    options = {
        "--out": out,
        "--steps": steps,
        "--config": config,
        "--tolerance-mm": tolerance_mm,
        "--resume": resume,
        "--stop-after-updates": stop_after_updates,
        "--checkpoint-every": checkpoint_every,
    }
    for flag, value in options.items():
        if value is not None:
            args += [flag, value]
    args += list(extra)
    run_command(args, capture=False)
    return Path(resume or out or ".")
