"""Robot description files (YAML): :func:`load` and :func:`save`, which round-trip; both
also take URDF files (``.urdf``, see :mod:`armkit.urdf`).

The format (radians unless the file says ``angles: degrees``)::

    name: planar-2r
    convention: standard            # or: modified (Craig), general (placements); required
    angles: radians                 # optional: radians (default) or degrees
    gravity: [0, -9.81, 0]          # optional, default [0, 0, -9.81]
    base: {xyz: [0, 0, 0.5], rpy: [0, 0, pi/2]}   # optional 4x4 list or xyz/rpy
    tool: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]
    description: free text          # optional
    sources: [where the numbers come from]        # optional list of citations
    links:
      - {name: upper, joint: revolute, a: 1.0, alpha: 0.0, d: 0.0, theta: 0.0,
         qlim: [-3.1, 3.1], mass: 1.0, com: [-0.5, 0, 0],
         inertia: [[0, 0, 0], [0, 0.0833, 0], [0, 0, 0.0833]]}
      - {name: fore, joint: revolute, a: 1.0}

Per link: ``joint`` (required), ``name``, ``a``, ``alpha``, ``d``, ``theta`` (default 0),
``qlim``, ``mass``, ``com``, ``inertia`` (3x3, or 3 numbers for a diagonal tensor),
``armature``, ``viscous``, ``coulomb``, ``qd_max``, ``tau_max``. Numbers may be written as
arithmetic such as ``pi/2``. A general chain (``convention: general``) gives each link a
``placement`` (joint i's frame in frame {i-1}, xyz/rpy or 4x4) and an ``axis`` (in that
frame, default ``[0, 0, 1]``) instead of a DH row. With ``angles: degrees`` the angles are
alpha, theta, the limits and velocity limits of revolute joints, and the rpy of base, tool
and placements. Unknown keys are errors; every error names the file, the link (index and
name) and the field.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ._expr import parse_number
from .errors import ChainError, FileFormatError, ModelError, RobotNotFoundError
from .model import Link, Robot, validate_link
from .transforms import transform_from_xyz_rpy

__all__ = ["dumps", "load", "loads", "save"]

TOP_KEYS = {
    "name",
    "convention",
    "angles",
    "gravity",
    "base",
    "tool",
    "links",
    "description",
    "sources",
}
LINK_KEYS = {
    "name",
    "joint",
    "a",
    "alpha",
    "d",
    "theta",
    "qlim",
    "mass",
    "com",
    "inertia",
    "armature",
    "viscous",
    "coulomb",
    "qd_max",
    "tau_max",
    "placement",
    "axis",
}


class _Where:
    """Builds messages that name the file, the link and the field."""

    def __init__(self, source: str):
        self.source = source
        self.link = ""

    def error(self, field: str, problem: str, line: int | None = None) -> FileFormatError:
        at = f", line {line}" if line else ""
        fld = f"field {field!r}: " if field else ""
        return FileFormatError(f"{self.source}{at}: {self.link}{fld}{problem}")


def _yaml() -> Any:
    import yaml

    class Loader(yaml.SafeLoader):
        """Safe loader that remembers the line of each mapping (for messages)."""

    def construct_mapping(loader: Any, node: Any, deep: bool = False) -> Any:
        mapping = _LineDict(yaml.SafeLoader.construct_mapping(loader, node, deep=True))
        mapping.line = node.start_mark.line + 1
        return mapping

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, construct_mapping)
    return yaml, Loader


class _LineDict(dict):
    line: int | None = None


def _number(x: Any, w: _Where, field: str, line: int | None) -> float:
    if isinstance(x, bool):
        raise w.error(field, f"expected a number; got {x!r}", line)
    if isinstance(x, (int, float)):
        return float(x)
    if isinstance(x, str):
        try:
            return parse_number(x)
        except ValueError as e:
            raise w.error(field, str(e), line) from None
    raise w.error(field, f"expected a number; got {x!r}", line)


def _numbers(x: Any, size: int, w: _Where, field: str, line: int | None) -> list[float]:
    if not isinstance(x, (list, tuple)) or len(x) != size:
        raise w.error(field, f"expected a list of {size} numbers; got {x!r}", line)
    return [_number(v, w, field, line) for v in x]


def _transform(x: Any, w: _Where, field: str, deg: bool, line: int | None) -> np.ndarray:
    if isinstance(x, dict):
        unknown = sorted(set(x) - {"xyz", "rpy"})
        if unknown:
            raise w.error(field, f"unknown key(s) {unknown}; expected xyz and/or rpy", line)
        xyz = _numbers(x.get("xyz", [0, 0, 0]), 3, w, field + ".xyz", line)
        rpy = _numbers(x.get("rpy", [0, 0, 0]), 3, w, field + ".rpy", line)
        if deg:
            rpy = [math.radians(v) for v in rpy]
        return transform_from_xyz_rpy(xyz, rpy)
    if isinstance(x, list) and len(x) == 4:
        return np.array([_numbers(r, 4, w, field, line) for r in x])
    raise w.error(
        field, f"expected a 4x4 matrix or {{xyz: [x, y, z], rpy: [r, p, y]}}; got {x!r}", line
    )


def _link(i: int, raw: Any, w: _Where, deg: bool, top_line: int | None) -> Link:
    w.link = f"link {i}: "
    if not isinstance(raw, dict):
        raise w.error("", f"expected a mapping of link fields; got {raw!r}", top_line)
    line = getattr(raw, "line", top_line)
    name = raw.get("name", f"link{i}")
    if not isinstance(name, str) or not name:
        raise w.error("name", f"expected a non-empty string; got {name!r}", line)
    w.link = f"link {i} ({name!r}): "
    unknown = sorted(set(raw) - LINK_KEYS)
    if unknown:
        raise w.error("", f"unknown field(s) {unknown}; expected some of {sorted(LINK_KEYS)}", line)
    if "joint" not in raw:
        raise w.error("joint", "missing; expected 'revolute' or 'prismatic'", line)
    joint = raw["joint"]
    if joint not in ("revolute", "prismatic"):
        raise w.error("joint", f"expected 'revolute' or 'prismatic'; got {joint!r}", line)
    rad = math.radians if deg else float
    rev_rad = rad if joint == "revolute" else float
    kw: dict[str, Any] = {"joint": joint, "name": name}
    for f in ("a", "d"):
        kw[f] = _number(raw.get(f, 0.0), w, f, line)
    for f in ("alpha", "theta"):
        kw[f] = rad(_number(raw.get(f, 0.0), w, f, line))
    for f in ("armature", "viscous", "coulomb"):
        if f in raw:
            kw[f] = _number(raw[f], w, f, line)
    if "tau_max" in raw:
        kw["tau_max"] = _number(raw["tau_max"], w, "tau_max", line)
    if "qd_max" in raw:
        kw["qd_max"] = rev_rad(_number(raw["qd_max"], w, "qd_max", line))
    if raw.get("qlim") is not None:
        kw["qlim"] = tuple(rev_rad(v) for v in _numbers(raw["qlim"], 2, w, "qlim", line))
    if raw.get("mass") is not None:
        kw["mass"] = _number(raw["mass"], w, "mass", line)
    if "placement" in raw:
        kw["placement"] = _transform(raw["placement"], w, "placement", deg, line)
    if "axis" in raw:
        kw["axis"] = _numbers(raw["axis"], 3, w, "axis", line)
    if "com" in raw:
        kw["com"] = _numbers(raw["com"], 3, w, "com", line)
    if "inertia" in raw:
        I = raw["inertia"]
        if isinstance(I, list) and len(I) == 3 and all(isinstance(r, list) for r in I):
            kw["inertia"] = [_numbers(r, 3, w, "inertia", line) for r in I]
        elif isinstance(I, list) and len(I) == 3:
            kw["inertia"] = np.diag(_numbers(I, 3, w, "inertia", line))
        else:
            raise w.error(
                "inertia",
                f"expected a 3x3 matrix or 3 diagonal moments [Ixx, Iyy, Izz]; got {I!r}",
                line,
            )
    link = Link(**kw)
    try:
        validate_link(
            link, f"{w.source}{', line ' + str(line) if line else ''}: link {i} ({name!r})"
        )
    except ModelError as e:
        raise FileFormatError(str(e)) from None
    return link


def _from_mapping(data: Any, source: str) -> Robot:
    w = _Where(source)
    if not isinstance(data, dict):
        raise w.error("", f"expected a mapping at the top level; got {type(data).__name__}")
    line = getattr(data, "line", None)
    unknown = sorted(set(data) - TOP_KEYS)
    if unknown:
        raise w.error("", f"unknown key(s) {unknown}; expected some of {sorted(TOP_KEYS)}", line)
    name = data.get("name", Path(source).stem if source != "<string>" else "robot")
    if not isinstance(name, str):
        raise w.error("name", f"expected a string; got {name!r}", line)
    conv = data.get("convention")
    if conv not in ("standard", "modified", "general"):
        raise w.error(
            "convention",
            f"expected 'standard' (DH: Spong, the notes), 'modified' (DH: Craig) or "
            f"'general' (joint placements and axes); got {conv!r}",
            line,
        )
    angles = data.get("angles", "radians")
    if angles not in ("radians", "degrees"):
        raise w.error("angles", f"expected 'radians' or 'degrees'; got {angles!r}", line)
    deg = angles == "degrees"
    links = data.get("links")
    if not isinstance(links, list) or not links:
        raise w.error("links", "expected a non-empty list of links", line)
    kw: dict[str, Any] = {}
    if "gravity" in data:
        kw["gravity"] = _numbers(data["gravity"], 3, w, "gravity", line)
    for f in ("base", "tool"):
        if data.get(f) is not None:
            kw[f] = _transform(data[f], w, f, deg, line)
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise w.error("description", f"expected a string; got {desc!r}", line)
    src = data.get("sources", [])
    if isinstance(src, str):
        src = [src]
    if not isinstance(src, list) or not all(isinstance(s, str) for s in src):
        raise w.error("sources", f"expected a list of strings; got {src!r}", line)
    parsed = [_link(i, raw, w, deg, line) for i, raw in enumerate(links, start=1)]
    w.link = ""
    try:
        return Robot.from_dh(
            parsed, convention=conv, name=name, description=desc, sources=src, **kw
        )
    except FileFormatError:
        raise
    except ModelError as e:
        raise FileFormatError(f"{source}: {e}") from None


def loads(text: str, source: str = "<string>") -> Robot:
    """A robot from the text of a robot file; ``source`` names it in messages."""
    yaml, Loader = _yaml()
    try:
        data = yaml.load(text, Loader=Loader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        at = f", line {mark.line + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e)
        raise FileFormatError(f"{source}{at}: not valid YAML: {problem}") from None
    return _from_mapping(data, source)


def load(
    name_or_path: str | os.PathLike[str],
    *,
    tip: str | None = None,
    base: str | None = None,
) -> Robot:
    """A built-in robot by name (see :func:`armkit.robots.names`), a robot file (YAML) or a
    URDF file (``.urdf``, or any file that starts like XML) by path.

    Args:
        name_or_path: the name or the path.
        tip, base: URDF files only: the links the chain runs between (default: the root,
            and the only leaf; see :func:`armkit.urdf.read_urdf`).

    Raises:
        RobotNotFoundError: neither a built-in name nor an existing file; the message
            lists the built-in robots.
        FileFormatError: the file is malformed (names file, line, link and field).
        ChainError: ``tip`` or ``base`` given for a robot that is not a URDF file, or
            not naming a chain of the URDF tree.
    """
    from . import robots
    from .urdf import is_urdf, load_urdf

    s = os.fspath(name_or_path)
    path = Path(s)
    if path.is_file() and is_urdf(path):
        return load_urdf(path, tip=tip, base=base)
    if not path.is_file():
        builtin = robots.path(s)
        if builtin is None:
            raise RobotNotFoundError(
                f"no built-in robot or file named {s!r}; built-in robots: "
                + ", ".join(robots.names())
            )
        path = builtin
        source = f"built-in robot {path.stem!r} ({path.name})"
    else:
        source = str(path)
    if tip is not None or base is not None:
        raise ChainError(
            f"{s}: tip= and base= choose a chain in a URDF file; this is not one (a URDF "
            "file's name ends in .urdf)"
        )
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise FileFormatError(f"{source}: cannot read the file: {e}") from None
    return loads(text, source)


def _plain(x: Any) -> Any:
    """Numbers as Python floats (so that YAML writes their shortest exact repr)."""
    if isinstance(x, np.ndarray):
        return [_plain(v) for v in x.tolist()]
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (float, np.floating, int)) and not isinstance(x, bool):
        return float(x) + 0.0  # + 0.0: no "-0.0"
    return x


def to_mapping(robot: Robot) -> dict[str, Any]:
    """The robot as the plain mapping a robot file holds (angles in radians)."""
    out: dict[str, Any] = {"name": robot.name, "convention": robot.convention}
    if robot.description:
        out["description"] = robot.description
    if robot.sources:
        out["sources"] = list(robot.sources)
    out["gravity"] = _plain(robot.gravity)
    for f in ("base", "tool"):
        T = getattr(robot, f)
        if not np.array_equal(T, np.eye(4)):
            out[f] = _plain(T)
    links = []
    for lk in robot.links:
        d: dict[str, Any] = {"name": lk.name, "joint": lk.joint}
        if robot.convention == "general":
            d["placement"] = _transform_entry(lk.placement)
            d["axis"] = _plain(lk.axis)
        else:
            for f in ("a", "alpha", "d", "theta"):
                d[f] = float(getattr(lk, f))
        if lk.qlim is not None:
            d["qlim"] = _plain(lk.qlim)
        if lk.mass is not None:
            d["mass"] = float(lk.mass)
            d["com"] = _plain(lk.com)
            I = lk.inertia
            d["inertia"] = (
                _plain(np.diag(I)) if np.array_equal(I, np.diag(np.diag(I))) else _plain(I)
            )
        for f in ("armature", "viscous", "coulomb"):
            if getattr(lk, f):
                d[f] = float(getattr(lk, f))
        for f in ("qd_max", "tau_max"):
            if getattr(lk, f) is not None:
                d[f] = float(getattr(lk, f))
        links.append(d)
    out["links"] = links
    return out


def _transform_entry(T: np.ndarray) -> Any:
    """``{xyz, rpy}`` when that reads back as exactly T, else the 4x4 matrix."""
    from .transforms import rpy_from_matrix

    xyz, rpy = T[:3, 3], rpy_from_matrix(T[:3, :3])
    if np.array_equal(transform_from_xyz_rpy(xyz, rpy), T):
        return {"xyz": _plain(xyz), "rpy": _plain(rpy)}
    return _plain(T)


def dumps(robot: Robot) -> str:
    """The text of a robot file for ``robot`` (radians; floats written exactly)."""
    import yaml

    class Dumper(yaml.SafeDumper):
        pass

    def flow_list(dumper: Any, data: list) -> Any:
        flat = all(not isinstance(v, (list, dict)) for v in data)
        return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flat)

    Dumper.add_representer(list, flow_list)
    return yaml.dump(
        to_mapping(robot), Dumper=Dumper, sort_keys=False, default_flow_style=False, width=100
    )


def save(robot: Robot, path: str | os.PathLike[str]) -> Path:
    """Write ``robot`` as a robot file, or as URDF when the name ends in ``.urdf``.

    ``load(path)`` gives back an equal robot from a robot file; from URDF, a general chain
    with the same kinematics and dynamics (see :func:`armkit.urdf.dumps_urdf`).
    """
    p = Path(path)
    if p.suffix.lower() == ".urdf":
        from .urdf import save_urdf

        return save_urdf(robot, p)
    p.write_text(dumps(robot), encoding="utf-8")
    return p
