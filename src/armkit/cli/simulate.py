"""``armkit simulate``: q(t) from tau(t) (notes §5), and the simulation section of ``armkit
demo``."""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from typing import Any

import numpy as np

from .._expr import compile_expression, split_top_level
from ..errors import InputError, brief
from ..model import Robot
from ..trajectory import FIXED, StoppedEarlyWarning, Trajectory
from ._common import (
    OUTPUT,
    Command,
    UsageError,
    emit,
    fmt_vec,
    heading,
    joint_arg,
    joint_out,
    robot_arg,
    vector_arg,
)
from .view import SERVING, serve

CONTROLLERS = ("pd", "pd-gravity", "computed-torque")
METHODS = ("RK45", "DOP853", "RK23", "Radau", "BDF", "LSODA", "rk4", "semi-implicit-euler")


HELP = "q(t) from tau(t): solve D(q) qdd + C qd + g = tau from q0, qd0 (notes §5)"
DESCRIPTION = (
    "Solve the equations of motion from q(0) = Q0, qd(0) = QD0 over --duration seconds with "
    "the joint torques of --tau (expressions of t, q1..qn, qd1..qdn) or a controller; print "
    "the final state and the energy check. The model's armature and friction act (Coulomb "
    "friction smoothed over --coulomb-speed; --no-friction leaves friction out)."
)
#: The options after the robot: (flags, argparse keywords); --tau and --controller exclude
#: each other.
OPTIONS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("--q0", dict(required=True, metavar="Q", help="initial joint values (--q0=... if negative)")),
    ("--qd0", dict(metavar="QD", help="initial joint velocities (default 0)")),
    ("--duration", dict(required=True, metavar="T", help="seconds to simulate")),
    ("--tau", dict(metavar="EXPR,...", help="n joint torques: numbers or expressions of t, "
                   "q1..qn, qd1..qdn with + - * / ** and sin cos tan exp sqrt abs tanh, e.g. "
                   "--tau '0, 5*sin(2*t), -qd3, 0, 0, 0'")),
    ("--controller", dict(choices=CONTROLLERS, help="a controller (needs --target)")),
    ("--target", dict(metavar="Q", help="the controller's set point q_d")),
    ("--kp", dict(metavar="K", help="proportional gain(s): one number or n (default 100)")),
    ("--kd", dict(metavar="K", help="derivative gain(s): one number or n (default 20)")),
    ("--tau-max", dict(metavar="T", help="saturate the controller's torques at +-T")),
    ("--method", dict(default="RK45", choices=METHODS, help="default RK45")),
    ("--dt", dict(metavar="S", help="sample spacing (the step of rk4, semi-implicit-euler)")),
    ("--rtol", dict(metavar="R", default="1e-9", help="adaptive methods (default 1e-9)")),
    ("--atol", dict(metavar="A", default="1e-9", help="adaptive methods (default 1e-9)")),
    ("--limits", dict(choices=["stop", "clamp", "ignore"], default="stop", help="a joint "
                      "reaching its limit stops the run (default), is held there, or nothing")),
    ("--no-friction", dict(action="store_true", help="leave the model's friction out")),
    ("--coulomb-speed", dict(metavar="V", help="smoothing of Coulomb friction (default 0.01)")),
    ("--csv", dict(metavar="FILE", help="write the samples to FILE (CSV)")),
    ("--out", dict(metavar="FILE", help="a picture: .png/.svg/.pdf the time series of q, qd, "
                   "tau and energy; .gif/.mp4 an animation of the arm")),
)  # fmt: skip


SIMULATE = Command(
    "simulate",
    help=HELP,
    description=DESCRIPTION,
    options=(
        *OPTIONS,
        *OUTPUT,
        ("--view", dict(action="store_true", help="then play it in the browser (armkit view)")),
        *SERVING,
    ),
    exclusive=("--tau", "--controller"),
)


def register(sub: Any) -> None:
    SIMULATE.add(sub, cmd_simulate)


def _positive(text: str | None, what: str, default: float | None = None) -> float | None:
    if text is None:
        return default
    v = float(vector_arg(text, what, 1)[0])
    if not (np.isfinite(v) and v > 0):
        raise UsageError(f"{what} must be a number > 0; got {brief(text)}")
    return v


def _gains(text: str | None, robot: Robot, what: str, default: float) -> np.ndarray:
    if text is None:
        return np.full(robot.n, default)
    v = vector_arg(text, what)
    if len(v) not in (1, robot.n):
        raise UsageError(f"{what} needs 1 or {robot.n} values; got {len(v)} ({brief(text)})")
    if not (np.isfinite(v).all() and (v >= 0).all()):
        raise UsageError(f"{what} must be numbers >= 0; got {brief(text)}")
    return np.broadcast_to(v, (robot.n,)).copy()


def torque_arg(text: str, robot: Robot) -> Any:
    """``--tau``: a constant (all numbers) or a function ``tau(t, q, qd)`` of the expressions
    (armkit's restricted arithmetic; no eval)."""
    n = robot.n
    parts = split_top_level(text)
    if len(parts) != n:
        raise UsageError(
            f"--tau needs {n} torques for {robot.name} ({robot.structure}); got {len(parts)}"
        )
    names = ("t", *[f"q{i}" for i in range(1, n + 1)], *[f"qd{i}" for i in range(1, n + 1)])
    fns = []
    anything = False
    for part in parts:
        try:
            f, used = compile_expression(part, names)
        except ValueError as e:
            raise UsageError(f"--tau: {e}") from None
        anything = anything or bool(used)
        fns.append(f)
    if not anything:
        try:
            return np.array([f({}) for f in fns])
        except ValueError as e:
            raise UsageError(f"--tau: {e}") from None

    def tau(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        env = {"t": t}
        env.update({f"q{i + 1}": float(q[i]) for i in range(n)})
        env.update({f"qd{i + 1}": float(qd[i]) for i in range(n)})
        return np.array([f(env) for f in fns])

    return tau


def cmd_simulate(args: argparse.Namespace) -> int:
    from ..simulate import simulate

    out = None
    if args.out:
        from .draw import out_arg

        kind = "animation" if args.out.lower().endswith((".gif", ".mp4")) else "picture"
        out = (kind, out_arg(args.out, kind))
    robot = robot_arg(args)
    q0 = joint_arg(robot, args.q0, args.deg, "--q0")
    qd0 = joint_arg(robot, args.qd0, args.deg, "--qd0") if args.qd0 else None
    options = numbers(args)
    tau = torque_option(args, robot)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            tr = simulate(robot, q0, qd0, tau=tau, method=args.method,
                          friction=not args.no_friction, joint_limits=args.limits,
                          **options)  # fmt: skip
    except InputError as e:
        if "returned" in str(e) or "raised" in str(e):  # an expression failed at some t
            raise
        raise UsageError(str(e)) from None
    for w in caught:
        if issubclass(w.category, StoppedEarlyWarning):
            print(f"armkit: warning: {stopped_early(tr, options['duration'])}", file=sys.stderr)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if args.csv:
        tr.to_csv(args.csv)
    if out is not None:
        from .. import plot

        if out[0] == "animation":
            plot.animate(tr, out[1], robot=robot)
        else:
            plot.save(tr.plot(), out[1])
    report(args, robot, tr, out)
    return 0 if tr.status[0] in ("completed", "joint limit") else 1


def numbers(args: argparse.Namespace) -> dict[str, Any]:
    """``simulate``'s duration, dt, rtol, atol and coulomb_speed from the options."""
    duration = _positive(args.duration, "--duration")
    dt = _positive(args.dt, "--dt")
    speed = 1e-2
    if args.coulomb_speed is not None:
        speed = float(vector_arg(args.coulomb_speed, "--coulomb-speed", 1)[0])
        if not (np.isfinite(speed) and speed >= 0):
            got = brief(args.coulomb_speed)
            raise UsageError(f"--coulomb-speed must be a number >= 0; got {got}")
    if dt is not None and dt > duration:
        raise UsageError(f"--dt {dt:g} is longer than --duration {duration:g}")
    return dict(duration=duration, dt=dt, rtol=_positive(args.rtol, "--rtol"),
                atol=_positive(args.atol, "--atol"), coulomb_speed=speed)  # fmt: skip


def torque_option(args: argparse.Namespace, robot: Robot) -> Any:
    """``tau=`` from --tau or --controller (with --target, --kp, --kd, --tau-max)."""
    from ..simulate import PD, ComputedTorque, PDGravity

    for opt in ("target", "kp", "kd", "tau_max"):
        if getattr(args, opt) is not None and args.controller is None:
            raise UsageError(f"--{opt.replace('_', '-')} goes with --controller")
    if args.tau is not None:
        return torque_arg(args.tau, robot)
    if args.controller is None:
        return None
    if args.target is None:
        raise UsageError(f"--controller {args.controller} needs --target (the set point q_d)")
    target = joint_arg(robot, args.target, args.deg, "--target")
    kp, kd = _gains(args.kp, robot, "--kp", 100.0), _gains(args.kd, robot, "--kd", 20.0)
    tau_max = None if args.tau_max is None else _gains(args.tau_max, robot, "--tau-max", 0)
    if tau_max is not None and (tau_max <= 0).any():
        raise UsageError("--tau-max must be > 0")
    cls = {"pd": PD, "pd-gravity": PDGravity, "computed-torque": ComputedTorque}
    return cls[args.controller](kp=kp, kd=kd, target=target, tau_max=tau_max)


def report(args: argparse.Namespace, robot: Robot, tr: Trajectory, out: Any) -> None:
    """The final state, the energy check and the events (text, or --json)."""
    deg = args.deg
    unit = "deg" if deg else "rad"
    bal = tr.energy_balance
    balance = {k: getattr(bal, k) for k in ("passive", "drift", "relative", "tolerance", "ok")}
    data: dict[str, Any] = {
        "robot": robot.name, "method": tr.method, "status": tr.status[0], "message": tr.message,
        "t": float(tr.t[-1]), "q": joint_out(robot, tr.q[-1], deg),
        "qd": joint_out(robot, tr.qd[-1], deg), "units": unit, "samples": len(tr.t),
        "steps": tr.steps, "energy": float(tr.energy[-1]), "work": float(tr.work[-1]),
        "dissipated": float(tr.dissipated[-1]), "energy_balance": balance,
        "events": [str(e) for e in tr.events], "elapsed": tr.elapsed,
    }  # fmt: skip
    how = f"dt = {tr.dt:g} s" if tr.method in FIXED else f"rtol = {tr.rtol:g}"
    lines = [
        f"{robot.name}: {tr.method} ({how}), {len(tr.t)} samples, {tr.steps} steps, "
        f"{tr.elapsed:.2f} s",
        tr.message,
        f"t  = {tr.t[-1]:.6g} s",
        f"q  = {fmt_vec(joint_out(robot, tr.q[-1], deg))} ({unit}; m for prismatic)",
        f"qd = {fmt_vec(joint_out(robot, tr.qd[-1], deg))} ({unit}/s; m/s)",
        f"K + P = {tr.energy[-1]:.6g} J, work of tau {tr.work[-1]:.6g} J, dissipated "
        f"{tr.dissipated[-1]:.6g} J",
        bal.explain(),
        *[str(e) for e in tr.events[:10]],
    ]
    if args.csv:
        lines.append(f"samples written to {args.csv}")
    if out is not None:
        lines.append(f"{out[0]} written to {out[1]}")
    emit(args, data, "\n".join(lines))
    if args.view:
        serve(tr, args)


def stopped_early(tr: Trajectory, duration: float) -> str:
    """The run stopped at a joint limit before --duration, said in the CLI's options."""
    stops = [e for e in tr.events if e.what == "stopped"]
    where = ", ".join(f"joint {e.joint} at its {e.side} limit" for e in stops)
    return (
        f"the run stopped at t = {tr.t[-1]:.6g} s, before --duration {duration:g}: {where}; "
        "--limits clamp holds a joint at its limit and goes on, --limits ignore runs through it"
    )


# ------------------------------------------------------------------------ armkit demo
def demo_section(robot: Robot, q: np.ndarray, say: Any) -> None:
    """Notes §5, the end: given q(0), qd(0) and tau(t), solve the ODEs for q(t)."""
    from ..simulate import PDGravity, simulate

    heading(say, "Simulation: q(t) from tau(t), the ODEs solved (notes §5)")
    if not robot.has_inertia:
        say(f"{robot.name} has no inertial parameters: there is nothing to simulate.")
        return
    say("Released from rest at q, no torque, no friction (a free swing, limits ignored):")
    t0 = time.perf_counter()
    tr = simulate(robot, q, duration=1.0, friction=False, joint_limits="ignore", dt=0.01)
    say(f"  RK45 (rtol 1e-9): q(1 s) = {fmt_vec(tr.q[-1])} in {tr.steps} steps, "
        f"{time.perf_counter() - t0:.2f} s")  # fmt: skip
    say(f"  {tr.energy_balance.explain()}")
    fast = simulate(robot, q, duration=1.0, method="rk4", dt=1e-3, friction=False,
                    joint_limits="ignore")  # fmt: skip
    say(f"  compiled rk4 at dt = 1 ms: |q - q_RK45| = {np.abs(fast.q[-1] - tr.q[-1]).max():.1e} "
        f"at 1 s")  # fmt: skip
    target = np.clip(q + 0.2, robot.qlim[:, 0], robot.qlim[:, 1])
    ctrl = PDGravity(kp=200.0, kd=30.0, target=target)
    held = simulate(robot, q, duration=2.0, method="rk4", dt=1e-3, tau=ctrl, joint_limits="clamp")
    say(f"PD + gravity compensation to q + 0.2 (kp 200, kd 30), with the model's friction: "
        f"|q(2 s) - q_d| = {np.abs(held.q[-1] - target).max():.1e}")  # fmt: skip
    say(f"  {held.energy_balance.explain()}")
    Q0 = q + np.random.default_rng(3).uniform(-0.1, 0.1, (256, robot.n))
    simulate(robot, Q0[:2], duration=0.01, method="rk4", friction=False, joint_limits="ignore")
    t0 = time.perf_counter()
    batch = simulate(robot, Q0, duration=1.0, method="rk4", dt=1e-3, friction=False,
                     joint_limits="ignore")  # fmt: skip
    dt = time.perf_counter() - t0
    say(f"a batch of {len(Q0)} free swings of 1 s (rk4, 1 ms): {dt:.2f} s, "
        f"{len(Q0) * 1000 / dt:,.0f} RK4 steps/s; shape of q: {batch.q.shape}")  # fmt: skip
