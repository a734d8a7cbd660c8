"""The built-in robots, loaded once for all the armkit.symbolic tests, so that their
symbolic models (and the derivations cached on them) are shared between test files."""

from __future__ import annotations

from functools import cache

import numpy as np

import armkit
from conftest import random_inertia, random_transform


@cache
def builtin(name: str) -> armkit.Robot:
    return armkit.load(name)


def rel(got: object, want: object) -> float:
    """max |got - want| relative to max(1, max |want|)."""
    want = np.asarray(want, dtype=float)
    err = np.max(np.abs(np.asarray(got, dtype=float) - want))
    return float(err) / max(1.0, float(np.max(np.abs(want))))


def general_chain(seed: int) -> armkit.Robot:
    """A general chain (placements and axes, one axis oblique) RPRP, with armature, base,
    tool and gravity in no particular direction."""
    rng = np.random.default_rng(seed)
    n = 4
    placements = [random_transform(rng) for _ in range(n)]
    axes = [[0, 0, 1], [1, 0, 0], rng.normal(size=3), [0, -1, 0]]
    links = [
        dict(
            mass=rng.uniform(0.5, 2),
            com=rng.uniform(-0.2, 0.2, 3),
            inertia=random_inertia(rng),
            armature=0.01 * k,
        )
        for k in range(n)
    ]
    return armkit.Robot.from_placements(
        placements,
        axes,
        "RPRP",
        links=links,
        base=random_transform(rng),
        tool=random_transform(rng),
        gravity=[0.5, -2.0, -9.0],
    )
