"""Bad input to the pictures: an armkit error naming what, where and what was expected,
raised before anything is drawn (no figure made, no file written)."""

from __future__ import annotations

import math
import string
from contextlib import contextmanager
from types import SimpleNamespace
from unittest import mock

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from matplotlib.figure import Figure

import armkit
import armkit.plot as plot
from armkit.plot.checks import ANIMATION_FORMATS, PICTURE_FORMATS

PUMA = armkit.load("puma560")
Q = np.array([0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0])
MOTION = SimpleNamespace(t=np.linspace(0, 1, 11), q=np.zeros((11, 6)), robot=PUMA)


class Drew(AssertionError):
    pass


@contextmanager
def nothing_drawn():
    """Making any matplotlib figure inside fails the test."""

    def boom(*args, **kwargs):
        raise Drew("a figure was made before the input was checked")

    with mock.patch.object(Figure, "__init__", boom):
        yield


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("out")


finite = st.floats(-10, 10, allow_nan=False)
bad_q = st.one_of(
    st.lists(finite, max_size=12).filter(lambda v: len(v) != 6),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=6, max_size=6).filter(
        lambda v: not all(map(math.isfinite, v))
    ),
    st.lists(st.lists(finite, min_size=6, max_size=6), min_size=2, max_size=3),  # a batch
    st.text(max_size=8),
    st.none(),
    st.dictionaries(st.text(max_size=3), finite, max_size=2),
)


@given(q=bad_q)
def test_a_wrong_q_is_an_input_error_before_drawing(q):
    with nothing_drawn(), pytest.raises(armkit.InputError) as err:
        plot.arm(PUMA, q)
    msg = str(err.value)
    assert msg.startswith("armkit.plot.arm: q must")
    assert "of 'puma560', shape (6,)" in msg or "finite" in msg or "numeric" in msg


@given(kind=st.one_of(st.text(max_size=12), st.integers(), st.booleans()))
def test_an_unknown_ellipsoid_is_an_input_error_before_drawing(kind):
    if kind in ("velocity", "force"):
        return
    with nothing_drawn(), pytest.raises(armkit.InputError, match="ellipsoid must be one of"):
        plot.arm(PUMA, Q, ellipsoid=kind)


extensions = st.text(string.ascii_letters + string.digits, min_size=1, max_size=5)


@given(ext=extensions)
def test_an_unknown_picture_extension_is_refused_before_drawing(folder, ext):
    if ext.lower() in PICTURE_FORMATS:
        return
    target = folder / f"arm.{ext}"
    with nothing_drawn(), pytest.raises(armkit.InputError, match="pictures are written as"):
        plot.arm(PUMA, Q, out=target)
    assert not target.exists()


@given(ext=extensions)
def test_an_unknown_animation_extension_is_refused_before_drawing(folder, ext):
    if ext.lower() in ANIMATION_FORMATS:
        return
    target = folder / f"swing.{ext}"
    with nothing_drawn(), pytest.raises(armkit.InputError, match="animations are written as"):
        plot.animate(MOTION, target)
    assert not target.exists()


@given(name=st.text(string.ascii_letters, min_size=1, max_size=10))
def test_an_output_in_a_missing_folder_is_refused_before_drawing(folder, name):
    missing = folder / "no-such-folder" / name
    with nothing_drawn():
        for call, ext in ((lambda p: plot.arm(PUMA, Q, out=p), "png"),
                          (lambda p: plot.animate(MOTION, p), "gif"),
                          (lambda p: plot.workspace(PUMA, 10, out=p), "svg"),
                          (lambda p: plot.timeseries(MOTION, out=p), "pdf")):  # fmt: skip
            with pytest.raises(armkit.InputError, match="does not exist"):
                call(missing / f"x.{ext}")
    assert not (folder / "no-such-folder").exists()


def test_other_output_mistakes(folder):
    with nothing_drawn():
        with pytest.raises(armkit.InputError, match="has no extension"):
            plot.arm(PUMA, Q, out=folder / "arm")
        (folder / "sub.png").mkdir(exist_ok=True)
        with pytest.raises(armkit.InputError, match="is a folder"):
            plot.arm(PUMA, Q, out=folder / "sub.png")
        with pytest.raises(armkit.InputError, match="must be a file name"):
            plot.animate(MOTION, 42)
    fig = plot.arm(armkit.load("planar-2r"), [0.1, 0.2])
    with pytest.raises(armkit.InputError, match=r"armkit\.plot\.save: output file"):
        plot.save(fig, folder / "arm.bmp")


trajectories = st.one_of(
    st.just(object()),
    st.builds(SimpleNamespace, t=st.just(np.arange(5.0)), q=st.just(np.zeros(6))),
    st.builds(SimpleNamespace, t=st.just(np.arange(4.0)), q=st.just(np.zeros((5, 6)))),
    st.builds(SimpleNamespace, t=st.just(np.array([0, 2, 1.0])), q=st.just(np.zeros((3, 6)))),
    st.builds(SimpleNamespace, t=st.just(np.arange(3.0)), q=st.just(np.full((3, 6), np.nan))),
    st.builds(SimpleNamespace, t=st.just(np.arange(3.0)), q=st.just(np.zeros((3, 5)))),
    st.builds(SimpleNamespace, t=st.just(np.arange(3.0)), q=st.just("abc")),
    st.just([]),
)


@given(tr=trajectories)
def test_a_bad_trajectory_is_an_input_error_before_drawing(folder, tr):
    with nothing_drawn(), pytest.raises(armkit.InputError, match=r"armkit\.plot\.animate: "):
        plot.animate(tr, folder / "bad.gif", robot=PUMA)
    assert not (folder / "bad.gif").exists()


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: plot.animate(MOTION, "x.gif", robot="puma560"), "must be an armkit.Robot"),
        (lambda: plot.animate(SimpleNamespace(t=[0, 1], q=np.zeros((2, 6))), "x.gif"),
         "pass robot="),
        (lambda: plot.animate(MOTION, "x.gif", fps=0), "fps must be a positive"),
        (lambda: plot.animate(MOTION, "x.gif", layout="grid"), "layout must be one of"),
        (lambda: plot.animate(MOTION, "x.gif", fps=1000, max_frames=50), "would be 1001 frames"),
        (lambda: plot.arm(PUMA, Q, view="2d"), "needs a planar arm"),
        (lambda: plot.arm(PUMA, Q, view="top"), "view must be one of"),
        (lambda: plot.arm(PUMA, Q, frames=[0, 7]), "frame 7 does not exist"),
        (lambda: plot.arm(PUMA, Q, axes_length=-1), "axes_length must be a positive"),
        (lambda: plot.arm(PUMA, Q, link=9), "link must be between 1 and 6"),
        (lambda: plot.arm(PUMA, Q, point=[1, 2]), "point"),
        (lambda: plot.arm(PUMA, Q, size=(10, 5000)), "size width must be between 16"),
        (lambda: plot.arm("puma560", Q), "must be an armkit.Robot"),
        (lambda: plot.workspace(PUMA, 0), "samples must be between 1"),
        (lambda: plot.singularities(PUMA, np.zeros((1, 6))), r"shape \(N, 6\) with N >= 2"),
        (lambda: plot.singularities(PUMA, np.zeros((4, 6)), t=[0, 1]), "t must have shape"),
        (lambda: plot.timeseries(SimpleNamespace(t=np.arange(3.0), q=np.zeros((4, 6)))),
         "q must have shape"),
        (lambda: plot.timeseries(MOTION, fields=["qdd"]), "has no field 'qdd'"),
        (lambda: plot.scene(PUMA, np.zeros(5)), r"q must have shape \(6,\)"),
    ],
)  # fmt: skip
def test_other_mistakes_name_what_was_wrong(call, match):
    with nothing_drawn(), pytest.raises(armkit.InputError, match=match):
        call()


def test_one_finiteness_check_for_the_api_and_the_pictures():
    """Issue 20, item 6: the pictures check NaN and infinity with the API's own check (one
    function, one message), led by the function's name."""
    from armkit import _inputs
    from armkit.plot import checks

    assert checks.check_finite is _inputs.check_finite
    with (
        nothing_drawn(),
        pytest.raises(
            armkit.InputError, match=r"^armkit\.plot\.arm: q must be finite; q\[1\] is nan$"
        ),
    ):
        plot.arm(armkit.load("planar-2r"), [0.3, math.nan])
