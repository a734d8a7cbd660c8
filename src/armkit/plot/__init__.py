"""Pictures of arms: frames, ellipsoids, Jacobian columns, trajectories and animations.

matplotlib is imported on the first use of a drawing function (``import armkit`` and
``import armkit.plot`` do not import it). Nothing here chooses a matplotlib backend or
calls ``show``: new figures are :class:`ArmkitFigure` objects that pyplot does not track,
so they save through Agg on a machine without a screen, show inline in a notebook, never
block, and are freed like any object in a loop. Pass ``ax=`` to draw into axes of your
own (``plt.subplots()``, then ``plt.show()``).

- :func:`arm` -- one configuration: links, joints, DH frames, base, tool; optionally the
  velocity or force ellipsoid and the Jacobian's columns at the end effector or a point.
- :func:`animate` -- a GIF (or MP4 with ffmpeg) of anything with ``.t`` and ``.q`` (a
  ``Motion`` from ``armkit.resolved_rate``, a simulation's ``Trajectory``), or of a batch.
- :func:`timeseries` -- q, qd, tau and energy over time (what ``Trajectory.plot()`` draws).
- :func:`workspace` -- reachable points coloured by manipulability.
- :func:`workspace_map` -- the density map of a sample in a Zarr store (``armkit sample``).
- :func:`singularities` -- the smallest singular value and the condition number along a
  joint path, with the nearest singularity marked.
- :func:`save`, :func:`output_path` -- save a figure / check an output name first.

Every function checks its inputs before drawing anything and raises
:class:`armkit.InputError` naming the argument, what it got and what it expected.
"""

from __future__ import annotations

from .._lazy import lazy_names

#: Where each public name lives; a submodule (and matplotlib with the drawing ones) is
#: imported on first use, so that ``armkit.plot.output_path`` or ``scene`` stay light.
_HOME = {
    "ArmScene": "geometry",
    "ArmkitFigure": "artists",
    "Plane": "geometry",
    "animate": "movie",
    "arm": "picture",
    "output_path": "checks",
    "plane_of": "geometry",
    "save": "picture",
    "scene": "geometry",
    "singularities": "charts",
    "timeseries": "charts",
    "workspace": "charts",
    "workspace_map": "density",
}

__all__ = sorted(_HOME)
__getattr__, __dir__ = lazy_names(__name__, _HOME)
