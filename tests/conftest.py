"""Shared fixtures: the test robots of the acceptance criteria, and hypothesis settings."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import armkit

sys.path.insert(0, str(Path(__file__).parent))

settings.register_profile(
    "armkit",
    deadline=None,  # the first call of a kernel may compile it
    max_examples=40,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "armkit"))


def random_inertia(rng: np.random.Generator, scale: float = 0.1) -> np.ndarray:
    """A physically valid inertia tensor: principal moments obeying the triangle
    inequality, in random axes."""
    a, b, c = rng.uniform(0.1, 1.0, 3) * scale  # moments from a box a x b x c
    moments = np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 12.0
    Qm, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Qm @ np.diag(moments) @ Qm.T


def random_transform(rng: np.random.Generator) -> np.ndarray:
    Qm, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(Qm) < 0:
        Qm[:, 0] *= -1
    T = np.eye(4)
    T[:3, :3] = Qm
    T[:3, 3] = rng.uniform(-0.5, 0.5, 3)
    return T


def random_chain(
    seed: int, n: int = 7, convention: str = "standard", inertia: bool = True
) -> armkit.Robot:
    """A random chain: mixed joint types, nonzero offsets, a base and a tool, random
    physically valid inertial parameters."""
    rng = np.random.default_rng(seed)
    kinds = ["revolute", "prismatic"]
    rows = []
    for i in range(n):
        kind = kinds[i % 3 == 1]  # R P R R P R R ...
        row = dict(
            joint=kind,
            a=rng.uniform(-0.5, 0.5),
            alpha=rng.uniform(-np.pi, np.pi),
            d=rng.uniform(-0.5, 0.5),
            theta=rng.uniform(-np.pi, np.pi),
            qlim=(-2.5, 2.5) if kind == "revolute" else (-0.4, 0.6),
        )
        if inertia:
            row.update(
                mass=rng.uniform(0.2, 3.0),
                com=rng.uniform(-0.2, 0.2, 3),
                inertia=random_inertia(rng),
            )
        rows.append(row)
    return armkit.Robot.from_dh(
        rows,
        convention=convention,  # type: ignore[arg-type]
        name=f"random-{convention}-{seed}",
        base=random_transform(rng),
        tool=random_transform(rng),
        gravity=rng.normal(size=3) * 5,
    )


# The robots of the acceptance criteria: the PUMA 560, the Stanford arm (a prismatic
# joint), a modified-DH 7-joint arm (the Panda) and random mixed chains with base and tool.
ACCEPTANCE = ["puma560", "stanford", "panda", "random-standard", "random-modified"]


def make_robot(name: str) -> armkit.Robot:
    if name == "random-standard":
        return random_chain(11, convention="standard")
    if name == "random-modified":
        return random_chain(12, convention="modified")
    return armkit.load(name)


@pytest.fixture(params=ACCEPTANCE)
def robot(request: pytest.FixtureRequest) -> armkit.Robot:
    return make_robot(request.param)


@pytest.fixture(params=armkit.robots.names())
def builtin(request: pytest.FixtureRequest) -> armkit.Robot:
    return armkit.load(request.param)


@pytest.fixture(autouse=True, scope="session")
def _symbolic_cache_in_a_temporary_folder(tmp_path_factory: pytest.TempPathFactory):
    """armkit.symbolic keeps compiled formulas in ``$ARMKIT_CACHE_DIR`` (default
    ``~/.cache/armkit``): the tests keep theirs in a folder of their own."""
    old = os.environ.get("ARMKIT_CACHE_DIR")
    os.environ["ARMKIT_CACHE_DIR"] = str(tmp_path_factory.mktemp("armkit-cache"))
    yield
    if old is None:
        os.environ.pop("ARMKIT_CACHE_DIR", None)
    else:
        os.environ["ARMKIT_CACHE_DIR"] = old
