"""Dask workers done right for armkit, and the client that reaches them.

- :class:`Workers`, a ``distributed`` worker plugin (:func:`connect` registers it; or
  ``client.register_plugin(armkit.scale.Workers())`` on a client of your own). On every
  worker, once, when it starts (a restarted worker too), before any task:

  - armkit's batches run on ``threads`` threads per task (``ARMKIT_THREADS``, default 1,
    and ``NUMBA_NUM_THREADS`` the same): Dask's task threads are the parallelism, so a
    worker of k threads runs k batches of one thread each, and the threads do not
    multiply (2 workers x 1 thread on 2 cores use 2 threads, not 4);
  - the kernels are compiled or loaded (``armkit warm``'s groups, on a helper thread so
    that the worker keeps answering its scheduler). numba's on-disk cache is shared by the
    processes of one machine: the first worker there to start compiles into it under a
    file lock and leaves a mark, and the others wait for the lock, see the mark and only
    load, side by side. So the cache is filled once per machine (and never by two
    processes at once), and no task pays for a compile.

- :func:`connect`: a ``distributed.Client`` on a ``LocalCluster`` of this machine (one
  single-threaded worker process per CPU) or on the scheduler at an address, with the
  plugin registered. An address where nothing answers is a :class:`ClusterError` at
  once when the connection is refused, and within ``timeout`` (10 s) otherwise.
"""

from __future__ import annotations

import asyncio
import contextlib
import hashlib
import logging
import os
import socket
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from ..errors import ArmkitError
from .hook import require

require("armkit.scale.workers")

from distributed import Client  # noqa: E402
from distributed.diagnostics.plugin import WorkerPlugin  # noqa: E402

#: Seconds to wait for a scheduler to answer.
TIMEOUT = 10.0


class ClusterError(ArmkitError, ConnectionError):
    """No Dask scheduler answers at the address given (or it has no workers)."""


class Workers(WorkerPlugin):
    """Set each worker up for armkit once (see the module docstring).

    Args:
        threads: armkit's threads per task (``ARMKIT_THREADS``): 1 when the worker has one
            task thread per core (Dask's way); more only for workers given fewer threads
            than cores.
        groups: which of ``armkit warm``'s groups of kernels to load (default all:
            ``armkit._warm.TASKS``; loading them all from the cache takes 2-5 s).
    """

    name = "armkit"
    idempotent = False  # registered again (other groups), the new one replaces it

    def __init__(self, threads: int = 1, groups: tuple[str, ...] | None = None) -> None:
        if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
            raise ArmkitError(f"threads must be a whole number >= 1; got {threads!r}")
        from .._warm import TASKS

        unknown = set(groups or ()) - set(TASKS)
        if unknown:
            raise ArmkitError(f"groups: no group {sorted(unknown)}; groups are {sorted(TASKS)}")
        self.threads, self.groups = threads, tuple(groups or TASKS)

    async def setup(self, worker: Any) -> None:
        os.environ["ARMKIT_THREADS"] = str(self.threads)
        os.environ["ARMKIT_QUIET"] = "1"  # a worker's stderr is a log: no compile notices
        if "numba" not in sys.modules:  # read when numba is first imported
            os.environ["NUMBA_NUM_THREADS"] = str(self.threads)
        await asyncio.to_thread(warm_once, self.groups)


def warm_once(groups: tuple[str, ...]) -> float:
    """Compile or load the kernels of ``groups`` in this process, the first process of
    this machine to get here compiling them into numba's cache under a file lock (see the
    module docstring). Returns the seconds it took."""
    from .._warm import TASKS

    start = time.perf_counter()
    mark = _mark(groups)
    with _locked(mark.with_suffix(".lock")):
        first = not mark.exists()
        if first:
            for name in groups:
                TASKS[name]()
            mark.touch()
    if not first:  # filled by another process: load side by side
        for name in groups:
            TASKS[name]()
    return time.perf_counter() - start


def _mark(groups: tuple[str, ...]) -> Path:
    """The file that says the kernels of ``groups`` are in this machine's numba cache: named
    after the kernels' sources (path and time of change), numba's version and the groups."""
    import numba

    sources = sorted((Path(__file__).resolve().parents[1] / "_kernels").glob("*.py"))
    key = repr(
        (numba.__version__, sys.version, sorted(groups),
         [(str(p), p.stat().st_mtime_ns) for p in sources])
    )  # fmt: skip
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    return Path(tempfile.gettempdir()) / f"armkit-kernels-{digest}.ready"


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: each worker warms on its own
        yield
        return
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def connect(
    scheduler: str | None = None,
    *,
    timeout: float = TIMEOUT,
    n_workers: int | None = None,
    threads: int = 1,
    groups: tuple[str, ...] | None = None,
) -> Client:
    """A ``distributed.Client`` whose workers carry :class:`Workers`.

    Args:
        scheduler: the address of a running scheduler (``tcp://host:8786``, ``host:8786``);
            None starts a ``LocalCluster`` of this machine (``n_workers`` processes, default
            one per CPU, one thread each), closed with the client.
        timeout: seconds to wait for the scheduler to answer.
        threads, groups: as :class:`Workers`.

    Raises:
        ClusterError: nothing answers at ``scheduler`` (refused: at once; silent: after
            ``timeout``).
    """
    plugin = Workers(threads, groups)
    if (
        isinstance(timeout, bool)
        or not isinstance(timeout, (int, float))
        or not (0 < timeout <= 3600)
    ):
        raise ClusterError(f"timeout must be a number of seconds in (0, 3600]; got {timeout!r}")
    if scheduler is None:
        from .._batch import threads as cpus

        # armkit's own cluster, closed with the client: its workers' log lines (a heartbeat
        # that meets the closing scheduler) are noise for whoever called armkit
        client = Client(n_workers=n_workers or cpus(), threads_per_worker=1, processes=True,
                        dashboard_address=None, silence_logs=logging.CRITICAL)  # fmt: skip
    else:
        client = _reach(scheduler, timeout)
    try:
        try:
            client.wait_for_workers(1, timeout=timeout)
        except TimeoutError:
            raise ClusterError(
                f"the scheduler at {scheduler} has no workers (none joined within "
                f"{timeout:g} s): start some with `dask worker {scheduler}`"
            ) from None
        client.register_plugin(plugin)
    except BaseException:
        client.close()
        raise
    return client


def _reach(address: str, timeout: float) -> Client:
    if not isinstance(address, str) or not address.strip():
        raise ClusterError(f"scheduler address must be text such as tcp://host:8786; got "
                           f"{address!r}")  # fmt: skip
    address = address.strip()
    url = urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        host, port = url.hostname, url.port
    except ValueError:
        host = port = None
    if url.scheme == "tcp" and (not host or port is None):
        raise ClusterError(f"scheduler address {address!r} is not host:port (such as "
                           "tcp://10.0.0.5:8786)")  # fmt: skip
    start = time.monotonic()
    if url.scheme == "tcp":
        try:
            socket.create_connection((host, port), timeout=timeout).close()
        except OSError as e:
            why = (
                "refused"
                if isinstance(e, ConnectionRefusedError)
                else (f"no answer within {timeout:g} s" if isinstance(e, TimeoutError) else str(e))
            )
            raise ClusterError(
                f"no Dask scheduler at {address}: {why} (start one with `dask scheduler`, or "
                "leave out the address to use a LocalCluster of this machine)"
            ) from None
    left = max(0.5, timeout - (time.monotonic() - start))
    try:
        _handshake(address, left)  # Client's own timeout does not cover a silent listener
        return Client(address, timeout=max(0.5, timeout - (time.monotonic() - start)))
    except (OSError, TimeoutError) as e:
        raise ClusterError(
            f"no Dask scheduler answered at {address} within {timeout:g} s ({type(e).__name__}: "
            f"{' '.join(str(e).split())[:200] or 'no answer'}): is it a Dask scheduler's address?"
        ) from None


def _handshake(address: str, timeout: float) -> None:
    """Ask the scheduler at ``address`` who it is, within ``timeout`` seconds in all (on a
    thread of its own: the caller may be inside an event loop). TimeoutError or OSError
    when it does not answer as a Dask scheduler."""
    from distributed.comm import connect as open_comm

    async def identity() -> Any:
        comm = await open_comm(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    box: dict[str, Any] = {}

    def target() -> None:
        try:
            box["answer"] = asyncio.run(asyncio.wait_for(identity(), timeout))
        except BaseException as e:  # handed to the waiting thread
            box["error"] = e

    helper = threading.Thread(target=target, name="armkit-handshake", daemon=True)
    helper.start()
    helper.join(timeout + 1.0)
    if "error" in box:
        error = box["error"]
        raise error if isinstance(error, (OSError, TimeoutError)) else OSError(str(error))
    answer = box.get("answer")
    if not isinstance(answer, dict) or answer.get("type") != "Scheduler":
        raise TimeoutError(f"the answer was not a Dask scheduler's: {str(answer)[:80]}")
