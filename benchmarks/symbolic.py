"""armkit.symbolic beside sympy.physics.mechanics, on the same arms.

    python benchmarks/symbolic.py [--quick] [--timeout SECONDS]

Arms:

- *planar-3r*, the built-in planar three-link arm: D, C and g **fully simplified**.
  - armkit: ``S.equations_of_motion(robot, simplify=True)`` and its D, C, g.
  - sympy, Lagrange: ``LagrangesMethod`` (frames, points and rigid bodies built from the DH
    table), then ``sympy.simplify`` of the mass matrix and of g (the forcing at qd = 0),
    and C from the simplified mass matrix's Christoffel symbols, simplified.
  - sympy, Jacobian route: ``D = sum m J_v^T J_v + J_w^T I J_w`` from ``Matrix.jacobian``
    of the centres of mass, ``trigsimp`` of each entry, C and g likewise.
- *stanford-general* (6 joints, RRPRRR: the Stanford arm with each link's inertia tensor
  turned into general axes) and *panda-2p* (7 joints, the Panda's modified DH table with
  joints 3 and 5 made prismatic; its identified inertias are general tensors): D, C and g
  **unsimplified**.
  - armkit: ``S.equations_of_motion(robot, simplify=False)`` and its D, C, g written out
    (the tape alone is timed too); ``S.lambdify`` with backend ``llvm`` (cold: an empty
    cache; and loaded from the cache), ``numba`` and ``symengine``: time to make and
    median time of one evaluation of D, C, g at one state.
  - sympy: ``LagrangesMethod`` on the same arm (mass matrix and forcing), then
    ``sympy.lambdify(..., cse=True)`` of the mass matrix and forcing (numpy) and one
    evaluation of both.
- Every arm, unsimplified: sympy's ``System`` with joints (``PinJoint``,
  ``PrismaticJoint``, attached as the DH table says, gravity applied), its equations by
  Kane's method (``form_eoms``), then ``lambdify`` as above.

Every case runs in a fresh interpreter (sympy's caches start empty), under a time limit;
every result is checked against armkit's numeric kernels before it is timed (a wrong
answer is not timed). Prints a table and writes ``results/symbolic.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _report import environment, text_table, write  # noqa: E402


# ----------------------------------------------------------------------------- arms
def arm(name: str) -> Any:
    import armkit

    if name == "planar-3r":
        return armkit.load("planar-3r")
    if name == "stanford-general":
        robot = armkit.load("stanford")
        rng = np.random.default_rng(6)
        links = []
        for lk in robot.links:
            Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
            links.append(lk.replace(inertia=Q @ lk.inertia @ Q.T))
        return robot.replace(links=tuple(links), name="stanford-general")
    if name == "panda-2p":
        robot = armkit.load("panda")
        links = list(robot.links)
        for k in (2, 4):  # joints 3 and 5 slide along their axes
            links[k] = links[k].replace(joint="prismatic", qlim=(-0.1, 0.1))
        return robot.replace(links=tuple(links), name="panda-2p")
    raise ValueError(name)


def state(robot: Any) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(1)
    return robot.random_q(seed=rng), rng.normal(size=robot.n)


def rel(a: Any, b: Any) -> float:
    b = np.asarray(b, dtype=float)
    return float(np.max(np.abs(np.asarray(a, dtype=float) - b))) / max(1.0, float(np.abs(b).max()))


def check(what: str, err: float, tol: float = 1e-9) -> None:
    if not err <= tol:
        raise SystemExit(f"{what} disagrees with armkit's numeric kernels ({err:.2e}): not timed")


def median_time(f: Any, *args: Any, seconds: float = 1.0) -> float:
    """Median seconds of one call over rounds of calls."""
    f(*args)
    n, t0 = 1, time.perf_counter()
    while time.perf_counter() - t0 < 0.05:
        f(*args)
        n += 1
    per_round = max(1, n // 5)
    rounds = []
    t_end = time.perf_counter() + seconds
    while time.perf_counter() < t_end or len(rounds) < 5:
        t = time.perf_counter()
        for _ in range(per_round):
            f(*args)
        rounds.append((time.perf_counter() - t) / per_round)
    return statistics.median(rounds)


# ----------------------------------------------------------------------------- armkit
def armkit_simplified(name: str) -> dict:
    import armkit
    import armkit.symbolic as S

    robot = arm(name)
    t = time.perf_counter()
    eom = S.equations_of_motion(robot, simplify=True)
    D, C, g = eom.D, eom.C, eom.g
    seconds = time.perf_counter() - t
    f = S.lambdify(eom, backend="python")  # checked against the kernels when made
    q, qd = state(robot)
    check("D", rel(f(q, qd)[0], armkit.mass_matrix(robot, q)))
    ops = int(sum(sp_ops(x) for x in (*D, *C, *g)))
    return {"seconds": seconds, "operations": ops}


def sp_ops(e: Any) -> int:
    import sympy as sp

    return sp.count_ops(e)


def armkit_derive(name: str) -> dict:
    import armkit.symbolic as S

    robot = arm(name)
    t = time.perf_counter()
    eom = S.equations_of_motion(robot, simplify=False)
    tape = time.perf_counter() - t
    D, C, g = eom.D, eom.C, eom.g
    seconds = time.perf_counter() - t
    f = S.lambdify([D, C, g], robot, backend="python")
    q, qd = state(robot)
    import armkit

    Dv, Cv, gv = f(q, qd)
    check("D", rel(Dv, armkit.mass_matrix(robot, q)))
    check("C", rel(Cv, armkit.coriolis_matrix(robot, q, qd)))
    check("g", rel(gv[:, 0], armkit.gravity_torques(robot, q)))
    # operations: of the expressions' graph (shared parts once); written out as trees
    # (what printing them would show) they are far more
    return {
        "seconds": seconds,
        "tape_seconds": tape,
        "operations": f.operations,
        "operations_as_trees": S.operation_count([*D, *C, *g]),
    }


def armkit_lambdify(name: str, backend: str) -> dict:
    import armkit
    import armkit.symbolic as S

    robot = arm(name)
    eom = S.equations_of_motion(robot, simplify=False)
    with tempfile.TemporaryDirectory() as cache:
        os.environ["ARMKIT_CACHE_DIR"] = cache
        t = time.perf_counter()
        f = S.lambdify(eom, backend=backend, check=False)
        make = time.perf_counter() - t
        q, qd = state(robot)
        D, C, g = f(q, qd)
        check("D", rel(D, armkit.mass_matrix(robot, q)))
        check("C", rel(C, armkit.coriolis_matrix(robot, q, qd)))
        check("g", rel(g, armkit.gravity_torques(robot, q)))
        out = {
            "make_seconds": make,
            "compile_seconds": f.compile_seconds,
            "eval_seconds": median_time(f, q, qd),
            "operations": f.operations,
            "backend": f.backend,
        }
        if backend == "llvm":
            t = time.perf_counter()
            again = S.lambdify(eom, backend=backend, check=False)
            out["cached_make_seconds"] = time.perf_counter() - t
            assert again.cached
    return out


# ----------------------------------------------------------------------------- sympy
def mechanics_model(robot: Any) -> tuple[Any, list, Any]:
    """LagrangesMethod of the robot, built from its DH table: (lagranges method, q, qd)."""
    import sympy as sp
    from sympy.physics import mechanics as me

    import armkit.symbolic as S

    srobot = S.symbolic_robot(robot)
    n = robot.n
    q = me.dynamicsymbols(f"q1:{n + 1}")
    qd = [me.dynamicsymbols(f"q{i}", 1) for i in range(1, n + 1)]
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    if srobot.base != sp.eye(4):  # (a tool does not change D, C or g)
        raise ValueError("the benchmark arms have no base")
    frame, point = N, O
    bodies = []
    gvec = sum((srobot.gravity[k] * [N.x, N.y, N.z][k] for k in range(3)), me.Vector(0))
    for i, lk in enumerate(srobot.links):
        theta = lk.theta + q[i] if lk.is_revolute else lk.theta
        d = lk.d + q[i] if not lk.is_revolute else lk.d
        if robot.convention == "standard":  # Rz(theta) Tz(d) Tx(a) Rx(alpha)
            Fz = me.ReferenceFrame(f"Z{i + 1}")
            Fz.orient_axis(frame, frame.z, theta)
            F = me.ReferenceFrame(f"F{i + 1}")
            F.orient_axis(Fz, Fz.x, lk.alpha)
            P = point.locatenew(f"P{i + 1}", d * frame.z + lk.a * Fz.x)
        else:  # modified: Rx(alpha) Tx(a) Rz(theta) Tz(d)
            Fx = me.ReferenceFrame(f"X{i + 1}")
            Fx.orient_axis(frame, frame.x, lk.alpha)
            F = me.ReferenceFrame(f"F{i + 1}")
            F.orient_axis(Fx, Fx.z, theta)
            P = point.locatenew(f"P{i + 1}", lk.a * frame.x + d * Fx.z)
        c = lk.com
        Pc = P.locatenew(f"C{i + 1}", c[0] * F.x + c[1] * F.y + c[2] * F.z)
        Pc.set_vel(N, Pc.pos_from(O).dt(N))
        I = lk.inertia
        dyadic = me.inertia(F, I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[1, 2], I[0, 2])
        body = me.RigidBody(f"B{i + 1}", Pc, F, lk.mass, (dyadic, Pc))
        body.potential_energy = -lk.mass * gvec.dot(Pc.pos_from(O))
        bodies.append(body)
        frame, point = F, P
    L = me.Lagrangian(N, *bodies)
    return me.LagrangesMethod(L, q), q, qd


def system_model(robot: Any) -> tuple[Any, list, list]:
    """``sympy.physics.mechanics.System`` of the robot with joints (``PinJoint``,
    ``PrismaticJoint``) built from its DH table, gravity applied: (system, q, u), the joint
    speeds ``u = q'``. A joint's attachment points are given from each body's centre of
    mass, as sympy's joints take them."""
    import sympy as sp
    from sympy.physics import mechanics as me

    import armkit.symbolic as S

    srobot = S.symbolic_robot(robot)
    n = robot.n
    if srobot.base != sp.eye(4):
        raise ValueError("the benchmark arms have no base")
    q = me.dynamicsymbols(f"q1:{n + 1}")
    u = me.dynamicsymbols(f"u1:{n + 1}")
    ground = me.RigidBody("ground")  # (massless: System takes its frame as the Newtonian)
    system = me.System.from_newtonian(ground)
    N = ground.frame
    parent, parent_com = ground, sp.zeros(3, 1)
    for i, lk in enumerate(srobot.links):
        F = me.ReferenceFrame(f"F{i + 1}")
        c = lk.com
        I = lk.inertia
        Pc = me.Point(f"C{i + 1}")
        dyadic = me.inertia(F, I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[1, 2], I[0, 2])
        body = me.RigidBody(f"B{i + 1}", Pc, F, lk.mass, (dyadic, Pc))
        com = c[0] * F.x + c[1] * F.y + c[2] * F.z  # the centre of mass from F's origin
        Pf = parent.frame
        from_parent_com = -(parent_com[0] * Pf.x + parent_com[1] * Pf.y + parent_com[2] * Pf.z)
        theta0, d0 = lk.theta, lk.d  # the table's constant parts (the joint adds q)
        kind = me.PinJoint if lk.is_revolute else me.PrismaticJoint
        if robot.convention == "standard":  # joint axis z_{i-1} at o_{i-1}; Rz Tz Tx Rx
            Pint = me.ReferenceFrame(f"Pint{i + 1}")
            Pint.orient_axis(Pf, Pf.z, theta0)
            Cint = me.ReferenceFrame(f"Cint{i + 1}")
            Cint.orient_axis(F, F.x, -lk.alpha)
            parent_point = from_parent_com
            child_point = -lk.a * Cint.x - d0 * Cint.z - com
        else:  # modified: Rx(alpha) Tx(a), then the joint about z_i; Rz Tz
            Pint = me.ReferenceFrame(f"Pint{i + 1}")
            Pint.orient_axis(Pf, Pf.x, lk.alpha)
            Cint = me.ReferenceFrame(f"Cint{i + 1}")
            Cint.orient_axis(F, F.z, -theta0)
            parent_point = from_parent_com + lk.a * Pf.x
            child_point = -d0 * F.z - com
        joint = kind(
            f"J{i + 1}", parent, body, coordinates=q[i], speeds=u[i],
            parent_point=parent_point, child_point=child_point,
            parent_interframe=Pint, child_interframe=Cint, joint_axis=Pint.z,
        )  # fmt: skip
        system.add_bodies(body)
        system.add_joints(joint)
        parent, parent_com = body, c
    gvec = sum((srobot.gravity[k] * [N.x, N.y, N.z][k] for k in range(3)), me.Vector(0))
    system.apply_uniform_gravity(gvec)
    return system, q, u


def sympy_system(name: str) -> dict:
    """``System`` with joints, its equations of motion by Kane's method (sympy's default),
    unsimplified; then ``lambdify(..., cse=True)`` of the mass matrix and forcing."""
    import sympy as sp

    robot = arm(name)
    t = time.perf_counter()
    system, q, u = system_model(robot)
    system.validate_system()
    system.form_eoms()
    M, F = system.mass_matrix, system.forcing
    out: dict[str, Any] = {"seconds": time.perf_counter() - t}
    kde = {qi.diff(): ui for qi, ui in zip(q, u, strict=True)}
    M, F = M.xreplace(kde), F.xreplace(kde)
    mechanics_check(robot, M, F, q, u)
    syms = sp.symbols(f"x0:{2 * robot.n}")
    sub = dict(zip(u, syms[robot.n :], strict=True)) | dict(zip(q, syms[: robot.n], strict=True))
    t = time.perf_counter()
    f = sp.lambdify(syms, [M.xreplace(sub), F.xreplace(sub)], "numpy", cse=True)
    out["lambdify_seconds"] = time.perf_counter() - t
    qv, qdv = state(robot)
    out["eval_seconds"] = median_time(f, *qv, *qdv)
    return out


def mechanics_check(robot: Any, M: Any, F: Any, q: list, qd: list) -> None:
    """M and the forcing -(C qd + g) against armkit's numeric kernels."""
    import sympy as sp

    import armkit

    qv, qdv = state(robot)
    syms = sp.symbols(f"x0:{2 * robot.n}")
    sub = dict(zip(qd, syms[robot.n :], strict=True)) | dict(zip(q, syms[: robot.n], strict=True))
    fM = sp.lambdify(syms, M.xreplace(sub), "numpy")
    fF = sp.lambdify(syms, F.xreplace(sub), "numpy")
    x = [*qv, *qdv]
    check("sympy's mass matrix", rel(fM(*x), armkit.mass_matrix(robot, qv)))
    bias = armkit.inverse_dynamics(robot, qv, qdv, np.zeros(robot.n), friction=False)
    check("sympy's forcing", rel(-np.ravel(fF(*x)), bias))


def sympy_lagrange(name: str, simplify: bool) -> dict:
    import sympy as sp

    robot = arm(name)
    t = time.perf_counter()
    LM, q, qd = mechanics_model(robot)
    LM.form_lagranges_equations()
    M, F = LM.mass_matrix, LM.forcing
    derive = time.perf_counter() - t
    out: dict[str, Any] = {"derive_seconds": derive}
    if simplify:
        t = time.perf_counter()
        M = sp.simplify(M)
        g = sp.simplify(-F.subs({x: 0 for x in qd}))
        # C from the simplified mass matrix: its Christoffel symbols, simplified
        n = robot.n
        C = sp.Matrix(
            n,
            n,
            lambda k, j: sp.simplify(
                sum(
                    (sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k]))
                    / 2
                    * qd[i]
                    for i in range(n)
                )
            ),
        )
        out["simplify_seconds"] = time.perf_counter() - t
        out["seconds"] = derive + out["simplify_seconds"]
        out["operations"] = int(sum(sp.count_ops(x) for x in (*M, *C, *g)))
        mechanics_check(robot, M, -(C * sp.Matrix(qd) + g), q, qd)
        return out
    mechanics_check(robot, M, F, q, qd)
    out["seconds"] = derive
    syms = sp.symbols(f"x0:{2 * robot.n}")
    sub = dict(zip(qd, syms[robot.n :], strict=True)) | dict(zip(q, syms[: robot.n], strict=True))
    t = time.perf_counter()
    Ms, Fs = M.xreplace(sub), F.xreplace(sub)
    f = sp.lambdify(syms, [Ms, Fs], "numpy", cse=True)
    out["lambdify_seconds"] = time.perf_counter() - t
    qv, qdv = state(robot)
    out["eval_seconds"] = median_time(f, *qv, *qdv)
    return out


def sympy_jacobian_route(name: str) -> dict:
    """D = sum m J_v^T J_v + J_w^T R I R^T J_w by sympy Jacobians, trigsimp each entry; g
    from P, C from D's Christoffel symbols, trigsimp."""
    import sympy as sp

    import armkit.symbolic as S

    robot = arm(name)
    srobot = S.symbolic_robot(robot)
    n = robot.n
    q, qd = srobot.q, srobot.qd
    t = time.perf_counter()
    T = sp.eye(4)
    D = sp.zeros(n, n)
    P = sp.S.Zero
    for i, lk in enumerate(srobot.links):
        ct, st = sp.cos(lk.theta + q[i]), sp.sin(lk.theta + q[i])
        ca, sa = sp.cos(lk.alpha), sp.sin(lk.alpha)
        A = sp.Matrix(
            [
                [ct, -st * ca, st * sa, lk.a * ct],
                [st, ct * ca, -ct * sa, lk.a * st],
                [0, sa, ca, lk.d],
                [0, 0, 0, 1],
            ]
        )
        T = T * A
        c = (T * sp.Matrix([*lk.com, 1]))[:3, 0]
        Jv = c.jacobian(q)
        R = T[:3, :3]
        Jw = sp.zeros(3, n)
        for j in range(i + 1):  # angular velocity: dR/dq_j R^T, as the notes' z_{j-1}
            W = sp.diff(R, q[j]) * R.T
            Jw[:, j] = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])
        D += lk.mass * Jv.T * Jv + Jw.T * R * lk.inertia * R.T * Jw
        P += -lk.mass * (srobot.gravity.T * c)[0]
    D = D.applyfunc(sp.trigsimp)
    g = sp.Matrix([sp.trigsimp(sp.diff(P, x)) for x in q])
    C = sp.Matrix(
        n,
        n,
        lambda k, j: sp.trigsimp(
            sum(
                (sp.diff(D[k, j], q[i]) + sp.diff(D[k, i], q[j]) - sp.diff(D[i, j], q[k]))
                / 2
                * qd[i]
                for i in range(n)
            )
        ),
    )
    seconds = time.perf_counter() - t
    f = S.lambdify(D, robot, backend="python")
    import armkit

    qv, _ = state(robot)
    check("D (Jacobian route)", rel(f(qv), armkit.mass_matrix(robot, qv)))
    return {"seconds": seconds, "operations": int(sum(sp.count_ops(x) for x in (*D, *C, *g)))}


CASES = {
    "armkit-simplified": lambda a: armkit_simplified(a),
    "sympy-lagrange-simplified": lambda a: sympy_lagrange(a, True),
    "sympy-jacobian-trigsimp": lambda a: sympy_jacobian_route(a),
    "armkit-derive": lambda a: armkit_derive(a),
    "armkit-llvm": lambda a: armkit_lambdify(a, "llvm"),
    "armkit-numba": lambda a: armkit_lambdify(a, "numba"),
    "armkit-symengine": lambda a: armkit_lambdify(a, "symengine"),
    "sympy-lagrange": lambda a: sympy_lagrange(a, False),
    "sympy-system": lambda a: sympy_system(a),
}
SIMPLIFIED = ["armkit-simplified", "sympy-lagrange-simplified", "sympy-jacobian-trigsimp"]
DERIVED = ["armkit-derive", "armkit-llvm", "armkit-numba", "armkit-symengine", "sympy-lagrange"]
PLAN = [  # sympy's System with joints on every arm (unsimplified)
    ("planar-3r", [*SIMPLIFIED, "sympy-system"]),
    ("stanford-general", [*DERIVED, "sympy-system"]),
    ("panda-2p", [*DERIVED, "sympy-system"]),
]


def symbolic_versions() -> dict[str, str]:
    import importlib.metadata

    out = {}
    for p in ("sympy", "symengine", "llvmlite"):
        try:
            out[p] = importlib.metadata.version(p)
        except importlib.metadata.PackageNotFoundError:
            out[p] = "not installed"
    return out


def run_case(case: str, name: str, timeout: float) -> dict:
    """One case in a fresh interpreter: its JSON, or what stopped it."""
    cmd = [sys.executable, __file__, "--case", case, "--arm", name]
    t = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"status": f"did not finish in {timeout:.0f} s"}
    wall = time.perf_counter() - t
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["?"]
        return {"status": f"failed: {tail[0][:120]}"}
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["process_seconds"] = wall
    out["status"] = "ok"
    return out


def fmt_s(x: float | None) -> str:
    if x is None:
        return "-"
    if x < 1e-3:
        return f"{x * 1e6:.1f} us"
    if x < 1:
        return f"{x * 1e3:.0f} ms"
    return f"{x:.1f} s"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the 6-joint arm only, no numba")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per case")
    ap.add_argument("--case", help=argparse.SUPPRESS)
    ap.add_argument("--arm", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.case:
        print(json.dumps(CASES[args.case](args.arm)))
        return
    command = "benchmarks/symbolic.py" + (" --quick" if args.quick else "")
    meta = environment(command, symbolic_versions=symbolic_versions())
    plan = PLAN
    if args.quick:
        plan = [(a, [c for c in cs if c != "armkit-numba"]) for a, cs in PLAN if a != "panda-2p"]
    results: dict[str, dict[str, dict]] = {}
    for name, cases in plan:
        results[name] = {}
        for case in cases:
            print(f"{name}: {case} ...", file=sys.stderr, flush=True)
            results[name][case] = run_case(case, name, args.timeout)
    rows = []
    for name, cases in results.items():
        for case, r in cases.items():
            if r["status"] != "ok":
                rows.append([name, case, r["status"]])
                continue
            derive = r.get("seconds")
            make = r.get("make_seconds", r.get("lambdify_seconds"))
            rows.append(
                [
                    name,
                    case,
                    fmt_s(derive),
                    fmt_s(make),
                    fmt_s(r.get("eval_seconds")),
                    str(r.get("operations", r.get("operations_as_trees", "-"))),
                ]
            )
    print(
        "\n".join(
            text_table(
                ["arm", "case", "derive", "make function", "one D, C, g", "operations"],
                rows,
                right=(2, 3, 4, 5),
            )
        )
    )
    ratios = []
    for name, cases in results.items():
        ours = cases.get("armkit-simplified") or cases.get("armkit-derive")
        fast = cases.get("armkit-llvm")
        for case, r in cases.items():
            if not case.startswith("sympy") or ours is None or ours["status"] != "ok":
                continue
            if r["status"] == "ok":
                x = r["seconds"] / ours["seconds"]
                ratios.append(f"{name}: {case} derive / armkit's = {x:.1f}")
                if fast and fast["status"] == "ok" and "eval_seconds" in r:
                    ratios.append(
                        f"{name}: {case} one evaluation / armkit llvm's = "
                        f"{r['eval_seconds'] / fast['eval_seconds']:.0f}"
                    )
            else:
                ratios.append(f"{name}: {case} {r['status']} (armkit: {fmt_s(ours['seconds'])})")
    print("\n" + "\n".join(ratios))
    path = write("symbolic", {"meta": meta, "results": results})
    print(f"\n(results in {path})")


if __name__ == "__main__":
    main()
