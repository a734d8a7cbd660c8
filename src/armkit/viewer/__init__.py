"""The arm in the browser: :func:`view` (and :func:`teach`, the same under the Robotics
Toolbox's name) serve an interactive page with viser, the optional extra ``armkit[view]``.

``import armkit`` does not import this package's viser parts: :func:`armkit.view` does,
on its first call, and says in one line how to install viser when it is missing.

- :mod:`.server` -- where the page is served, and what it may ask (the safety rules);
- :mod:`.readouts` -- the numbers at q, from armkit's public API;
- :mod:`.meshes` -- the URDF's visual meshes, or a stick figure;
- :mod:`.scene` -- the 3D nodes; :mod:`.panel` -- the sliders, toggles and readouts;
- :mod:`.player` -- a simulation played; :mod:`.app` -- the :class:`Viewer`.
"""

from __future__ import annotations

from .app import Viewer, teach, view
from .server import MissingViewerError, ViewerWarning

__all__ = ["MissingViewerError", "Viewer", "ViewerWarning", "teach", "view"]
