"""Run the ``armkit`` command as a user would: by default in this process, through the
same ``armkit.cli.main`` that the ``armkit`` script calls, with stdout and stderr captured
(a fresh interpreter per command costs a second of imports, and the suite runs hundreds);
``process=True``, or ``ARMKIT_TEST_PROCESSES=1`` in the environment for every command, runs
the installed script in a real subprocess. The tour and the entry-point tests use real
processes."""

from __future__ import annotations

import contextlib
import functools
import io
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

ARMKIT = Path(sys.executable).with_name("armkit")


def run(*args: str, check: bool = True, process: bool = False) -> subprocess.CompletedProcess:
    if process or os.environ.get("ARMKIT_TEST_PROCESSES"):
        cmd = [str(ARMKIT)] if ARMKIT.exists() else [sys.executable, "-m", "armkit.cli"]
        proc = subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=300)
    else:
        from armkit.cli import main

        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(list(args))
            except SystemExit as e:  # argparse's --help, --version
                code = e.code if isinstance(e.code, int) else int(e.code is not None)
        proc = subprocess.CompletedProcess(["armkit", *args], code, out.getvalue(), err.getvalue())
    if check and proc.returncode != 0:
        raise AssertionError(f"armkit {' '.join(args)} failed ({proc.returncode}):\n{proc.stderr}")
    return proc


@functools.lru_cache(maxsize=8)
def run_once(*args: str) -> subprocess.CompletedProcess:
    """``run(*args)`` for a command whose output does not change (the tour): its tests in
    one process share one run (a real subprocess)."""
    return run(*args, process=True)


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
