"""``armkit derive``, as a user runs it (clirun.run)."""

from __future__ import annotations

import json

import pytest
import sympy as sp

import armkit
from clirun import assert_user_error, run

RPR = """\
name: rpr
convention: standard
angles: degrees
links:
  - {joint: revolute}
  - {joint: prismatic, d: 10, a: 9, alpha: 90}
  - {joint: revolute, a: 5}
"""


@pytest.fixture(scope="module")
def rpr_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("robots") / "rpr.yaml"
    path.write_text(RPR)
    return str(path)


def test_det_of_the_rpr_arm_and_where_it_vanishes(rpr_file):
    out = run("derive", rpr_file, "--what", "det").stdout
    assert "det J_v = -5*(5*cos(q3) + 9)*sin(q3)" in out
    assert "det J_v: the rows x, y, z of J = [J_v; J_w] (armkit's choice" in out
    assert "sin(q3) = 0: q3 in {0, pi}" in out
    assert "5*cos(q3) + 9 = 0: never (no real solution)" in out


PLANAR_RPR = """\
name: rpr-planar
convention: standard
links:
  - {joint: revolute, d: 0.5, alpha: -pi/2}
  - {joint: prismatic, alpha: pi/2}
  - {joint: revolute, a: 0.3}
"""


def test_det_of_an_arm_in_a_plane_is_zero_for_every_q_and_says_why(tmp_path):
    """Issue 21, item 1: an RPR arm moving in the plane z = 0.5. det J_v is 0 for every q
    (its row z is 0): the output says so, names the rows, and points to the rows that are
    not 0 (x, y, wz), whose determinant is -q2."""
    path = tmp_path / "rpr.yaml"
    path.write_text(PLANAR_RPR)
    out = run("derive", str(path), "--what", "det").stdout
    assert "det J_v: the rows x, y, z of J" in out
    assert "det J_v = 0 for every q: row z of J is 0 at every q" in out
    assert "--rows x,y,wz" in out
    out = run("derive", str(path), "--what", "det", "--rows", "x,y,wz").stdout
    assert "det J[x, y, wz] = -q2" in out and "q2 = 0: q2 in {0}" in out
    data = json.loads(run("derive", str(path), "--what", "det", "--json").stdout)
    assert data["det"] == "0" and data["zero_for_every_q"] is True
    assert data["rows"] == ["x", "y", "z"] and data["block"] == "J_v"
    help_text = run("derive", "--help").stdout
    assert "J_v = x,y,z for 3" in " ".join(help_text.split())


def test_dynamics_of_the_elbow_arm_as_json_and_christoffel_symbols_as_latex():
    data = json.loads(run("derive", "planar-2r", "--what", "dynamics", "--json").stdout)
    q2 = sp.Symbol("q2")
    assert sp.simplify(sp.sympify(data["D"][0][0]) - (sp.Rational(5, 3) + sp.cos(q2))) == 0
    assert data["joint_symbols"]["qd"] == ["qd1", "qd2"]
    assert len(data["C"]) == 2 and len(data["g"]) == 2 and len(data["tau"]) == 2
    tex = run("derive", "planar-2r", "--what", "christoffel", "--latex").stdout
    assert r"c_{121} &= - \frac{\sin{\left(q_{2} \right)}}{2}" in tex


def test_symbolic_parameters_and_the_jacobian_of_a_point_as_text():
    out = run(
        "derive",
        "planar-2r",
        "--what",
        "jacobian",
        "--link",
        "1",
        "--point",
        "0.5,0,0",
        "--symbolic-parameters",
    ).stdout
    assert "J[vx,1] = (-a1 - 1/2)*sin(q1)" in out and "J[wz,2] = 0" in out
    assert "parameters: a1 = 1" in out


@pytest.mark.parametrize(
    "args, fragments, code",
    [
        (["derive", "planar-2r", "--what", "speed"], ["invalid choice"], 2),
        (["derive", "planar-2r", "--what", "det", "--rows", "x,y,z"], ["square block"], 2),
        (["derive", "planar-2r", "--what", "fk", "--latex", "--json"], ["not allowed"], 2),
        (["derive", "nosuchrobot"], ["no built-in robot or file named 'nosuchrobot'"], 2),
    ],
)
def test_user_mistakes_are_one_line_errors(args, fragments, code):
    proc = run(*args, check=False)
    assert_user_error(proc, *fragments)
    assert proc.returncode == code  # 2: every user mistake (cli/__init__.py)


def test_long_formulas_are_printed_as_common_subexpressions(monkeypatch, capsys):
    # in-process, with the threshold lowered: a 7-joint arm's dynamics take seconds
    from armkit.cli import derive, main

    monkeypatch.setattr(derive, "_SHARED", 20)
    assert main(["derive", "planar-2r", "--what", "dynamics", "--no-simplify"]) == 0
    out = capsys.readouterr().out
    assert "common subexpressions named x0, x1" in out and "D[1,1]" not in out
    assert main(["derive", "planar-2r", "--what", "dynamics", "--no-simplify", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    names = {name for name, _ in data["subexpressions"]}
    assert len(names) > 5 and set(data["D"][0][0].replace("*", " ").split()) & names
    values = dict(zip(sp.symbols("q1:3 qd1:3 qdd1:3"), [0.1, 0.2] * 3, strict=True))
    for name, text in data["subexpressions"]:  # each in terms of the ones before it
        values[sp.Symbol(name)] = float(sp.sympify(text).subs(values))
    d11 = float(sp.sympify(data["D"][0][0]).subs(values))
    assert d11 == pytest.approx(armkit.mass_matrix(armkit.load("planar-2r"), [0.1, 0.2])[0, 0])
    assert main(["derive", "planar-2r", "--what", "dynamics", "--no-simplify", "--full"]) == 0
    assert "  x0 = " in capsys.readouterr().out
