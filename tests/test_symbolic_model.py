"""armkit.symbolic models: joint symbols, robots from tables of expressions, what a table
may not contain (joint-symbol names, non-expressions), printing."""

from __future__ import annotations

import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

import armkit
import armkit.symbolic as S
from symbolic_robots import builtin


def test_joint_symbols():
    q, qd, qdd = S.joint_symbols(builtin("puma560"))
    assert [s.name for s in q] == [f"q{i}" for i in range(1, 7)]
    assert qd[0] == sp.Symbol("qd1", real=True) and qdd[5].name == "qdd6"
    assert S.joint_symbols(2).q == (sp.Symbol("q1", real=True), sp.Symbol("q2", real=True))
    with pytest.raises(armkit.InputError, match="number of joints"):
        S.joint_symbols(0)


def test_fk_all_and_cse():
    frames = S.fk_all(builtin("planar-2r"))
    q1, q2 = S.joint_symbols(2).q
    assert len(frames) == 3 and frames[0] == sp.eye(4)
    assert frames[2][0, 3] == sp.cos(q1) + sp.cos(q1 + q2)
    eom = S.equations_of_motion(builtin("cylindrical"), simplify=False)
    repl, (D, C, g) = eom.cse()
    assert D.shape == (3, 3) and C.shape == (3, 3) and g.shape == (3, 1) and len(repl) >= 5
    # substituting the replacements back (last first) gives D again
    d33 = D[2, 2]
    for s, e in reversed(repl):
        d33 = d33.xreplace({s: e})
    assert not d33.free_symbols & {s for s, _ in repl}
    assert S.compare(d33, eom.D[2, 2]).equal


def test_latex_names_and_reprs():
    q1, qd1, qdd1 = sp.symbols("q1 qd1 qdd1", real=True)
    I1zz, c2x = sp.symbols("I1zz c2x")
    tex = S.latex(I1zz * qdd1 + c2x * qd1**2 * sp.sin(q1))
    assert r"I_{1,zz}" in tex and r"\dot{q}_{1}^{2}" in tex and r"\ddot{q}_{1}" in tex
    assert r"c_{2,x}" in tex
    assert S.latex(sp.Matrix([[q1]])).startswith(r"\begin{bmatrix}")
    text = repr(S.symbolic_robot(builtin("planar-2r"), "symbolic"))
    assert "theta = q1, d = 0, a = a1, alpha = 0" in text and "parameters: a1 = 1" in text


def test_robot_from_dh_checks_what_it_is_given():
    l1 = sp.Symbol("l1", positive=True)
    arm = S.robot_from_dh([{"a": l1, "mass": "m", "com": [0, 0, 0], "inertia": [1, 2, 2, 0, 0, 0]}])
    assert arm.links[0].inertia == sp.diag(1, 2, 2) and arm.masses == (sp.Symbol("m", real=True),)
    cases = [
        ([(0, 0, 0)], "4 entries"),
        ([{"alpha": 0, "lenght": 1}], "unknown field"),
        ([{"mass": -1}], "mass must be >= 0"),
        ([{"com": [1, 0, 0]}], "without a mass"),
        ([{"mass": 1, "inertia": [[1, 2, 0], [3, 1, 0], [0, 0, 1]]}], "symmetric"),
        ([{"mass": 1, "inertia": [1, 2]}], "3 principal moments"),
        ([{"mass": 1, "com": [0, 0]}], "expected 3 entries"),
        ([{"a": object()}], "expected a number"),
        ([{"a": [1, 2]}], "expected a number"),
        ([{"a": "l1 +"}], "not a formula"),
        ([{"a": "__import__('os').system('true')"}], "cannot read"),
        ([{"joint": "spherical"}], "'revolute' or 'prismatic'"),
        ([], "at least one row"),
    ]
    for rows, fragment in cases:
        with pytest.raises((armkit.InputError, armkit.ModelError), match=fragment):
            S.robot_from_dh(rows)
    with pytest.raises(armkit.InputError, match="joint types for 1 rows"):
        S.robot_from_dh([{}], joints="RP")
    with pytest.raises(armkit.InputError, match="the last row must be"):
        S.robot_from_dh([{}], base=sp.ones(4, 4))
    with pytest.raises(armkit.InputError, match="expected 3 entries"):
        S.robot_from_dh([{}], gravity=[0, 9.81])
    with pytest.raises(armkit.InputError, match="already a SymbolicRobot"):
        S.fk(arm, parameters="symbolic")


@given(
    name=st.sampled_from(["q", "qd", "qdd"]),
    k=st.integers(1, 12),
    field=st.sampled_from(["a", "alpha", "d", "theta"]),
)
def test_a_table_that_names_a_joint_symbol_is_refused(name, k, field):
    entry = sp.Symbol(f"{name}{k}") + 1  # the user's own q1 clashes with armkit's by name
    with pytest.raises(armkit.InputError, match="name of an armkit joint symbol"):
        S.robot_from_dh([{field: entry}])
    with pytest.raises(armkit.InputError, match="name of an armkit joint symbol"):
        S.robot_from_dh([{"mass": 1, "com": [0, 0, f"2*{name}{k}"]}])


@given(text=st.text(alphabet="l1+-*/()a. pisnco_[]{}'\"", min_size=1, max_size=16))
def test_any_text_entry_is_read_or_refused_clearly(text):
    try:
        S.robot_from_dh([{"a": text}])
    except armkit.InputError as e:
        assert "row 1, a" in str(e)
