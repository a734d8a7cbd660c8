"""The workspace map of a sample in a Zarr store (``armkit sample``): where the end
effector reaches, and how dexterous the arm is there, from 10**9 points without loading
them.

:func:`workspace_map` bins the sampled positions on a grid in one or two planes (top view
x-y, side view x-z by default), reading the store a chunk at a time with dask (on the
cluster of the current ``distributed.Client`` when there is one): each cell is coloured
by the mean manipulability of the configurations that put the end effector there, and
drawn the more opaque the more of them there are (the reach density, on a log scale).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, brief
from . import checks
from .artists import new_figure

#: The planes a map can be drawn in: (axes of the position, their labels).
PLANES = {"xy": ((0, 1), ("x (m)", "y (m)")), "xz": ((0, 2), ("x (m)", "z (m)")),
          "yz": ((1, 2), ("y (m)", "z (m)"))}  # fmt: skip


def workspace_map(
    path: str | Path,
    *,
    planes: tuple[str, ...] = ("xy", "xz"),
    bins: int = 200,
    quantity: str = "manipulability",
    cmap: str = "viridis",
    title: str | None = None,
    size: tuple[int, int] = (1000, 480),
    dpi: float = 100,
    out: Any = None,
) -> Any:
    """The density map of a sample written by ``armkit sample`` (or
    :func:`armkit.scale.sample`) at ``path``, in each of ``planes``; returns the Figure
    (and writes it to ``out``, a .png, .svg, .pdf or .jpg, when given).

    Args:
        planes: ``"xy"``, ``"xz"``, ``"yz"``: one panel each.
        bins: cells along each axis (10 to 2,000).
        quantity: the colour: the mean per cell of ``"manipulability"``, or of ``log10``
            of the ``"condition"`` number.
    """
    what = "armkit.plot.workspace_map"
    from ..scale.sample import open_sample

    if not isinstance(planes, (tuple, list)) or not planes or len(planes) > 3:
        raise InputError(f"{what}: planes must be one to three of {', '.join(PLANES)}; got "
                         f"{brief(planes)}")  # fmt: skip
    for p in planes:
        checks.check_choice(p, "planes", tuple(PLANES), what)
    bins = checks.check_count(bins, "bins", what, 10, 2000)
    checks.check_choice(quantity, "quantity", ("manipulability", "condition"), what)
    checks.check_colormap(cmap, what)
    checks.check_text(title, "title", what)
    size = checks.check_size(size, what)
    checks.check_positive(dpi, "dpi", what, allow_none=False, maximum=1000)
    target = None if out is None else checks.output_path(out, "picture", what)
    store = open_sample(path)
    for need in ("position", quantity):
        if need not in store.arrays:
            raise InputError(
                f"{what}: {brief(str(path))} holds no {need} (it has "
                f"{', '.join(store.arrays)}): sample it with --what {need}"
            )
    maps = _maps(store, planes, bins, quantity)

    import matplotlib as mpl
    from matplotlib.colors import Normalize

    fig = new_figure(size, dpi)
    fig.set_layout_engine("constrained")
    values = np.concatenate([m[1][np.isfinite(m[1])] for m in maps])
    norm = Normalize(*(np.percentile(values, [1, 99]) if values.size else (0, 1)))
    colours = mpl.colormaps[cmap]
    label = ("mean manipulability $w = \\sqrt{\\det(J J^T)}$" if quantity == "manipulability"
             else "mean $\\log_{10}$ condition number of J")  # fmt: skip
    axes = []
    for k, (plane, (counts, mean, edges)) in enumerate(zip(planes, maps, strict=True)):
        ax = fig.add_subplot(1, len(planes), k + 1)
        rgba = colours(norm(np.nan_to_num(mean, nan=norm.vmin)))
        density = np.log1p(counts) / max(np.log1p(counts.max()), 1e-300)
        rgba[..., 3] = np.where(counts > 0, 0.15 + 0.85 * density, 0.0)
        la, lb = PLANES[plane][1]
        ax.imshow(np.swapaxes(rgba, 0, 1), origin="lower", interpolation="nearest",
                  extent=(edges[0][0], edges[0][-1], edges[1][0], edges[1][-1]),
                  gid=f"workspace-{plane}")  # fmt: skip
        ax.set_xlabel(la, fontsize=10)
        ax.set_ylabel(lb, fontsize=10)
        ax.set_aspect("equal")
        ax.set_title({"xy": "top view", "xz": "side view (x-z)", "yz": "side view (y-z)"}[plane],
                     fontsize=10)  # fmt: skip
        axes.append(ax)
    mappable = mpl.cm.ScalarMappable(norm=norm, cmap=colours)
    bar = fig.colorbar(mappable, ax=axes, shrink=0.85)
    bar.set_label(label + "\n(opacity: how many samples reach the cell, log scale)", fontsize=9)
    fig.suptitle(title if title is not None else (
        f"{store.robot.name}: workspace of {store.count:,} random configurations"),
        fontsize=11)  # fmt: skip
    if target is not None:
        fig.savefig(target)
    return fig


def _maps(store: Any, planes: tuple[str, ...], bins: int, quantity: str) -> list[tuple]:
    """Per plane: (counts, mean of the quantity, (edges_a, edges_b)), by dask over the
    store's chunks (two passes: the extent, then the histograms)."""
    import dask
    import dask.array as da

    P = store["position"]
    w = store[quantity]
    if quantity == "condition":
        w = da.log10(w)
    lo, hi = dask.compute(P.min(axis=0), P.max(axis=0))
    span = np.maximum(hi - lo, 1e-9)
    lo, hi = lo - 0.02 * span, hi + 0.02 * span
    lazy = []
    for plane in planes:
        a, b = PLANES[plane][0]
        rng = [(lo[a], hi[a]), (lo[b], hi[b])]
        XY = P[:, [a, b]]
        counts, edges = da.histogramdd(XY, bins=bins, range=rng)
        sums, _ = da.histogramdd(XY, bins=bins, range=rng, weights=w)
        lazy.append((counts, sums, edges))
    done = dask.compute(*[(c, s) for c, s, _ in lazy])
    out = []
    for (counts, sums), (_, _, edges) in zip(done, lazy, strict=True):
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
        out.append((counts, mean, tuple(np.asarray(e) for e in edges)))
    return out
