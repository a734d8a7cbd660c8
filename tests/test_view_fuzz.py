"""Fuzzing the view: armkit.view / teach with any class of value for each argument, the
Viewer's setters, and ``armkit view`` command lines; every outcome is a running view (closed
here) or one clear line (an ArmkitError), never a traceback or a NaN."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armkit
from armkit.cli import main
from armkit.viewer import ViewerWarning

MAX_MESSAGE = 600
JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=30),
    st.lists(st.floats(allow_nan=True), max_size=8),
    st.sampled_from([np.zeros(6), np.full(6, np.nan), np.zeros((2, 6)), object(), b"x", "puma560"]),
)
VALID = {"source": "planar-2r", "q": None, "port": 0, "host": "127.0.0.1", "degrees": True}


def outcome(call):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", ViewerWarning)  # a host other than loopback: said
        try:
            v = call()
        except armkit.ArmkitError as e:
            text = str(e)
            assert "\n" not in text and 0 < len(text) <= MAX_MESSAGE, text
            return None
    with v:
        assert isinstance(v, armkit.Viewer) and np.all(np.isfinite(v.q))
        assert v.url.startswith("http://")
    return v


@settings(max_examples=60, deadline=None)
@given(which=st.sampled_from(sorted(VALID)), value=JUNK, teach=st.booleans())
def test_view_with_any_value_of_each_argument(which, value, teach):
    kw = dict(VALID, **{which: value})
    if which == "host" and isinstance(value, str) and value.strip():
        kw["host"] = "no-such-host.invalid"  # never listen beyond this machine in a test
    source = kw.pop("source")
    fn = armkit.teach if teach else armkit.view
    outcome(lambda: fn(source, **kw))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(q=JUNK, F=JUNK, toggle=st.sampled_from(["frames", "jacobian", "workspace", "bogus"]),
       on=JUNK)  # fmt: skip
def test_the_viewer_setters_with_any_value(viewer, q, F, toggle, on):
    before = viewer.q
    for set_it in (
        lambda: setattr(viewer, "q", q),
        lambda: setattr(viewer, "wrench", F),
        lambda: viewer.show(**{toggle: on}),
    ):
        try:
            set_it()
        except armkit.ArmkitError as e:
            assert "\n" not in str(e) and len(str(e)) <= MAX_MESSAGE
    assert np.all(np.isfinite(viewer.q)) and np.all(np.isfinite(viewer.wrench))
    r = viewer.readouts()
    assert np.all(np.isfinite(r.T_world_ee)) and np.isfinite(r.sigma_min)
    viewer.q = before


@pytest.fixture(scope="module")
def viewer():
    with armkit.view("puma560", port=0) as v:
        yield v


ARGS = st.lists(
    st.one_of(
        st.sampled_from(["--q", "--port", "--host", "--deg", "--open", "--tip", "--base", "0"]),
        st.sampled_from(["0,0", "0,0,0,0,0,0", "-1", "99999", "x", "", "1e999,0,0,0,0,0"]),
        st.text(max_size=8),
    ),
    max_size=5,
)


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(robot=st.sampled_from(["puma560", "planar-2r", "nope", "", "tests/data/urdf/panda.urdf"]),
       args=ARGS)  # fmt: skip
def test_any_view_command_line_exits_cleanly(robot, args, capsys, monkeypatch):
    def at_once(self):  # Ctrl-C as soon as it serves
        raise KeyboardInterrupt

    monkeypatch.setattr(armkit.Viewer, "wait", at_once)
    args = [a if a != "--open" else "--deg" for a in args]  # no browser of the machine's
    argv = ["view", robot, *args]
    if "--port" not in args:
        argv += ["--port", "0"]
    if "--host" in args:
        argv += ["--host", "127.0.0.1"]
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    if code == 0:
        assert out.startswith("http://127.0.0.1:") and err.strip().endswith("view stopped")
        return
    assert code == 2, (argv, err)
    lines = [x for x in err.strip().splitlines() if not x.startswith("armkit: warning")]
    assert lines and lines[0].startswith("armkit: error: "), (argv, err)
    assert len(lines) <= 2 and len(lines[0]) <= 1100
