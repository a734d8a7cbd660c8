"""armkit past one machine: batches, workspace maps and simulations on a Dask cluster.

The optional extra ``armkit[dask]`` (dask, distributed, zarr). Nothing here is imported
by ``import armkit``; without the extra, a dask-only entry point says in one line how to
install it (:func:`require`).

- Every batched function of armkit takes a ``dask.array.Array`` for its configuration
  inputs (``q``, ``qd``, ``qdd``, ``tau``, wrenches, targets, ``J``) and returns lazy dask
  arrays chunked along the batch axes: ``armkit.fk(robot, Q)`` with ``Q`` of shape
  ``(10**9, 7)`` in chunks of 10**6 rows is a dask array ``(10**9, 4, 4)``. The function
  maps itself over the blocks (:mod:`armkit.scale.arrays`); result objects
  (``solve_velocity``, ``ik``) come back with dask arrays in their fields.
- ``armkit.simulate(robot, Q0, ...)`` with dask initial states runs blocks of runs on the
  workers and returns a :class:`LazyTrajectory` (:mod:`armkit.scale.simulation`);
  ``Trajectory.to_zarr`` and ``Trajectory.from_zarr`` store and read one a block at a time
  (:mod:`armkit.scale.stores`).
- :func:`connect` gives a ``dask.distributed.Client`` (a ``LocalCluster`` of this machine,
  or the scheduler at an address, with a clear error within its timeout) whose workers
  carry :class:`Workers`: each loads armkit's kernels once, and runs armkit's batches on as
  many threads as it has task threads (:mod:`armkit.scale.workers`).
- ``armkit sample`` / :func:`sample`: a workspace and dexterity map into a Zarr store, in
  resumable chunks (:mod:`armkit.scale.sample`); ``armkit.plot.workspace_map`` draws it.

See docs/scale.md.
"""

from __future__ import annotations

from .._lazy import lazy_names

#: Where each public name lives (imported on first use: dask is heavy).
_HOME = {
    "LazyTrajectory": "simulation",
    "SampleStore": "sample",
    "Workers": "workers",
    "connect": "workers",
    "open_sample": "sample",
    "require": "hook",
    "sample": "sample",
}

__all__ = sorted(_HOME)
__getattr__, __dir__ = lazy_names(__name__, _HOME)
