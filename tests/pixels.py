"""Reading pictures back: render a figure, find where a world point lands, test colours.

World points go to pixels through the figure's own transforms: for a 3D axes its
projection matrix (``ax.get_proj()``, the one it draws with) and then ``ax.transData``;
for a 2D axes ``ax.transData`` of the picture coordinates.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg

Mask = Callable[[np.ndarray], np.ndarray]


def render(fig) -> np.ndarray:
    """The figure as an RGB image, ``(H, W, 3)`` uint8 (row 0 at the top)."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


@dataclass(frozen=True)
class Picture:
    """What a test reads from a picture file; the file is closed again when it is made."""

    format: str
    size: tuple[int, int]
    frames: np.ndarray  # (frames, H, W, 3) uint8, RGB
    durations: list[int]  # ms per frame (GIF), else []

    @property
    def n_frames(self) -> int:
        return len(self.frames)

    @property
    def rgb(self) -> np.ndarray:
        return self.frames[0]


def picture(path: str | Path) -> Picture:
    """Read every frame of ``path`` and close it (an image left open warns when collected,
    inside whatever test is running then)."""
    from PIL import Image

    with Image.open(path) as im:
        frames, durations = [], []
        for i in range(getattr(im, "n_frames", 1)):
            im.seek(i)
            frames.append(np.asarray(im.convert("RGB")))
            if "duration" in im.info:
                durations.append(im.info["duration"])
        return Picture(im.format, im.size, np.array(frames), durations)


def pixel_of(ax, p, height: int) -> np.ndarray:
    """``(col, row)`` of world point ``p`` (3D axes) or picture point ``p`` (2D axes)."""
    p = np.asarray(p, dtype=float)
    if getattr(ax, "name", "") == "3d":
        from mpl_toolkits.mplot3d import proj3d

        x, y, _ = proj3d.proj_transform(p[0], p[1], p[2], ax.get_proj())
        xy = ax.transData.transform((x, y))
    else:
        xy = ax.transData.transform(p[:2])
    return np.array([xy[0], height - xy[1]])


def red(img: np.ndarray) -> np.ndarray:
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return (r > 170) & (g < 100) & (b < 100)


def green(img: np.ndarray) -> np.ndarray:
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return (g > 120) & (r < 100) & (b < 100) & (g - r > 60)


def blue(img: np.ndarray) -> np.ndarray:
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return (b > 160) & (r < 90) & (b - g > 60)


def purple(img: np.ndarray) -> np.ndarray:  # the velocity ellipsoid, #7b3294
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return (r > 90) & (b > 110) & (g < 90) & (b - g > 50)


def dark(img: np.ndarray) -> np.ndarray:  # the links, #3a3a3a
    return np.all(img < 90, axis=-1)


def near(mask: np.ndarray, px: np.ndarray, radius: float) -> bool:
    """Whether some pixel of ``mask`` lies within ``radius`` of ``px (col, row)``."""
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return False
    d = np.hypot(cols + 0.5 - px[0], rows + 0.5 - px[1])
    return bool(d.min() <= radius)


def gid_artists(fig, gid: str) -> list:
    """Every artist of the figure with this gid."""
    return [a for a in fig.findobj() if a.get_gid() == gid]


def line_points(line) -> np.ndarray:
    """A line's vertices: ``(m, 3)`` world points (3D) or ``(m, 2)`` picture points (2D)."""
    if hasattr(line, "get_data_3d"):
        return np.column_stack(line.get_data_3d())
    return np.asarray(line.get_xydata())
