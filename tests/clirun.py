"""Run the ``armkit`` command in a real subprocess (as a user would)."""

from __future__ import annotations

import functools
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

ARMKIT = Path(sys.executable).with_name("armkit")


def run(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    cmd = [str(ARMKIT)] if ARMKIT.exists() else [sys.executable, "-m", "armkit.cli"]
    proc = subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=300)
    if check and proc.returncode != 0:
        raise AssertionError(f"armkit {' '.join(args)} failed ({proc.returncode}):\n{proc.stderr}")
    return proc


@functools.lru_cache(maxsize=8)
def run_once(*args: str) -> subprocess.CompletedProcess:
    """``run(*args)`` for a command whose output does not change (the tour): its tests in
    one process share one run."""
    return run(*args)


def run_json(*args: str) -> Any:
    return json.loads(run(*args, "--json").stdout)


def assert_user_error(proc: subprocess.CompletedProcess, *fragments: str) -> None:
    """A user mistake: non-zero exit, a one-line message, no traceback."""
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr, proc.stderr
    first = proc.stderr.strip().splitlines()[0]
    assert first.startswith("armkit: error: "), proc.stderr
    for frag in fragments:
        assert frag in first, (frag, first)
