"""``armkit identify``: a robot's base parameters from a CSV file of measured joint data
(armkit.identify), the identified model written as a robot file."""

from __future__ import annotations

import argparse
from typing import Any

from ..identification import identify
from ._common import add_chain, emit, robot_arg, vector_arg


def register(sub: Any) -> None:
    p = sub.add_parser(
        "identify",
        help="identify a robot's inertial parameters from measured joint data (CSV)",
        description="Estimate the base parameters (the combinations of masses, first "
        "moments and inertias the torques determine) from a CSV file of joint data with a "
        "header t, q1..qn, tau1..taun (optional qd1..qdn, qdd1..qddn: derived from q by a "
        "zero-phase low-pass when missing), by least squares on the regressor "
        "tau = Y(q, qd, qdd) beta; print them with their standard deviations and the "
        "residuals, and fit a physically consistent model (--out writes it).",
    )
    p.add_argument("data", metavar="DATA.csv", help="the measured joint data")
    p.add_argument("--robot", required=True, metavar="ROBOT",
                   help="the arm's model: a built-in name, a robot file or a URDF file "
                   "(its geometry is taken as known; its parameters are the prior)")  # fmt: skip
    add_chain(p)
    p.add_argument("--friction", action="store_true",
                   help="identify each joint's viscous and Coulomb friction too")  # fmt: skip
    p.add_argument("--armature", action="store_true", help="identify each joint's armature too")
    p.add_argument("--method", choices=("ols", "wls"), default="ols",
                   help="ordinary or (per joint) weighted least squares (default ols)")  # fmt: skip
    p.add_argument("--cutoff", metavar="HZ",
                   help="the low-pass cut-off for deriving qd, qdd (default a tenth of the "
                   "Nyquist frequency)")  # fmt: skip
    p.add_argument("--out", metavar="FILE", help="write the identified robot (YAML or .urdf)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.set_defaults(func=cmd_identify)


def cmd_identify(args: argparse.Namespace) -> int:
    from ..files import save

    robot = robot_arg(args)
    cutoff = float(vector_arg(args.cutoff, "--cutoff", 1)[0]) if args.cutoff else None
    found = identify(robot, args.data, method=args.method, friction=args.friction,
                     armature=args.armature, physical=True, cutoff=cutoff)  # fmt: skip
    text = found.table()
    if args.out:
        path = save(found.robot, args.out)
        text += f"\nthe identified robot: {path}"
    data = {
        "robot": robot.name,
        "method": found.method,
        "samples": found.samples,
        "cutoff_hz": found.cutoff,
        "condition_number": found.condition,
        "base_parameters": [
            {"name": nm, "expression": ex, "estimate": b, "std": s}
            for nm, ex, b, s in zip(
                found.base.names, found.base.expressions(), found.beta, found.std, strict=True
            )
        ],
        "residual_rms": found.residual_rms,
        "physical_rms": found.physical_rms,
        "out": args.out,
    }
    emit(args, data, text)
    return 0
