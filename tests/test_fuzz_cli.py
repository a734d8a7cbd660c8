"""The ``armkit`` command fuzzed: every command with argument values drawn from every class
(numbers at every scale, arithmetic, junk, non-ASCII, missing values, negative values
after a space). A mistake exits 2 with one line ``armkit: error: ...`` (and for a command
line mistake the ``--help`` hint), never a traceback; a success exits 0 (``ik``: 1 when it
does not reach the target). In process for speed (any exception but SystemExit fails the
test), and the issue's own cases through a real process."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from armkit.cli import main
from clirun import ARMKIT, assert_user_error, run

DATA = str((Path(__file__).parent / "data").resolve())

VALUES = [
    "0",
    "1",
    "-1",
    "0.5",
    "pi/2",
    "-pi/4",
    "1e-320",
    "1e154",
    "1e300",
    "1.7e308",
    "1e999",
    "nan",
    "inf",
    "-inf",
    "(-8)**(1/3)",
    "inf-inf",
    "1/0",
    "9" * 301,
    "10**400",
    "2**2**2**2**2",
    "abc",
    "",
    " ",
    ",",
    "1,,2",
    "caf\u00e9",
    "\udcff",
    "\x00",
    "1e",
    "--",
    "-",
    "True",
    "[1]",
    "((((1))))",
    "0x10",
    "1_0",
    "\u0661",
]
ROBOTS = [
    "puma560",
    "planar-2r",
    "stanford",
    "panda",
    "PUMA560",
    "nope",
    "",
    ".",
    "/dev/null",
    "tests/data/urdf/panda.urdf",
    "tests/data/published/rtb_puma560.yaml",
]
COMMANDS = [
    "info",
    "fk",
    "jacobian",
    "velocity",
    "singular",
    "ik",
    "statics",
    "dynamics",
    "linearize",
    "convert",
    "draw",
    "robots",
    "demo",
    "identify",
    "bogus",
]
OPTIONS = [
    "--q",
    "--qd",
    "--qdd",
    "--tau",
    "--xdot",
    "--rows",
    "--link",
    "--point",
    "--frame",
    "--method",
    "--damping",
    "--target",
    "--q0",
    "--tol",
    "--seed",
    "--force",
    "--moment",
    "--payload",
    "--tau-max",
    "--wrench",
    "--tip",
    "--base",
    "--ellipsoid",
    "--size",
    "--dpi",
    "--view",
    "--out",
    "--pictures",
]
FLAGS = [
    "--json",
    "--deg",
    "--dh",
    "--applied",
    "--gravity",
    "--capacity",
    "--no-friction",
    "--jacobian",
    "--no-frames",
    "--no-labels",
]


def q_for(robot: str, value: str) -> str:
    n = {"puma560": 6, "planar-2r": 2, "stanford": 6, "panda": 7}.get(robot, 6)
    return ",".join([value] + ["0.1"] * (n - 1))


#: Per command, options that belong to it and a valid value for each (None: a flag).
GOOD = {
    "info": {"--dh": None, "--deg": None, "--json": None},
    "fk": {"--deg": None, "--json": None},
    "jacobian": {"--link": "2", "--point": "0,0,0.1", "--frame": "ee", "--json": None},
    "velocity": {
        "--xdot": "0.1,0,0",
        "--rows": "x,y,z",
        "--method": "svd",
        "--damping": "0.01",
        "--link": "2",
        "--json": None,
    },
    "singular": {"--rows": "position", "--link": "2", "--point": "0.1,0,0", "--json": None},
    "ik": {"--target": "0.3,0.2,0.4", "--q0": "Q", "--tol": "1e-8", "--seed": "3", "--json": None},
    "statics": {
        "--force": "0,0,-10",
        "--moment": "0,0,1",
        "--payload": "2",
        "--gravity": None,
        "--tau": "Q",
        "--applied": None,
        "--json": None,
    },
    "dynamics": {
        "--qd": "Q",
        "--qdd": "Q",
        "--payload": "1",
        "--wrench": "0,0,1,0,0,0",
        "--no-friction": None,
        "--json": None,
    },
    "linearize": {"--qd": "Q", "--tau": "Q", "--no-friction": None, "--json": None},
    "draw": {
        "--ellipsoid": "velocity",
        "--jacobian": None,
        "--view": "3d",
        "--size": "200x200",
        "--dpi": "50",
    },
    "convert": {"--dh": None},
}


@st.composite
def command_lines(draw: st.DrawFn) -> list[str]:
    if draw(st.booleans()):
        return draw(well_formed())
    cmd = draw(st.sampled_from(COMMANDS))
    robot = draw(st.sampled_from(ROBOTS))
    argv = [cmd]
    if cmd not in ("robots", "bogus"):
        argv.append(robot)
    if cmd == "convert":
        argv.append(
            draw(st.sampled_from(["out.yaml", "out.urdf", "out.txt", "", "missing/x.yaml"]))
        )
    if cmd in ("fk", "jacobian", "velocity", "singular", "statics", "dynamics", "linearize",
               "draw"):  # fmt: skip
        value = draw(st.sampled_from(VALUES))
        q = q_for(robot, value) if draw(st.booleans()) else value
        if draw(st.booleans()):
            argv += ["--q", q]  # "--q -1,0" included: a negative value after a space
        else:
            argv.append(f"--q={q}")
    if cmd == "draw":
        argv += ["--out", draw(st.sampled_from(["arm.png", "arm.bmp", "missing/arm.png", "."]))]
    for _ in range(draw(st.integers(0, 3))):
        opt = draw(st.sampled_from(OPTIONS))
        value = draw(
            st.sampled_from(
                VALUES
                + ["x,y,z", "position", "ee", "svd", "3", "0,0,0", "0,0,1,0,0,0", "0.1,0.2,0.3"]
            )
        )
        argv += [opt, value] if draw(st.booleans()) else [f"{opt}={value}"]
    argv += draw(st.lists(st.sampled_from(FLAGS), max_size=2))
    return argv


@st.composite
def well_formed(draw: st.DrawFn) -> list[str]:
    """A command with its required arguments and a few of its own options, one value of
    which (a joint value or an option's) is drawn from every class."""
    cmd = draw(st.sampled_from(sorted(GOOD)))
    robot = draw(
        st.sampled_from(
            [
                "puma560",
                "planar-2r",
                "stanford",
                "panda",
                "scara",
                "ur5",
                "tests/data/published/textbook_planar_2r.yaml",
            ]
        )
    )
    argv = [cmd, robot]
    n = {"planar-2r": 2, "panda": 7, "scara": 4}.get(robot, 2 if "planar" in robot else 6)
    q = ",".join(["0.3"] * n)
    if cmd == "convert":
        argv.append(draw(st.sampled_from(["out.yaml", "out.urdf"])))
    if cmd not in ("info", "convert"):
        argv.append(f"--q={q}")
    if cmd == "velocity":
        argv += (
            ["--xdot", "0.1,0,0", "--rows", "x,y,z"]
            if n > 2
            else ["--xdot", "0.1,0", "--rows", "x,y"]
        )
    if cmd == "ik":
        argv += ["--target", "0.3,0.2,0.4" if n > 2 else "1.2,0.5,0"]
    if cmd == "draw":
        argv += ["--out", "arm.png"]
    if cmd == "statics":
        argv.append("--gravity")
    opts = draw(st.lists(st.sampled_from(sorted(GOOD[cmd])), max_size=3, unique=True))
    bad = draw(st.integers(-1, len(opts)))  # which value is drawn from every class
    for i, opt in enumerate(opts):
        value = GOOD[cmd][opt]
        if value is None:
            argv.append(opt)
            continue
        value = q if value == "Q" else value
        if i == bad:
            value = draw(st.sampled_from(VALUES))
        argv.append(f"{opt}={value}")
    if bad == -1 and "--q=" in " ".join(argv):
        k = next(i for i, a in enumerate(argv) if a.startswith("--q="))
        argv[k] = "--q=" + ",".join([draw(st.sampled_from(VALUES))] + ["0.3"] * (n - 1))
    return argv


def run_in_process(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    try:
        code = main(argv)
    except SystemExit as e:  # --help and --version
        code = int(e.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(argv=command_lines())
def test_any_command_line_exits_cleanly(argv, capsys, monkeypatch, tmp_path_factory):
    if argv[0] == "demo" and argv[1] in ("puma560", "planar-2r", "stanford", "panda", "PUMA560"):
        argv = [*argv, "--pictures", "/nonexistent/folder/x"]  # the tour is slow: a mistake
    folder = tmp_path_factory.mktemp("cli")
    monkeypatch.chdir(folder)  # files the command writes land here
    argv = [a.replace("tests/data/", f"{DATA}/") for a in argv]
    code, out, err = run_in_process(argv, capsys)
    assert "Traceback" not in err
    notes = [x for x in err.splitlines() if x.startswith("armkit: warning: ")]
    assert all("inertia is not that of a real body" in x for x in notes), err
    err = "\n".join(x for x in err.splitlines() if x not in notes)
    if code == 0:
        return
    if code == 1:
        assert argv[0] == "ik" and ("NOT solved" in out or '"success": false' in out), (argv, out)
        return
    assert code == 2, (argv, code, err)
    lines = err.strip().splitlines()
    assert lines and lines[0].startswith("armkit: error: "), (argv, err)
    assert len(lines) <= 2 and len(lines[0]) <= 1100, (argv, err)
    if len(lines) == 2:
        assert lines[1] == "(armkit --help, or armkit COMMAND --help)"


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["fk", "puma560", "--q=(-8)**(1/3),0,0,0,0,0"], "has no real value"),
        (["ik", "puma560", "--target", "0.4,0.1,0.5", "--seed", "-5"], "seed must be between 0"),
        (
            ["fk", "puma560", "--q", "9" * 301 + ",0,0,0,0,0"],
            "expression too long (301 characters)",
        ),
        (["fk", ".", "--q=0,0"], "is a directory, not a robot file"),
        (["fk", "puma560", "--q=1e999,0,0,0,0,0"], "--q must be finite"),
        (
            ["dynamics", "stanford", "--q=0,0,1e200,0,0,0", "--qd=0,0,1e200,0,0,0"],
            "beyond float64's range",
        ),
        (["velocity", "planar-2r", "--q", "0.3,0.4", "--xdot", "1e300,1e300", "--rows", "x,y"], ""),
        (["fk", "planar-2r", "--q", "\udcff,0"], "not a number or arithmetic expression"),
    ],
)
def test_the_issues_command_lines(args, fragment, capsys):
    """Issue 11's own cases: one line, exit 2 (or a clean answer: a huge --xdot is solved,
    its residual finite and 'exact' true). In process; the next test runs real ones."""
    code, out, err = run_in_process(args, capsys)
    if not fragment:
        assert code == 0 and "exact: yes" in out and "inf" not in out, (out, err)
        return
    assert code == 2, err
    lines = err.strip().splitlines()
    assert lines[0].startswith("armkit: error: ") and fragment in lines[0], err
    assert len(lines) <= 2


def test_mistakes_through_a_real_process():
    """The same through the installed command: exit 2, one line, no traceback."""
    for args, fragment in [
        (["dynamics", "stanford", "--q=0,0,1e200,0,0,0", "--qd=0,0,1e200,0,0,0"], "float64"),
    ]:
        proc = run(*args, check=False)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
        assert_user_error(proc, fragment)


def test_a_negative_first_value_after_a_space_is_read(capsys):
    """Item 7: ``--q -1,0,...`` no longer says "expected one argument"."""
    code, out, _ = run_in_process(["fk", "puma560", "--q", "-1,0,0,0,0,-pi/2"], capsys)
    assert code == 0 and "q = [-1.0000, 0.0000, 0.0000, 0.0000, 0.0000, -1.5708]" in out
    argv = ["jacobian", "planar-2r", "--q", "-0.5,0.5", "--point", "-0.1,0,0", "--link", "2"]
    code, out, _ = run_in_process(argv, capsys)
    assert code == 0 and "q = [-0.5000, 0.5000]" in out and "the point [-0.1000" in out
    code, _, err = run_in_process(["fk", "puma560", "--q", "--deg"], capsys)
    assert code == 2 and "a value that starts with '-' goes after '='" in err


def test_bytes_that_are_not_utf8_on_the_command_line():
    """Item 7: a non-UTF-8 argument is a one-line mistake, not a codec error."""
    cmd = [str(ARMKIT)] if ARMKIT.exists() else [sys.executable, "-m", "armkit.cli"]
    proc = subprocess.run(
        [*cmd, "fk", "puma560", b"--q=\xff\xfe,0,0,0,0,0"], capture_output=True, timeout=120
    )
    err = proc.stderr.decode("utf-8", "replace")
    assert proc.returncode == 2 and "Traceback" not in err and "codec" not in err, err
    assert err.startswith("armkit: error: --q: not a number or arithmetic expression")
    proc = subprocess.run([*cmd, "info", b"\xff.yaml"], capture_output=True, timeout=120)
    err = proc.stderr.decode("utf-8", "replace")
    assert proc.returncode == 2 and "no built-in robot or file named" in err, err
