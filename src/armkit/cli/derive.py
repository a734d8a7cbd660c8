"""``armkit derive``: the notes' formulas of a robot (armkit.symbolic): T, J, det J, the
equations of motion, the Christoffel symbols, as text, LaTeX or JSON."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from ..errors import InputError
from ._common import Command, UsageError, emit, load_robot, vector_arg

WHAT = ("fk", "jacobian", "det", "dynamics", "christoffel")
_ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")
_LONG = 2000  # characters: longer entries are summarised in text output (unless --full)
_SHARED = 20_000  # operations written out: more are printed as common subexpressions


DERIVE = Command(
    "derive",
    help="formulas: T, J, det J, D C g and tau, Christoffel symbols (sympy)",
    description="The robot's formulas in the joint symbols q1..qn (qd1.., qdd1..), derived by "
    "armkit.symbolic: forward kinematics T_world_ee, the Jacobian built column by column "
    "(notes §3), its determinant and where it vanishes, the Euler-Lagrange equations D(q) qdd "
    "+ C(q, qd) qd + g(q) = tau (notes §5), the Christoffel symbols c_ijk (Spong's indices). "
    "Small arms come out simplified; 6- and 7-joint arms' dynamics stay as derived (long).",
    options=(
        ("--what", dict(choices=WHAT, default="fk", help="what to derive (default fk)")),
        ("--symbolic-parameters", dict(action="store_true", help="name the robot's numbers (a1, "
                                       "alpha1, d2, m1, c1x, I1zz, g, ...) and list their "
                                       "values")),
        ("--latex", dict(action="store_true", help="print LaTeX")),
        ("--json", dict(action="store_true", help="print JSON (expressions as text)")),
        ("--link", dict(metavar="K", help="jacobian: of a point of link K (1..n or a name)")),
        ("--point", dict(metavar="X,Y,Z", help="jacobian: the point, in frame {K}")),
        ("--frame", dict(choices=("world", "ee", "local"), default="world", help="jacobian: "
                         "axes")),
        ("--rows", dict(metavar="R", help="det: the rows of J = [J_v; J_w] to take, names among "
                        "x,y,z,wx,wy,wz, as many as joints (default: all six for 6 joints; J_v "
                        "= x,y,z for 3; else the rows that are not 0 at every q, when there are "
                        "as many as joints); the output names the rows")),
        ("--no-simplify", dict(action="store_true", help="print the formulas as derived")),
        ("--full", dict(action="store_true", help="print long formulas in full")),
    ),
    exclusive=("--latex", "--json"),
)  # fmt: skip


def register(sub: Any) -> None:
    DERIVE.add(sub, cmd_derive)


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
    from .. import symbolic as S

    params = "symbolic" if args.symbolic_parameters else "numeric"
    simplify: Any = False if args.no_simplify else "auto"
    srobot = S.symbolic_robot(robot, params)
    head = (
        f"{robot.name} ({robot.structure}), {robot.convention} "
        f"{'DH' if robot.convention != 'general' else 'chain'}; joint symbols "
        f"{', '.join(map(str, srobot.q))}"
    )
    data: dict[str, Any] = {
        "robot": robot.name,
        "what": args.what,
        "joint_symbols": {k: [str(s) for s in v] for k, v in srobot.symbols._asdict().items()},
    }
    if srobot.values:
        data["parameters"] = {str(k): v for k, v in srobot.values.items()}
    # the results: (JSON key, text label of each entry, sympy value); notes after them
    results: list[tuple[str, list[str], Any]] = []
    lines = [head]
    after: list[str] = []
    latex: Any = None  # the LaTeX of a result short enough to write out
    try:
        if args.what == "fk":
            T = S.fk(srobot, simplify=simplify)
            lines.append("T_world_ee = base A_1(q1) ... A_n(qn) tool:")
            results.append(("T_world_ee", _labels("T", T), T))
            latex = lambda: rf"T^{{world}}_{{ee}} = {S.latex(T)}"  # noqa: E731
        elif args.what == "jacobian":
            point = vector_arg(args.point, "--point", 3) if args.point else None
            J = S.jacobian(srobot, _link(args.link), point, args.frame, simplify=simplify)
            where = "the end effector" if args.link is None else f"link {args.link}"
            lines.append(
                f"J = [J_v; J_w] ({J.rows} x {J.cols}) of {where}, {args.frame} axes; "
                "column i: the velocity when joint i alone moves at unit speed"
            )
            results.append(("jacobian", _labels("J", J, rows=_ROWS), J))
            latex = lambda: rf"J = {S.latex(J)}"  # noqa: E731
        elif args.what == "det":
            det = S.jacobian_det(srobot, args.rows, simplify=not args.no_simplify)
            results.append(("det", [f"det {det.block}"], det.value))
            latex = lambda: rf"\det {det.block} = {S.latex(det)}"  # noqa: E731
            _det_text(det, data, lines, after)
        elif args.what == "dynamics":
            eom = S.equations_of_motion(srobot, simplify=simplify)
            lines.append("D(q) qdd + C(q, qd) qd + g(q) = tau (notes §5):")
            n = srobot.n
            results += [
                ("D", _labels("D", eom.D), eom.D),
                ("C", _labels("C", eom.C), eom.C),
                ("g", [f"g[{k + 1}]" for k in range(n)], list(eom.g)),
                ("tau", [f"tau{k + 1}" for k in range(n)], list(eom.tau)),
            ]
            latex = eom.latex
        else:
            latex = _christoffel(srobot, simplify, lines, results, after)
    except InputError as e:  # a mistake in the options (rows, link, point)
        raise UsageError(str(e)) from None
    if srobot.values:
        after.append("parameters: " + ", ".join(f"{k} = {v:g}" for k, v in srobot.values.items()))
    _show(args, data, results, lines, after, latex)
    return 0


def _christoffel(
    srobot: Any, simplify: Any, lines: list, results: list, after: list
) -> Callable[[], str]:
    """``--what christoffel``: the nonzero symbols c_ijk with i <= j added to the results;
    returns the function that writes their LaTeX."""
    from .. import symbolic as S

    c = S.christoffel(srobot, simplify=simplify)
    n = srobot.n
    found = {}
    for i in range(n):
        for j in range(i, n):
            for k in range(n):
                if c[i, j, k] != 0:
                    found[f"c_{i + 1}{j + 1}{k + 1}"] = c[i, j, k]
    lines.append(
        "Christoffel symbols c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k), "
        "c_ijk = c_jik; the nonzero ones with i <= j:"
    )
    results.append(("christoffel", list(found), found))
    if not found:
        after.append("  (all zero)")

    def latex() -> str:
        rows = [rf"c_{{{k[2:]}}} &= {S.latex(v)}" for k, v in found.items()]
        return "\\begin{aligned}\n" + " \\\\\n".join(rows) + "\n\\end{aligned}"

    return latex


def _det_text(det: Any, data: dict, lines: list, after: list) -> None:
    """What ``--what det`` says beside the determinant: the rows it took (and whether
    armkit chose them), where it vanishes, or that it is 0 for every q and why."""
    from .. import symbolic as S

    name = f"det {det.block}"
    lines.append(
        f"{name}: the rows {', '.join(det.rows)} of J = [J_v; J_w]"
        + (" (armkit's choice; --rows takes others)" if det.chosen else "")
    )
    data.update(rows=list(det.rows), block=det.block)
    zeros = S.where_zero(det)
    data["zero_for_every_q"] = zeros.everywhere
    data["zero_when"] = [
        {"factor": str(f), "solutions": None if sol is None else str(sol)}
        for f, sol in zeros
        if not zeros.everywhere
    ]
    if zeros.everywhere:
        after.append(f"{name} = 0 for every q: {det.why_zero()}; singular everywhere")
        if det.zero_rows and len(det.nonzero_rows) == len(det.rows):
            after.append(
                f"  the rows of J that are not 0 are {', '.join(det.nonzero_rows)}: "
                f"--rows {','.join(det.nonzero_rows)} takes their determinant"
            )
    elif zeros:
        after.append(f"{name} = 0 when:")
        after += [f"  {line}" for line in zeros.explain().splitlines()]
    else:
        after.append(f"{name} is never 0")


def _labels(name: str, M: Any, rows: tuple[str, ...] | None = None) -> list[str]:
    return [
        f"{name}[{rows[i] if rows else i + 1},{j + 1}]"
        for i in range(M.rows)
        for j in range(M.cols)
    ]


def _values(value: Any) -> list[Any]:
    if isinstance(value, dict):
        return list(value.values())
    if isinstance(value, list):
        return value
    if hasattr(value, "tolist") and hasattr(value, "rows"):  # a matrix, row by row
        return [x for row in value.tolist() for x in row]
    return [value]


def _rebuild(value: Any, items: list[str]) -> Any:
    """The JSON form of a result with its entries (as text) in place."""
    if isinstance(value, dict):
        return dict(zip(value, items, strict=True))
    if isinstance(value, list):
        return items
    if hasattr(value, "rows"):
        c = value.cols
        return [items[r * c : (r + 1) * c] for r in range(value.rows)]
    return items[0]


def _show(
    args: argparse.Namespace, data: dict, results: list, lines: list, after: list, latex: Any
) -> None:
    """Print the results: each entry written out, or, when written out they would be too
    long to read (a 6- or 7-joint arm's dynamics), the common subexpressions x0, x1, ...
    and the entries in them."""
    from .. import symbolic as S

    exprs = [x for _, _, value in results for x in _values(value)]
    size = S.operation_count(exprs)
    shared = size > _SHARED
    subexpressions: list[tuple[Any, Any]] = []
    if shared:
        subexpressions, exprs = S.cse(exprs)
    k = 0
    labels_text = []
    for key, labels, value in results:
        count = len(labels)
        part = exprs[k : k + count]
        k += count
        data[key] = (
            _rebuild(value, [str(x) for x in part])
            if (not shared or args.json or args.full)
            else None
        )
        labels_text += list(zip(labels, part, strict=True))
    if args.latex and not shared and latex is not None:
        print(latex())
        return
    if args.latex:
        rows = [rf"{S.latex(s)} &= {S.latex(e)}" for s, e in subexpressions]
        rows += [rf"\text{{{label}}} &= {S.latex(e)}" for label, e in labels_text]
        print("\\begin{aligned}\n" + " \\\\\n".join(rows) + "\n\\end{aligned}")
        return
    if shared:
        data["subexpressions"] = [[str(s), str(e)] for s, e in subexpressions]
        data.update({key: data[key] for key, _, _ in results})
    if args.json:
        emit(args, data, "")
        return
    if shared and not args.full:
        lines.append(
            f"  (written out, these formulas have {size:,} operations; with their "
            f"{len(subexpressions):,} common subexpressions named x0, x1, ... --full prints "
            "them, --json gives them, armkit.symbolic.lambdify compiles them)"
        )
    else:
        lines += [f"  {s} = {e}" for s, e in subexpressions]
        lines += [f"  {label} = {_text(e, args.full)}" for label, e in labels_text]
    print("\n".join(lines + after))
