"""armkit.scale's entry points fuzzed: `armkit sample` with every class of value in each
of its options, `armkit.scale.sample`'s arguments, the readers of its stores given files
that are not theirs, and dask inputs of every dtype and shape. A mistake is one line (an
ArmkitError, or exit 2 with `armkit: error: ...`), never a traceback, and nothing runs on
a cluster for it (none is started here: the scheduler given is refused at once)."""

from __future__ import annotations

import socket

import dask.array as da
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armkit
from armkit.scale import open_sample
from armkit.scale.sample import prepare
from clirun import run
from test_fuzz_cli import VALUES

OPTIONS = ["--count", "--chunk", "--seed", "--what", "--timeout", "--workers", "--out"]
GOOD = {"--count": "1e3", "--chunk": "100", "--seed": "3", "--what": "position",
        "--timeout": "2"}  # fmt: skip


def _refused_port() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp://127.0.0.1:{s.getsockname()[1]}"


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    option=st.sampled_from(OPTIONS),
    value=st.sampled_from([*VALUES, "1e9", "2.5", "-3", "position,position", "q", "1e30"]),
    robot=st.sampled_from(["panda", "planar-2r", "nope", ""]),
)
def test_the_sample_command_refuses_any_bad_value_in_one_line(
    option, value, robot, tmp_path_factory, monkeypatch
):
    folder = tmp_path_factory.mktemp("sample")
    monkeypatch.chdir(folder)  # a store the command makes ("--out=." too) lands here
    argv = ["sample", robot, "--out", str(folder / "ws.zarr"), "--scheduler", _refused_port()]
    options = {**GOOD, option: value}
    if option == "--workers":
        del options["--timeout"]
    for k, v in options.items():
        argv.append(f"{k}={v}")
    r = run(*argv, check=False)
    assert "Traceback" not in r.stderr
    assert r.returncode == 2, (argv, r.returncode, r.stdout, r.stderr)  # refused, or no cluster
    lines = r.stderr.strip().splitlines()
    assert lines[0].startswith("armkit: error: ") and len(lines) <= 2, r.stderr


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    count=st.one_of(st.integers(-5, 10), st.floats(allow_nan=True), st.just("1e6"), st.none()),
    chunk=st.one_of(st.integers(-5, 10**12), st.floats(allow_nan=True), st.just(True)),
    seed=st.one_of(st.integers(-3, 3), st.floats(), st.text(max_size=3)),
    what=st.one_of(st.text(max_size=12), st.lists(st.sampled_from(["position", "speed", ""]))),
)
def test_sample_arguments_are_checked_before_anything_is_made(
    count, chunk, seed, what, tmp_path_factory
):
    out = tmp_path_factory.mktemp("api") / "ws.zarr"
    robot = armkit.load("planar-2r")
    try:
        plan = prepare(robot, count, out=out, what=what, chunk=chunk, seed=seed)
    except armkit.ArmkitError as e:
        assert "\n" not in str(e) and len(str(e)) < 600
        assert not out.exists()  # nothing written for a mistake
        return
    assert plan.count >= 1 and 1 <= plan.chunk <= plan.count and plan.todo


@pytest.mark.parametrize("content", ["", "not zarr", "{}", '{"zarr_format": 3}'])
def test_the_store_readers_refuse_what_is_not_theirs(content, tmp_path):
    p = tmp_path / "x.zarr"
    p.mkdir()
    (p / "zarr.json").write_text(content)
    for read in (open_sample, armkit.Trajectory.from_zarr):
        with pytest.raises(armkit.ArmkitError) as e:
            read(p)
        assert "\n" not in str(e.value)
    with pytest.raises(armkit.ArmkitError):
        open_sample(tmp_path / "missing.zarr")
    f = tmp_path / "file.txt"
    f.write_text("x")
    with pytest.raises(armkit.ArmkitError):
        armkit.Trajectory.from_zarr(f)


DTYPES = ["float64", "float32", "int64", "bool", "complex128", "U3", "datetime64[s]", "O"]


@settings(max_examples=50, deadline=None)
@given(
    dtype=st.sampled_from(DTYPES),
    shape=st.sampled_from([(7,), (5, 7), (3, 2, 7), (5, 6), (7, 1), (), (0, 7)]),
    fn=st.sampled_from([armkit.fk, armkit.jacobian, armkit.mass_matrix, armkit.gravity_torques]),
)
def test_dask_inputs_of_any_dtype_and_shape(dtype, shape, fn):
    """Refused before any task (an ArmkitError of one line), or mapped: the lazy result
    has the in-process result's shape (and, computed, its values)."""
    panda = armkit.load("panda")
    x = np.zeros(shape, dtype=dtype) if dtype != "O" else np.zeros(shape).astype(object)
    if shape[-1:] == (7,) and dtype in ("float64", "float32", "int64"):
        x = (panda.random_q(shape[:-1] or None, seed=0)).astype(dtype).reshape(shape)
    try:
        lazy = fn(panda, da.from_array(x, chunks=2))
    except armkit.ArmkitError as e:
        assert len(str(e)) < 800
        with pytest.raises(type(e)):
            fn(panda, x)  # in-process refuses it too, with the same kind of error
        return
    want = fn(panda, x)
    assert lazy.shape == np.shape(want)
    assert np.array_equal(lazy.compute(scheduler="synchronous"), want)
