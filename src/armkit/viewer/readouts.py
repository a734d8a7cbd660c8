"""What the view shows for one configuration, from armkit's public API (no viser here).

:func:`readouts` makes one :class:`Readouts` per slider move: the frames
(``armkit.fk_all``), the Jacobian (``armkit.jacobian``) and its singularity report
(``armkit.singularity``, whose ``explain()`` is the panel's text), the force ellipsoid
(``armkit.force_ellipsoid``), the gravity torques (``armkit.gravity_torques``) and
``tau = J^T F`` for the wrench of the panel (``armkit.joint_torques``). :func:`html` writes
them as the panel's table: each number shown rounded, with its full value in a
``data-value`` attribute (the browser test reads those).
"""

from __future__ import annotations

import html as _html
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..kinematics import fk_all, jacobian
from ..model import Robot
from ..singularity import SingularityReport, singularity
from ..statics import ForceEllipsoid, force_ellipsoid, gravity_torques, joint_torques

Array = NDArray[np.float64]

WRENCH_NAMES = ("fx", "fy", "fz", "nx", "ny", "nz")


@dataclass(frozen=True, eq=False)
class Readouts:
    """One configuration as the view shows it.

    Attributes:
        q: the joint values, ``(n,)``.
        frames: ``T_world_i`` of frames {0} ... {n}, ``(n+1, 4, 4)``.
        T_world_ee: the end effector, the tool included, ``(4, 4)``.
        J: the Jacobian at the end effector, ``(6, n)`` (rows ``[J_v; J_omega]``).
        report: ``armkit.singularity(J)``.
        det: ``det J`` for a square J (six joints), else None.
        force: the force ellipsoid of the position rows.
        gravity: ``g(q)``, ``(n,)``, or None for a robot without masses.
        wrench: ``F = [f; n]``, ``(6,)``; ``tau``: ``J^T F``, ``(n,)``.
    """

    q: Array
    frames: Array
    T_world_ee: Array
    J: Array
    report: SingularityReport
    det: float | None
    force: ForceEllipsoid
    gravity: Array | None
    wrench: Array
    tau: Array

    @property
    def sigma_min(self) -> float:
        return float(self.report.singular_values[-1])


def readouts(robot: Robot, q: Array, wrench: Array) -> Readouts:
    frames = fk_all(robot, q)
    J = jacobian(robot, q)
    return Readouts(
        q=q,
        frames=frames,
        T_world_ee=frames[-1] @ robot.tool,
        J=J,
        report=singularity(J),
        det=float(np.linalg.det(J)) if J.shape[0] == J.shape[1] else None,
        force=force_ellipsoid(robot, q),
        gravity=gravity_torques(robot, q) if robot.has_inertia else None,
        wrench=wrench,
        tau=joint_torques(robot, q, wrench),
    )


def _num(name: str, v: float, digits: int = 5) -> str:
    shown = "0" if v == 0 else f"{v:.{digits}g}"
    return f'<span data-armkit="{name}" data-value="{float(v)!r}">{shown}</span>'


def _row(label: str, cells: str) -> str:
    return f"<tr><th style='text-align:left;padding-right:8px'>{label}</th><td>{cells}</td></tr>"


def html(r: Readouts, joint_names: tuple[str, ...], tau_units: tuple[str, ...]) -> str:
    """The readouts as the panel's HTML (names escaped: they come from the robot file)."""
    rep = r.report
    T = r.T_world_ee
    matrix = "<br>".join(
        " ".join(_num(f"T_world_ee[{i}][{j}]", T[i, j], 4) for j in range(4)) for i in range(4)
    )
    rows = [
        _row("T_world_ee", f"<span style='font-family:monospace'>{matrix}</span>"),
        _row("rank J", _num("rank", rep.rank) + f" of {len(rep.singular_values)}"),
        _row("σ_min", _num("sigma_min", r.sigma_min)),
        _row("condition", _num("condition", rep.condition)),
        _row("manipulability", _num("manipulability", rep.manipulability)),
        _row(
            "det J",
            _num("det", r.det) if r.det is not None else f"— (J is 6 × {r.J.shape[1]})",
        ),
    ]
    names = [_html.escape(n) for n in joint_names]
    if r.gravity is not None:
        cells = "<br>".join(
            f"{n}: {_num(f'gravity[{i}]', g)} {u}"
            for i, (n, g, u) in enumerate(zip(names, r.gravity, tau_units, strict=True))
        )
        rows.append(_row("g(q)", cells))
    else:
        rows.append(_row("g(q)", "— (the robot file gives no masses)"))
    words = _html.escape(rep.explain())
    return (
        "<table style='font-size:0.8em'>" + "".join(rows) + "</table>"
        f"<pre data-armkit='explain' style='font-size:0.7em;white-space:pre-wrap'>{words}</pre>"
    )


def tau_html(r: Readouts, joint_names: tuple[str, ...], tau_units: tuple[str, ...]) -> str:
    names = [_html.escape(n) for n in joint_names]
    cells = "<br>".join(
        f"{n}: {_num(f'tau[{i}]', t)} {u}"
        for i, (n, t, u) in enumerate(zip(names, r.tau, tau_units, strict=True))
    )
    return f"<div style='font-size:0.8em'>τ = Jᵀ F:<br>{cells}</div>"
