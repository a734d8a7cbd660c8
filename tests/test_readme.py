"""The README's tour runs as written, block after block, and its comments' numbers are
right: each is computed here again, from the textbook's formulas for Spong's arm."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).parents[1] / "README.md"


def blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


@pytest.fixture(scope="module")
def tour(tmp_path_factory):
    """Every Python block of the README run in order in one namespace (in a folder of
    its own: the tour writes pictures), with what each printed."""
    import contextlib
    import io
    import os

    text = README.read_text()
    scope: dict = {}
    out = io.StringIO()
    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("tour"))
    try:
        for k, block in enumerate(blocks(text)):
            with contextlib.redirect_stdout(out):
                exec(compile(block, f"README.md, block {k + 1}", "exec"), scope)
        scope["printed"] = out.getvalue()
        scope["files"] = sorted(p.name for p in Path().iterdir())
    finally:
        os.chdir(here)
    return scope


def test_the_readme_opens_with_the_two_commands_and_the_tour():
    text = README.read_text()
    head = text.split("## ")[0]
    assert "make demo" in head and "make test" in head
    sections = re.findall(r"^## (.+)$", text, flags=re.M)
    assert sections[0] == "A five-minute tour" and "Define your own arm" in sections[:3]
    assert {"Speed", "Errors", "Development", "Documentation"} <= set(sections)
    tour = text.split("## A five-minute tour")[1].split("\n## ")[0]
    for step in ("An arm", "The Jacobian", "A velocity solve", "Statics", "Dynamics",
                 "A simulation", "A picture", "The formulas"):  # fmt: skip
        assert f"**{step[:1]}" in tour or step in tour, step
    # a newcomer's page; the rest is in docs/ (raised from 320 for the three short
    # paragraphs past the notes: control, long chains, identification)
    assert len(text.splitlines()) < 340


def test_the_tour_runs_and_its_numbers_are_the_textbooks(tour):
    q1, q2 = 0.3, 1.2
    c1, s1, c12, s12 = np.cos(q1), np.sin(q1), np.cos(q1 + q2), np.sin(q1 + q2)
    J = np.array([[-s1 - s12, -s12], [c1 + c12, c12]])  # the planar arm's J_v, by hand
    np.testing.assert_allclose(tour["J"][:2], J, atol=1e-12)
    text = README.read_text()
    qdot = np.linalg.solve(J, [0.0, 0.1])
    np.testing.assert_allclose(tour["sol"].qdot, qdot, rtol=1e-12)
    assert f"# [ {qdot[0]:.3f} {qdot[1]:.3f}] inverse True" in text
    w = abs(np.sin(q2))  # l1 = l2 = 1: w = |det J| = |sin q2|
    assert f"manipulability {w:.3f}" in text and f"manipulability {w:.3g}" in tour["printed"]
    # holding itself (lc = 1/2, m = 1, g = 9.81 along -y) and 2 kg at the hand
    g = 9.81 * np.array([1.5 * c1 + 0.5 * c12, 0.5 * c12])
    hand = 2 * 9.81 * np.array([c1 + c12, c12])
    tau = g + hand
    np.testing.assert_allclose(tour["tau"], tau, rtol=1e-12)
    assert f"# [{tau[0]:.1f}  {tau[1]:.2f}] N m" in text
    cap = (50 - g[0]) / (9.81 * (c1 + c12))  # joint 1: its own weight, then the mass
    assert tour["cap"].value == pytest.approx(cap, rel=1e-9) and tour["cap"].limiting_joint == 1
    assert f"# {cap:.6g}, limited by joint 1" in text
    d11 = 5 / 3 + np.cos(q2)  # Spong: m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 c2) + I1 + I2
    d12 = 1 / 3 + 0.5 * np.cos(q2)
    np.testing.assert_allclose(tour["D"], [[d11, d12], [d12, 1 / 3]], rtol=1e-12)
    assert f"# [[{d11:.3f} {d12:.3f}] [{d12:.3f} {1 / 3:.3f}]]" in text
    np.testing.assert_allclose(tour["back"], 0.0, atol=1e-12)
    assert tour["tr"].status == ("completed",) and tour["tr"].t[-1] == 2.0
    assert {"arm.png", "swing.png", "swing.gif"} <= set(tour["files"])
    assert "I1 + I2 + lc1**2*m1 + m2*(a1**2 + 2*a1*lc2*cos(q2) + lc2**2)" in tour["printed"]
    assert "det J[x, y] = sin(q2)" in tour["printed"]
    assert tour["tall"].method == "left_pinv" and not tour["tall"].exact


def test_the_robot_file_of_the_readme_loads_as_written(tmp_path):
    import warnings

    import armkit

    (yaml,) = re.findall(r"```yaml\n(.*?)```", README.read_text(), flags=re.S)
    path = tmp_path / "my_arm.yaml"
    path.write_text(yaml)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a plausible arm: no warning
        robot = armkit.load(path)
    assert robot.n == 2 and robot.has_inertia and robot.links[1].qlim == (-3.0, 3.0)
