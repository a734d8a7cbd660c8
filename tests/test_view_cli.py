"""``armkit view`` and ``armkit simulate --view`` through real processes: the URL on the
first line, the page served, Ctrl-C (SIGINT) stops it cleanly; mistakes are one line."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

from clirun import assert_user_error, run

ARMKIT = Path(sys.executable).with_name("armkit")
DATA = Path(__file__).parent / "data" / "urdf"


def at_a_terminal() -> None:
    """SIGINT as at a terminal: a runner started in the background (`make test &`) passes it
    on ignored, and the child's Python would then install no KeyboardInterrupt handler."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start(*args: str) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [str(ARMKIT), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=at_a_terminal,
    )  # fmt: skip
    assert proc.stdout is not None
    deadline = time.monotonic() + 120
    lines = []
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line.rstrip("\n"))
        if line.startswith("http://"):
            return proc, lines
    proc.kill()
    raise AssertionError(f"no URL printed: {lines} {proc.stderr.read() if proc.stderr else ''}")


def stop(proc: subprocess.Popen) -> tuple[int, str]:
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise AssertionError("armkit view did not stop on SIGINT") from None
    return proc.returncode, err


def test_armkit_view_prints_the_url_first_and_stops_on_ctrl_c():
    proc, lines = start("view", "puma560", "--q=0,-0.5,0.5,0,0,0", "--port", "0")
    url = lines[0]
    assert len(lines) == 1 and url.startswith("http://127.0.0.1:")
    with urllib.request.urlopen(url, timeout=20) as page:
        assert page.status == 200 and b"Viser" in page.read()
    code, err = stop(proc)
    assert code == 0, err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "armkit: view stopped"
    port = int(url.rsplit(":", 1)[1])
    with socket.socket() as s:  # the port is free again
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", port))


def test_armkit_view_of_a_urdf_and_simulate_view():
    urdf = str(DATA / "double_pendulum_continuous.urdf")
    proc, lines = start("view", urdf, "--host", "localhost", "--port", "0")
    assert lines[0].startswith("http://localhost:")
    code, err = stop(proc)
    assert code == 0 and "base_link.stl' not found" in err  # the warning, one line
    assert "armkit: warning (ViewerWarning): link 'base_link'" in err
    assert "listens on" not in err  # localhost: no warning about the network
    proc, lines = start(
        "simulate", "planar-2r", "--q0", "0.5,0.2", "--duration", "0.5", "--view", "--port", "0"
    )
    assert lines[0].startswith("planar-2r: RK45") and lines[-1].startswith("http://127.0.0.1:")
    code, err = stop(proc)
    assert code == 0, err


def test_mistakes_are_one_line():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        proc = run("view", "puma560", "--port", str(port), check=False)
        assert_user_error(proc, f"port {port} on 127.0.0.1 is in use")
    assert_user_error(run("view", "puma560", "--port", "http", check=False), "--port must be")
    assert_user_error(run("view", "puma560", "--port", "70000", check=False), "--port must be")
    assert_user_error(run("view", "puma560", "--q", "0,0", check=False), "--q needs 6 values")
    assert_user_error(run("view", "nope", check=False), "no built-in robot or file named")
    assert_user_error(
        run("view", str(DATA / "panda.urdf"), "--tip", "nope", check=False), "tip 'nope'"
    )
    proc = run("view", "puma560", "--host", "no-such-host.invalid", "--port", "0", check=False)
    assert_user_error(proc, "cannot listen on no-such-host.invalid")
