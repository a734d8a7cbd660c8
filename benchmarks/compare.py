"""armkit beside Pinocchio, the Robotics Toolbox for Python and Modern Robotics.

    python benchmarks/compare.py [--quick] [--only PATTERN] [--batch N] [--no-startup]

Runs every operation of every ``cases_*.py`` module beside this file (see ``_cases.py``) on
the same robots and the same random configurations:

- *one call*: the median time of a single call on one configuration;
- *batch*: a batch of ``--batch`` configurations (default 100,000), per configuration:
  armkit's batched call (and any other library's batched call) against a Python loop over
  the libraries that have none. A loop over a slow library runs over the first
  configurations only, as many as fit in about a second (the count is shown): a loop's cost
  per configuration does not depend on how long it is.

Before anything is timed its result is checked against armkit's, to 1e-9, on the same
configurations: the table only compares right answers. Then it prints the table and
writes ``results/<topic>.json`` for ``cases_<topic>.py``; unless ``--no-startup``, it also
runs ``startup.py`` (import time, cold and warm first CLI calls), and then ``aba.py`` (long
chains: forward dynamics and simulation beside ``pin.aba``; ``--only long`` alone),
``derivatives.py`` (the dynamics' derivatives and ``linearize`` beside Pinocchio's) and
``regressor.py`` (the regressor beside Pinocchio's, ``identify``); ``--only derivatives``,
``--only regressor`` each alone.
"""

from __future__ import annotations

import argparse
import dataclasses
import fnmatch
import importlib
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402

import armkit  # noqa: E402
from _adapters import Models  # noqa: E402
from _cases import Bound, Impl, Operation  # noqa: E402
from _report import environment, text_table, write  # noqa: E402
from _timing import Job, Timing, calibrate, harness_overhead, interleaved  # noqa: E402

TOL = 1e-9  # every result must agree with armkit's to this (absolute, m and rad)
CHECK_ROWS = 20  # configurations a one-call result is checked on
DEFAULT_ROBOTS = ("puma560", "panda")
MODES = ("one call", "batch")


@dataclass(frozen=True)
class Settings:
    batch: int = 100_000
    repeats: int = 15  # runs of a one-call measurement
    batch_repeats: int = 5  # runs of a batch measurement
    target: float = 0.02  # seconds per run of a one-call measurement
    loop_budget: float = 1.0  # seconds a Python loop over a batch may take per run
    min_loop: int = 200  # configurations a loop runs over at least
    seed: int = 0

    @classmethod
    def quick(cls) -> Settings:
        return cls(batch=10_000, repeats=5, batch_repeats=3, target=0.005, loop_budget=0.1)


# ------------------------------------------------------------------------- inputs
def make_inputs(robot: armkit.Robot, N: int, seed: int) -> dict[str, np.ndarray]:
    """The same configurations for every library: joint values within the limits, and
    normal joint rates, accelerations and torques, each ``(N, n)``."""
    rng = np.random.default_rng(seed)
    return {
        "q": robot.random_q(N, seed=rng),
        "qd": rng.normal(size=(N, robot.n)),
        "qdd": rng.normal(size=(N, robot.n)),
        "tau": rng.normal(size=(N, robot.n)),
    }


def error_to(ref: np.ndarray, got: Any) -> float:
    got = np.asarray(got, dtype=float)
    if got.shape != ref.shape:
        return float("inf")
    return float(np.max(np.abs(got - ref)))


# --------------------------------------------------------------------------- rows
def row(op: Operation, robot: str, mode: str, impl: Impl, **kw: Any) -> dict[str, Any]:
    r = {
        "operation": op.name,
        "robot": robot,
        "mode": mode,  # "one call" or "batch"
        "implementation": impl.name,
        "status": "ok",
        "median_us": None,
        "best_us": None,
        "ratio_to_armkit": None,
        "batch_as": None,  # "batched call" or "Python loop"
        "configs": None,
        "max_abs_error": None,
        "repeats": None,
        "calls_per_run": None,
        "note": impl.note,
    }
    r.update(kw)
    return r


def timed(r: dict[str, Any], t: Timing) -> dict[str, Any]:
    r.update(
        median_us=t.median * 1e6, best_us=t.best * 1e6, repeats=t.repeats, calls_per_run=t.number
    )
    return r


@dataclass
class Prepared:
    """An implementation that passed its checks, ready to be timed."""

    one: dict[str, Any] | None  # its rows, filled in once timed (no one-call row: None)
    batch: dict[str, Any]
    one_job: Job | None
    batch_job: Job | None


def prepare(
    op: Operation,
    impl: Impl,
    models: Models,
    arrays: list[np.ndarray],
    ref: np.ndarray,
    s: Settings,
) -> Prepared | list[dict[str, Any]]:
    """Build and check one implementation (one call on the first configurations, then the
    batch); its rows when it cannot be timed."""
    name = models.robot.name
    N = arrays[0].shape[0]
    try:
        bound: Bound = impl.bind(models)
    except ImportError as e:
        return [row(op, name, m, impl, status=f"not installed ({e.name or e})") for m in MODES]
    one, one_job = None, None
    if bound.one is not None:  # (None: a batch-only way of calling, no one-call row)
        rows_k = [tuple(a[k] for a in arrays) for k in range(min(N, CHECK_ROWS))]
        err = max(  # the call is one(*lead, *row, *trail): exactly a user's call
            error_to(ref[k], bound.to_armkit(bound.one(*bound.call(r)), r))
            for k, r in enumerate(rows_k)
        )
        one = row(op, name, "one call", impl, max_abs_error=err)
        if not err <= TOL:
            one["status"] = f"wrong (max error {err:.2e} > {TOL:g}): not timed"
            return [one, row(op, name, "batch", impl, status=one["status"])]
        q0 = bound.call([np.array(a[0]) for a in arrays])  # the configuration all get
        number, t_one = calibrate(bound.one, q0, s.target)
        one_job = Job(bound.one, q0, number)
    if ref.shape[0] < N:  # armkit has no batch of it (a report on one configuration)
        return Prepared(one, None, one_job, None)

    if bound.many is not None:
        err, m, how = error_to(ref, bound.many(*arrays)), N, "batched call"
        batch_job = Job(bound.many, tuple(arrays), items=N)
    else:
        m = int(min(N, max(s.min_loop, s.loop_budget / t_one)))
        rows_m = [tuple(a[k] for a in arrays) for k in range(m)]
        calls = [bound.call(r) for r in rows_m]

        def loop(rows=calls, f=bound.one):
            return [f(*r) for r in rows]

        out = loop()
        conv = np.array([bound.to_armkit(o, r) for o, r in zip(out, rows_m, strict=True)])
        err, how = error_to(ref[:m], conv), "Python loop"
        batch_job = Job(loop, (), items=m)
    batch = row(op, name, "batch", impl, batch_as=how, configs=m, max_abs_error=err)
    if not err <= TOL:
        batch["status"] = f"wrong (max error {err:.2e} > {TOL:g}): not timed"
        batch_job = None
    return Prepared(one, batch, one_job, batch_job)


def run_operation(
    op: Operation, impls: list[Impl], models: Models, arrays: list[np.ndarray], s: Settings
) -> list[dict[str, Any]]:
    """Check every implementation, then time the ones that passed, in rounds."""
    b0 = op.impls[0].bind(models)
    if b0.many is not None:
        ref = np.asarray(b0.many(*arrays))
    else:  # one calls only: the reference on the rows the one-call check reads
        rows_k = [tuple(a[k] for a in arrays) for k in range(min(arrays[0].shape[0], CHECK_ROWS))]
        ref = np.array([b0.to_armkit(b0.one(*b0.call(r)), r) for r in rows_k])
    rows: list[dict[str, Any]] = []
    ready: list[Prepared] = []
    for impl in impls:
        print(f"  {op.name} / {models.robot.name} / {impl.name} ...", file=sys.stderr, flush=True)
        try:
            p = prepare(op, impl, models, arrays, ref, s)
        except Exception as e:  # one broken library must not stop the others
            if impl is op.impls[0]:
                raise
            traceback.print_exc()
            p = [row(op, models.robot.name, m, impl, status=f"error: {e!r}") for m in MODES]
        if isinstance(p, Prepared):
            ready.append(p)
            rows += [r for r in (p.one, p.batch) if r is not None]
        else:
            rows += p
    singles = [p for p in ready if p.one_job is not None]
    for p, t in zip(singles, interleaved([p.one_job for p in singles], s.repeats), strict=True):
        timed(p.one, t)
    batches = [p for p in ready if p.batch_job is not None]
    for p, t in zip(
        batches, interleaved([p.batch_job for p in batches], s.batch_repeats), strict=True
    ):
        timed(p.batch, t)
    base = {r["mode"]: r["median_us"] for r in rows if r["implementation"] == "armkit"}
    for r in rows:
        if r["median_us"] is not None and base.get(r["mode"]):
            r["ratio_to_armkit"] = r["median_us"] / base[r["mode"]]
    rows.sort(key=lambda r: MODES.index(r["mode"]))  # stable: the implementations keep their order
    return rows


def selected(pattern: str | None, op: Operation, robot: str, impl: Impl) -> bool:
    if pattern is None:
        return True
    key = f"{op.name}/{robot}/{impl.name}"
    return fnmatch.fnmatch(key.lower(), f"*{pattern.lower()}*")


def run_module(mod: Any, s: Settings, pattern: str | None) -> list[dict[str, Any]]:
    results: list[dict[str, Any]] = []
    robots = getattr(mod, "ROBOTS", DEFAULT_ROBOTS)
    make_robot = getattr(mod, "make_robot", armkit.load)  # a module may adapt the robots
    for name in robots:
        robot = make_robot(name)
        inputs = make_inputs(robot, s.batch, s.seed)
        models = Models(robot)
        for op in mod.OPERATIONS:
            impls = [i for i in op.impls if selected(pattern, op, name, i)]
            if not impls:
                continue
            if impls[0] is not op.impls[0]:
                impls.insert(0, op.impls[0])  # armkit always runs: it is the reference
            results += run_operation(op, impls, models, [inputs[k] for k in op.inputs], s)
    return results


# -------------------------------------------------------------------------- output
def fmt_us(x: float) -> str:
    return f"{x:,.3f}" if x < 10 else f"{x:,.1f}" if x < 1000 else f"{x:,.0f}"


def table(results: list[dict[str, Any]]) -> str:
    head = ("operation", "robot", "call", "implementation", "median [us]", "batch as", "vs armkit")
    cells = []
    for r in results:
        first = (r["operation"], r["robot"], r["mode"], r["implementation"])
        if r["status"] != "ok":
            cells.append((*first, r["status"]))
            continue
        unit = "" if r["mode"] == "one call" else "/config"
        how = "-" if r["batch_as"] is None else f"{r['batch_as']} ({r['configs']:,})"
        ratio = "-" if r["ratio_to_armkit"] is None else f"{r['ratio_to_armkit']:.2f}x"
        cells.append((*first, fmt_us(r["median_us"]) + unit, how, ratio))
    lines = text_table(head, cells, right=(4, 6))
    out, prev = lines[:2], None
    for r, line in zip(results, lines[2:], strict=True):
        group = (r["operation"], r["robot"], r["mode"])
        if prev is not None and group != prev:
            out.append("")
        out.append(line)
        prev = group
    return "\n".join(out)


def notes(results: list[dict[str, Any]]) -> str:
    seen: dict[tuple[str, str], str] = {}
    for r in results:
        seen.setdefault((r["operation"], r["implementation"]), r["note"])
    return "\n".join(f"  {op:9s} {impl:22s} {note}" for (op, impl), note in seen.items() if note)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="fewer repeats, a batch of 10,000")
    p.add_argument(
        "--only",
        metavar="PATTERN",
        help="run only cases whose 'operation/robot/implementation' matches this glob "
        "(e.g. 'jacobian/puma560', '*pinocchio*'); armkit always runs beside them",
    )
    p.add_argument("--batch", type=int, help="configurations in a batch (default 100,000)")
    p.add_argument("--no-startup", action="store_true", help="skip startup.py")
    args = p.parse_args(argv)
    s = Settings.quick() if args.quick else Settings()
    if args.batch:
        s = dataclasses.replace(s, batch=args.batch)
    overhead = harness_overhead((np.zeros(6),), repeats=s.repeats)
    command = " ".join(["python benchmarks/compare.py", *argv])
    for path in sorted(HERE.glob("cases_*.py")):
        mod = importlib.import_module(path.stem)
        print(f"{path.name}:", file=sys.stderr)
        info = environment(
            command,
            settings=dataclasses.asdict(s),
            tolerance=TOL,
            harness_overhead_us=overhead * 1e6,
            ratio="median time / armkit's median time for the same operation, robot and "
            "call: above 1, armkit is faster",
        )
        results = run_module(mod, s, args.only)
        if not results:
            print(f"  (no case matches {args.only!r})", file=sys.stderr)
            continue
        topic = path.stem.removeprefix("cases_")
        out = write(topic, {"meta": info, "results": results})
        m = info["machine"]
        print(
            f"\n{topic}: {info['date']}, {m['cpu']}, {m['cores']} cores, numba threads "
            f"{m['numba_threads']}, load {m['load_average_at_start']}; batch of {s.batch:,}"
        )
        print(table(results))
        print(
            "\nvs armkit: median time / armkit's median for the same operation, robot and "
            "call;\nabove 1, armkit is faster (2.00x: the other takes twice as long)."
        )
        print(f"Each one-call figure includes {overhead * 1e9:.0f} ns of harness call overhead.")
        print("Calls:\n" + notes(results))
        print(f"(written to {out.relative_to(HERE.parent)})")
    if not args.no_startup and (args.only is None or "startup" in args.only):
        import startup

        startup.main(["--quick"] if args.quick else [])
    if args.only is None or "long" in args.only:  # long chains: forward dynamics, simulate
        import aba

        aba.main(["--quick"] if args.quick else [])
    for topic in ("derivatives", "regressor"):  # issue 23's and issue 24's rows
        if args.only is None or topic in args.only:
            print(f"\n{topic}.py:")
            importlib.import_module(topic).main(["--quick"] if args.quick else [])
    return 0


if __name__ == "__main__":
    sys.exit(main())
