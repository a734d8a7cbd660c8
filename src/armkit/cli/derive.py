"""``armkit derive``: the notes' formulas of a robot (armkit.symbolic): T, J, det J, the
equations of motion, the Christoffel symbols, as text, LaTeX or JSON."""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import InputError
from ._common import UsageError, add_robot, emit, load_robot, vector_arg

WHAT = ("fk", "jacobian", "det", "dynamics", "christoffel")
_ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")
_LONG = 2000  # characters: longer entries are summarised in text output (unless --full)


def register(sub: Any) -> None:
    p = sub.add_parser(
        "derive",
        help="formulas: T, J, det J, D C g and tau, Christoffel symbols (sympy)",
        description="The robot's formulas in the joint symbols q1..qn (qd1.., qdd1..), "
        "derived by armkit.symbolic: forward kinematics T_world_ee, the Jacobian built "
        "column by column (notes §3), its determinant and where it vanishes, the "
        "Euler-Lagrange equations D(q) qdd + C(q, qd) qd + g(q) = tau (notes §5), the "
        "Christoffel symbols c_ijk (Spong's indices). Small arms come out simplified; "
        "6- and 7-joint arms' dynamics stay as derived (long).",
    )
    add_robot(p)
    p.add_argument("--what", choices=WHAT, default="fk", help="what to derive (default fk)")
    p.add_argument(
        "--symbolic-parameters",
        action="store_true",
        help="name the robot's numbers (a1, alpha1, d2, m1, c1x, I1zz, g, ...) and list "
        "their values",
    )
    out = p.add_mutually_exclusive_group()
    out.add_argument("--latex", action="store_true", help="print LaTeX")
    out.add_argument("--json", action="store_true", help="print JSON (expressions as text)")
    p.add_argument("--link", metavar="K", help="jacobian: of a point of link K (1..n or a name)")
    p.add_argument("--point", metavar="X,Y,Z", help="jacobian: the point, in frame {K}")
    p.add_argument(
        "--frame", choices=("world", "ee", "local"), default="world", help="jacobian: axes"
    )
    p.add_argument(
        "--rows",
        metavar="R",
        help="det: the rows of J to use, e.g. x,y,z (default: all six for 6 joints, J_v for "
        "3, else the nonzero rows)",
    )
    p.add_argument("--no-simplify", action="store_true", help="print the formulas as derived")
    p.add_argument("--full", action="store_true", help="print long formulas in full")
    p.set_defaults(func=cmd_derive)


def _text(e: Any, full: bool) -> str:
    s = str(e)
    if full or len(s) <= _LONG:
        return s
    return f"<{len(s)} characters; --full prints it, --json gives it whole>"


def _link(text: str | None) -> Any:
    if text is None:
        return None
    return int(text) if text.lstrip("-").isdigit() else text


def cmd_derive(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot)
    import sympy as sp

    from .. import symbolic as S

    params = "symbolic" if args.symbolic_parameters else "numeric"
    simplify: Any = False if args.no_simplify else "auto"
    srobot = S.symbolic_robot(robot, params)
    q = srobot.q
    head = (
        f"{robot.name} ({robot.structure}), {robot.convention} "
        f"{'DH' if robot.convention != 'general' else 'chain'}; joint symbols "
        f"{', '.join(map(str, q))}"
    )
    data: dict[str, Any] = {
        "robot": robot.name,
        "what": args.what,
        "joint_symbols": {k: [str(s) for s in v] for k, v in srobot.symbols._asdict().items()},
    }
    if srobot.values:
        data["parameters"] = {str(k): v for k, v in srobot.values.items()}
    lines = [head]
    latex: list[str] = []
    try:
        if args.what == "fk":
            T = S.fk(srobot, simplify=simplify)
            data["T_world_ee"] = [[str(x) for x in row] for row in T.tolist()]
            lines.append("T_world_ee = base A_1(q1) ... A_n(qn) tool:")
            lines += _entries("T", T, args.full)
            latex.append(rf"T^{{world}}_{{ee}} = {S.latex(T)}")
        elif args.what == "jacobian":
            point = vector_arg(args.point, "--point", 3) if args.point else None
            J = S.jacobian(srobot, _link(args.link), point, args.frame, simplify=simplify)
            data["jacobian"] = [[str(x) for x in row] for row in J.tolist()]
            where = "the end effector" if args.link is None else f"link {args.link}"
            lines.append(
                f"J = [J_v; J_w] ({J.rows} x {J.cols}) of {where}, {args.frame} axes; "
                "column i: the velocity when joint i alone moves at unit speed"
            )
            lines += _entries("J", J, args.full, rows=_ROWS)
            latex.append(rf"J = {S.latex(J)}")
        elif args.what == "det":
            det = S.jacobian_det(srobot, args.rows, simplify=not args.no_simplify)
            data["det"] = str(det)
            zeros = S.where_zero(det)
            data["zero_when"] = [
                {"factor": str(f), "solutions": None if sol is None else str(sol)}
                for f, sol in zeros
            ]
            lines.append(f"det J = {_text(det, args.full)}")
            latex.append(rf"\det J = {S.latex(det)}")
            if zeros:
                lines.append("det J = 0 when:")
            for f, sol in zeros:
                if sol is None:
                    lines.append(f"  {f} = 0")
                elif sol == sp.S.EmptySet:
                    lines.append(f"  {f} = 0: never (no real solution)")
                else:
                    lines.append(f"  {f} = 0: {next(iter(f.free_symbols))} in {sol}")
            if not zeros:
                lines.append("det J is never 0" if det != 0 else "det J is 0 everywhere")
        elif args.what == "dynamics":
            eom = S.equations_of_motion(srobot, simplify=simplify)
            data["D"] = [[str(x) for x in row] for row in eom.D.tolist()]
            data["C"] = [[str(x) for x in row] for row in eom.C.tolist()]
            data["g"] = [str(x) for x in eom.g]
            data["tau"] = [str(x) for x in eom.tau]
            lines.append("D(q) qdd + C(q, qd) qd + g(q) = tau (notes §5):")
            lines += _entries("D", eom.D, args.full)
            lines += _entries("C", eom.C, args.full)
            lines += [f"  g[{k + 1}] = {_text(x, args.full)}" for k, x in enumerate(eom.g)]
            lines += [f"  tau{k + 1} = {_text(x, args.full)}" for k, x in enumerate(eom.tau)]
            latex.append(eom.latex())
        else:
            c = S.christoffel(srobot, simplify=simplify)
            n = srobot.n
            found = {}
            for i in range(n):
                for j in range(i, n):
                    for k in range(n):
                        if c[i, j, k] != 0:
                            found[f"c_{i + 1}{j + 1}{k + 1}"] = c[i, j, k]
            data["christoffel"] = {k: str(v) for k, v in found.items()}
            lines.append(
                "Christoffel symbols c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k), "
                "c_ijk = c_jik; the nonzero ones with i <= j:"
            )
            lines += [f"  {k} = {_text(v, args.full)}" for k, v in found.items()]
            if not found:
                lines.append("  (all zero)")
            latex += [rf"c_{{{k[2:]}}} &= {S.latex(v)}" for k, v in found.items()]
    except InputError as e:  # a mistake in the options (rows, link, point)
        raise UsageError(str(e)) from None
    if srobot.values:
        lines.append("parameters: " + ", ".join(f"{k} = {v:g}" for k, v in srobot.values.items()))
    if args.latex:
        body = latex[0] if len(latex) == 1 else "\\begin{aligned}\n" + " \\\\\n".join(latex)
        if len(latex) > 1:
            body += "\n\\end{aligned}"
        print(body)
        return 0
    emit(args, data, "\n".join(lines))
    return 0


def _entries(name: str, M: Any, full: bool, rows: tuple[str, ...] | None = None) -> list[str]:
    out = []
    for i in range(M.rows):
        for j in range(M.cols):
            r = rows[i] if rows else str(i + 1)
            out.append(f"  {name}[{r},{j + 1}] = {_text(M[i, j], full)}")
    return out
