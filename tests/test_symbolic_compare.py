"""armkit.symbolic.compare, "check my answer"."""

from __future__ import annotations

import pytest
import sympy as sp

import armkit
import armkit.symbolic as S
from symbolic_robots import builtin

q1, q2, q3 = sp.symbols("q1 q2 q3")  # a student's plain symbols
s1, c1, s3, c3 = sp.sin(q1), sp.cos(q1), sp.sin(q3), sp.cos(q3)


def rpr_jv() -> sp.Matrix:
    arm = S.robot_from_dh([(0, 0, 0, 0), (0, 10, 9, sp.pi / 2), (0, 0, 5, 0)], joints="RPR")
    return S.jacobian(arm)[:3, :]


def hand_typed_jv() -> list:
    return [[-s1 * (9 + 5 * c3), 0, -5 * s3 * c1],
            [c1 * (9 + 5 * c3), 0, -5 * s1 * s3],
            [0, 1, 5 * c3]]  # fmt: skip


def test_a_correct_answer_in_another_form_is_equal():
    mine = hand_typed_jv()
    mine[0][0] = -9 * s1 - 5 * s1 * c3  # expanded
    mine[2][2] = 5 * sp.cos(-q3)  # even function
    result = S.compare(mine, rpr_jv())
    assert result.equal and result.method == "symbolic" and not result.differences
    assert "matches the reference: all 9 entries agree exactly" in result.explain()


def test_a_typo_is_found_and_named():
    mine = hand_typed_jv()
    mine[1][2] = -5 * c1 * s3  # typo: cos q1 for sin q1
    result = S.compare(sp.Matrix(mine), rpr_jv())
    assert not result.equal and len(result.differences) == 1
    d = result.differences[0]
    assert d.index == (1, 2) and d.where == "entry [1, 2] (row 2, column 3)"
    assert d.expected == -5 * sp.sin(sp.Symbol("q1", real=True)) * sp.sin(
        sp.Symbol("q3", real=True)
    )
    assert d.point is not None and abs(d.your_value - d.expected_value) > 1e-6
    sub = {s: d.point[s] for s in d.point}
    assert float(d.yours.subs(sub)) == pytest.approx(d.your_value)
    assert "1 of 9 entries differ" in result.explain() and "row 2, column 3" in str(d)


def test_text_answers_and_a_spong_mass_matrix():
    D = S.mass_matrix(builtin("planar-2r"))
    right = [["5/3 + cos(q2)", "1/3 + cos(q2)/2"], ["1/3 + cos(q2)/2", "1/3"]]
    assert S.compare(right, D).equal
    wrong = [["5/3 + cos(q2)", "1/3 + cos(q2)"], ["1/3 + cos(q2)/2", "1/3"]]
    result = S.compare(wrong, D)
    assert [d.index for d in result.differences] == [(0, 1)]


def test_numeric_when_sympy_cannot_decide():
    x = sp.Symbol("x", positive=True)
    result = S.compare(sp.sqrt(x**2 + 2 * x + 1) * sp.cos(q1) ** 2 + (x + 1) * s1**2, x + 1)
    assert result.equal  # decided by sympy's simplify or at random points
    bad = S.compare(sp.sqrt(x**2 + 1), x + 1)
    assert not bad.equal and bad.differences[0].point is not None


def test_floats_are_compared_to_a_tolerance():
    g = S.gravity_torques(builtin("planar-2r"))
    mine = [[14.715 * sp.cos(q1) + 4.905 * sp.cos(q1 + q2)], [4.905 * sp.cos(q1 + q2)]]
    assert S.compare(mine, g).equal
    mine[1][0] = 4.9 * sp.cos(q1 + q2)
    assert not S.compare(mine, g).equal


def test_shapes_and_symbols_are_reported():
    result = S.compare([[1, 2]], sp.Matrix([[1], [2]]))
    assert not result.equal and result.method == "shape" and "shape (1, 2)" in result.explain()
    l3 = sp.Symbol("l3")
    result = S.compare([l3 * c1], [c1])
    assert not result.equal and "l3, which the reference does not" in result.explain()
    assert S.compare(sp.cos(q1) ** 2 + sp.sin(q1) ** 2, 1).equal  # scalars
    assert bool(S.compare(q1, q1)) is True


@pytest.mark.parametrize(
    "user, ref, kwargs, fragment",
    [
        ([[1, 2], [3]], [[1, 2], [3, 4]], {}, "rows of different lengths"),
        ([object()], [1], {}, "your answer"),
        (["1 +"], [1], {}, "not a formula"),
        ([1], [1], {"samples": 0}, "samples"),
        ([1], [1], {"tol": 0}, "tol"),
    ],
)
def test_bad_input_is_a_clear_error(user, ref, kwargs, fragment):
    with pytest.raises(armkit.InputError, match=fragment):
        S.compare(user, ref, **kwargs)
