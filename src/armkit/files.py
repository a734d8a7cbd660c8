"""Robot description files (YAML): :func:`load` and :func:`save`, which round-trip; both
also take URDF files (``.urdf``, see :mod:`armkit.urdf`).

The format (radians unless the file says ``angles: degrees``)::

    name: planar-2r
    convention: standard            # or: modified (Craig), general (placements); default standard
    angles: radians                 # optional: radians (default) or degrees
    gravity: [0, -9.81, 0]          # optional, default [0, 0, -9.81]
    base: {xyz: [0, 0, 0.5], rpy: [0, 0, pi/2]}   # optional 4x4 list or xyz/rpy
    tool: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]
    description: free text          # optional
    sources: [where the numbers come from]        # optional list of citations
    strict: false                   # optional: true refuses an inertia no real body has
    links:
      - {name: upper, joint: revolute, a: 1.0, alpha: 0.0, d: 0.0, theta: 0.0,
         qlim: [-3.1, 3.1], mass: 1.0, com: [-0.5, 0, 0],
         inertia: [[0, 0, 0], [0, 0.0833, 0], [0, 0, 0.0833]]}
      - {name: fore, joint: revolute, a: 1.0, mass: 1.0, com: [-0.5, 0, 0],
         inertia: {zz: 0.0833}}     # a textbook's moment about the joint axis only

Per link: ``joint`` (required), ``name``, ``a``, ``alpha``, ``d``, ``theta`` (default 0),
``qlim``, ``mass``, ``com``, ``inertia`` (3x3, 3 numbers for a diagonal tensor, or named
entries ``{xx, yy, zz, xy, xz, yz}``, the others 0), ``armature``, ``viscous``,
``coulomb``, ``qd_max``, ``tau_max``. Numbers may be written as arithmetic such as
``pi/2``. A general chain (``convention: general``) gives each link a ``placement``
(joint i's frame in frame {i-1}, xyz/rpy or 4x4) and an ``axis`` (in that frame, default
``[0, 0, 1]``) instead of a DH row. With ``angles: degrees`` the angles are alpha, theta,
the limits and velocity limits of revolute joints, and the rpy of base, tool and
placements. Unknown keys and keys given twice are errors; every error names the file, the
line, the link (index and name) and the field.

An inertia tensor must be symmetric and positive semi-definite; one whose principal
moments break the triangle inequality ``I1 + I2 >= I3`` (no real body has it, but
textbooks and some published models do) loads with a
:class:`~armkit.PhysicallyImplausibleWarning`, or is refused with ``strict: true`` or
``load(..., strict=True)``.

Reading is bounded, so that no file can take long or much memory: at most
:data:`MAX_BYTES` bytes, :data:`MAX_NODES` YAML values (aliases counted as often as they
are used, so no "billion laughs"), nesting :data:`MAX_DEPTH` deep and :data:`MAX_LINKS`
links; a name is at most :data:`MAX_NAME` characters; messages quote at most a few dozen
characters of any value.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ._expr import parse_number
from ._inputs import flag
from .errors import (
    ChainError,
    FileFormatError,
    InputError,
    ModelError,
    RobotNotFoundError,
    brief,
)
from .model import Link, Robot, implausible_inertia, inertia_matrix, validate_link
from .transforms import transform_from_xyz_rpy

__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_LINKS", "MAX_NAME", "MAX_NODES", "dumps", "load",
           "loads", "read_file", "save"]  # fmt: skip

MAX_BYTES = 2**20
"""Largest robot file read (1 MiB; a 500-link file is about 250 kB)."""
MAX_NODES = 100_000
"""Most YAML values (numbers, strings, lists, mappings) in a file, an alias counted once per
use (a 500-link file has about 30,000; reading 100,000 takes about 0.15 s)."""
MAX_DEPTH = 20
"""Deepest nesting of lists and mappings (a robot file needs 5)."""
MAX_LINKS = 500
"""Most links in a robot file (as :data:`armkit.urdf.MAX_JOINTS` for a URDF chain)."""
MAX_NAME = 200
"""Longest robot or link name, in characters."""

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
    "strict",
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
DEFAULT_CONVENTION = "standard"


class _Where:
    """Builds messages that name the file, the link and the field."""

    def __init__(self, source: str):
        self.source = source
        self.link = ""

    def error(self, field: str, problem: str, line: int | None = None) -> FileFormatError:
        at = f", line {line}" if line else ""
        fld = f"field {field!r}: " if field else ""
        return FileFormatError(f"{self.source}{at}: {self.link}{fld}{problem}")


def _yaml(source: str = "<string>") -> Any:
    """PyYAML and the loader armkit reads robot files with: YAML's safe loader (libyaml's
    when it is there, ten times faster), remembering the line of each mapping (for
    messages) and refusing a key given twice (``source`` names the file)."""
    import yaml

    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

    class Loader(base):  # type: ignore[misc,valid-type]
        """Safe loader that remembers the line of each mapping and refuses repeated keys."""

    def construct_mapping(loader: Any, node: Any, deep: bool = False) -> Any:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = loader.construct_object(key_node, deep=True)
            try:
                first = seen.get(key)
            except TypeError:  # an unhashable key: the constructor says so below
                continue
            if first is not None:
                raise FileFormatError(
                    f"{source}, line {key_node.start_mark.line + 1}: the key {brief(key, 40)} "
                    f"is given twice (first on line {first}); YAML would keep the last one "
                    "silently, armkit refuses the file"
                )
            seen[key] = key_node.start_mark.line + 1
        mapping = _LineDict(yaml.SafeLoader.construct_mapping(loader, node, deep=True))
        mapping.line = node.start_mark.line + 1
        return mapping

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, construct_mapping)
    return yaml, Loader, base


class _LineDict(dict):
    line: int | None = None


def _prescan(yaml: Any, base: Any, text: str, source: str) -> None:
    """Walk the YAML events (libyaml: fast, constant memory) before building anything: a
    FileFormatError if the document holds more than MAX_NODES values once its aliases are
    expanded, or nests deeper than MAX_DEPTH. So a file of nested aliases ("billion
    laughs") or a flood of small values fails in a fraction of a second."""
    ev = yaml.events
    sizes: dict[str, int] = {}  # anchor -> number of values it stands for
    stack: list[list[Any]] = []  # open collections: [anchor, values so far]
    total = 0
    for event in yaml.parse(text, Loader=base):
        if isinstance(event, (ev.MappingStartEvent, ev.SequenceStartEvent)):
            stack.append([event.anchor, 1])
            if len(stack) > MAX_DEPTH:
                line = event.start_mark.line + 1
                raise FileFormatError(
                    f"{source}, line {line}: lists and mappings nested more than {MAX_DEPTH} "
                    "deep; a robot file needs 5"
                )
            total += 1
            continue
        if isinstance(event, (ev.MappingEndEvent, ev.SequenceEndEvent)):
            anchor, size = stack.pop()
            if anchor is not None:
                sizes[anchor] = size
        elif isinstance(event, ev.ScalarEvent):
            size = 1
            total += 1
            if event.anchor is not None:
                sizes[event.anchor] = 1
        elif isinstance(event, ev.AliasEvent):
            size = sizes.get(event.anchor, 1)
            total += size
        else:
            continue
        if stack:
            stack[-1][1] += size
        if total > MAX_NODES:
            line = event.start_mark.line + 1
            raise FileFormatError(
                f"{source}, line {line}: more than {MAX_NODES:,} values (aliases counted each "
                "time they are used); a robot file has far fewer"
            )


def _number(x: Any, w: _Where, field: str, line: int | None, *, finite: bool = True) -> float:
    if isinstance(x, bool) or x is None:
        raise w.error(field, f"expected a number; got {brief(x)}", line)
    if isinstance(x, (int, float)):
        try:
            v = float(x)
        except OverflowError:
            raise w.error(field, f"{brief(x, 40)} is too large for a float64", line) from None
    elif isinstance(x, str):
        try:
            v = parse_number(x)
        except ValueError as e:
            raise w.error(field, str(e), line) from None
    else:
        raise w.error(field, f"expected a number; got {brief(x)}", line)
    if math.isnan(v) or (finite and not math.isfinite(v)):
        raise w.error(field, f"expected a finite number; got {v}", line)
    return v


def _numbers(
    x: Any, size: int, w: _Where, field: str, line: int | None, *, finite: bool = True
) -> list[float]:
    if not isinstance(x, (list, tuple)) or len(x) != size:
        raise w.error(field, f"expected a list of {size} numbers; got {brief(x)}", line)
    return [_number(v, w, field, line, finite=finite) for v in x]


def _transform(x: Any, w: _Where, field: str, deg: bool, line: int | None) -> np.ndarray:
    if isinstance(x, dict):
        unknown = sorted(str(k) for k in set(x) - {"xyz", "rpy"})
        if unknown:
            raise w.error(field, f"unknown key(s) {brief(unknown)}; expected xyz and/or rpy", line)
        xyz = _numbers(x.get("xyz", [0, 0, 0]), 3, w, field + ".xyz", line)
        rpy = _numbers(x.get("rpy", [0, 0, 0]), 3, w, field + ".rpy", line)
        if deg:
            rpy = [math.radians(v) for v in rpy]
        return transform_from_xyz_rpy(xyz, rpy)
    if isinstance(x, list) and len(x) == 4:
        return np.array([_numbers(r, 4, w, field, line) for r in x])
    raise w.error(
        field, f"expected a 4x4 matrix or {{xyz: [x, y, z], rpy: [r, p, y]}}; got {brief(x)}",
        line,
    )  # fmt: skip


def _name(x: Any, w: _Where, field: str, line: int | None) -> str:
    if not isinstance(x, str) or not x:
        raise w.error(field, f"expected a non-empty string; got {brief(x)}", line)
    if len(x) > MAX_NAME:
        raise w.error(
            field, f"a name of {len(x):,} characters; at most {MAX_NAME}: {brief(x, 40)}", line
        )
    return x


def _inertia(raw: Any, w: _Where, line: int | None) -> np.ndarray:
    if isinstance(raw, dict):
        values = {k: _number(v, w, f"inertia {k}", line) for k, v in raw.items()}
        try:
            return inertia_matrix(values, "inertia")
        except ModelError as e:
            raise w.error("inertia", str(e).removeprefix("inertia: "), line) from None
    if isinstance(raw, list) and len(raw) == 3 and all(isinstance(r, list) for r in raw):
        return np.array([_numbers(r, 3, w, "inertia", line) for r in raw])
    if isinstance(raw, list) and len(raw) == 3:
        return np.diag(_numbers(raw, 3, w, "inertia", line))
    raise w.error(
        "inertia",
        "expected a 3x3 matrix, 3 diagonal moments [Ixx, Iyy, Izz] or named entries "
        f"{{xx: .., yy: .., zz: .., xy: .., xz: .., yz: ..}}; got {brief(raw)}",
        line,
    )


def _link(i: int, raw: Any, w: _Where, deg: bool, top_line: int | None) -> Link:
    w.link = f"link {i}: "
    if not isinstance(raw, dict):
        raise w.error("", f"expected a mapping of link fields; got {brief(raw)}", top_line)
    line = getattr(raw, "line", top_line)
    name = _name(raw.get("name", f"link{i}"), w, "name", line)
    w.link = f"link {i} ({brief(name, 40)}): "
    unknown = sorted(str(k) for k in set(raw) - LINK_KEYS)
    if unknown:
        raise w.error(
            "", f"unknown field(s) {brief(unknown)}; expected some of {sorted(LINK_KEYS)}", line
        )
    if "joint" not in raw:
        raise w.error("joint", "missing; expected 'revolute' or 'prismatic'", line)
    joint = raw["joint"]
    if joint not in ("revolute", "prismatic"):
        raise w.error("joint", f"expected 'revolute' or 'prismatic'; got {brief(joint)}", line)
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
    if raw.get("tau_max") is not None:
        kw["tau_max"] = _number(raw["tau_max"], w, "tau_max", line)
    if raw.get("qd_max") is not None:
        kw["qd_max"] = rev_rad(_number(raw["qd_max"], w, "qd_max", line))
    if raw.get("qlim") is not None:
        lim = _numbers(raw["qlim"], 2, w, "qlim", line, finite=False)
        kw["qlim"] = tuple(rev_rad(v) for v in lim)
    if raw.get("mass") is not None:
        kw["mass"] = _number(raw["mass"], w, "mass", line)
    if "placement" in raw:
        kw["placement"] = _transform(raw["placement"], w, "placement", deg, line)
    if "axis" in raw:
        kw["axis"] = _numbers(raw["axis"], 3, w, "axis", line)
    if "com" in raw:
        kw["com"] = _numbers(raw["com"], 3, w, "com", line)
    if "inertia" in raw:
        kw["inertia"] = _inertia(raw["inertia"], w, line)
    try:
        link = Link(**kw)
        validate_link(
            link, f"{w.source}{', line ' + str(line) if line else ''}: link {i} ({brief(name, 40)})"
        )
    except ModelError as e:
        raise FileFormatError(str(e)) from None
    return link


def _from_mapping(data: Any, source: str, strict: bool) -> tuple[Robot, list[str]]:
    """The robot of a robot file's mapping, and notes on what the file left to defaults."""
    w = _Where(source)
    if not isinstance(data, dict):
        raise w.error("", f"expected a mapping at the top level; got {type(data).__name__}")
    line = getattr(data, "line", None)
    unknown = sorted(str(k) for k in set(data) - TOP_KEYS)
    if unknown:
        raise w.error(
            "", f"unknown key(s) {brief(unknown)}; expected some of {sorted(TOP_KEYS)}", line
        )
    notes: list[str] = []
    name = _name(data.get("name", Path(source).stem if source != "<string>" else "robot"),
                 w, "name", line)  # fmt: skip
    if "convention" not in data:
        conv = DEFAULT_CONVENTION
        notes.append("the file gives no convention: standard DH, the default")
    else:
        conv = data["convention"]
    if conv not in ("standard", "modified", "general"):
        raise w.error(
            "convention",
            f"expected 'standard' (DH: Spong, the notes; the default), 'modified' (DH: Craig) or "
            f"'general' (joint placements and axes); got {brief(conv)}",
            line,
        )
    strict_key = data.get("strict", False)
    if not isinstance(strict_key, bool):
        raise w.error("strict", f"expected true or false; got {brief(strict_key)}", line)
    angles = data.get("angles", "radians")
    if angles not in ("radians", "degrees"):
        raise w.error("angles", f"expected 'radians' or 'degrees'; got {brief(angles)}", line)
    deg = angles == "degrees"
    links = data.get("links")
    if not isinstance(links, list) or not links:
        raise w.error("links", f"expected a non-empty list of links; got {brief(links)}", line)
    if len(links) > MAX_LINKS:
        raise w.error("links", f"{len(links):,} links; a robot file holds at most {MAX_LINKS}",
                      line)  # fmt: skip
    kw: dict[str, Any] = {}
    if "gravity" in data:
        kw["gravity"] = _numbers(data["gravity"], 3, w, "gravity", line)
    for f in ("base", "tool"):
        if data.get(f) is not None:
            kw[f] = _transform(data[f], w, f, deg, line)
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise w.error("description", f"expected a string; got {brief(desc)}", line)
    src = data.get("sources", [])
    if isinstance(src, str):
        src = [src]
    if not isinstance(src, list) or not all(isinstance(s, str) for s in src):
        raise w.error("sources", f"expected a list of strings; got {brief(src)}", line)
    with implausible_inertia("error" if strict or strict_key else "warn"):
        parsed = [_link(i, raw, w, deg, line) for i, raw in enumerate(links, start=1)]
    w.link = ""
    try:
        with implausible_inertia("ignore"):  # each link was checked above, with its line
            robot = Robot.from_dh(
                parsed, convention=conv, name=name, description=desc, sources=src, **kw
            )
    except FileFormatError:
        raise
    except ModelError as e:
        raise FileFormatError(f"{source}: {e}") from None
    return robot, notes


def _shown(source: str) -> str:
    """A file's name for the start of a message: at most 200 characters."""
    return source if len(source) <= 200 else source[:97] + "..." + source[-100:]


def _parse(text: Any, source: str, strict: bool) -> tuple[Robot, list[str]]:
    source = _shown(source)  # every message starts with it
    if isinstance(text, (bytes, bytearray)):
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError as e:
            raise FileFormatError(
                f"{source}: not UTF-8 text (byte {e.start} is {bytes(text)[e.start]:#04x})"
            ) from None
    if not isinstance(text, str):
        raise InputError(f"loads: text must be the text of a robot file (str); got "
                         f"{type(text).__name__}")  # fmt: skip
    flag(strict, "strict")
    if len(text) > MAX_BYTES:
        raise FileFormatError(
            f"{source}: {len(text) / 2**20:.1f} MiB of text; robot files are at most "
            f"{MAX_BYTES // 2**20} MiB"
        )
    yaml, Loader, base = _yaml(source)
    try:
        _prescan(yaml, base, text, source)
        data = yaml.load(text, Loader=Loader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
        at = f", line {mark.line + 1}" if mark is not None else ""
        problem = " ".join(str(getattr(e, "problem", None) or e).split())
        problem = problem if len(problem) <= 200 else problem[:197] + "..."
        raise FileFormatError(f"{source}{at}: not valid YAML: {problem}") from None
    except RecursionError:
        raise FileFormatError(f"{source}: nested too deeply") from None
    except UnicodeEncodeError as e:  # a lone surrogate in a str: no YAML text
        raise FileFormatError(
            f"{source}: the text has a character that is not Unicode at position {e.start} "
            "(a lone surrogate)"
        ) from None
    return _from_mapping(data, source, bool(strict))


def loads(text: str, source: str = "<string>", *, strict: bool = False) -> Robot:
    """A robot from the text of a robot file (``str``, or UTF-8 ``bytes``); ``source``
    names it in messages. ``strict=True`` (or ``strict: true`` in the file) refuses an
    inertia tensor no real body has instead of warning about it."""
    source = source if isinstance(source, str) else brief(source)
    return _parse(text, source, strict)[0]


def _open(name_or_path: Any, tip: Any, base: Any) -> tuple[Path, str, bool]:
    """The file ``load`` reads: ``(path, source, is_urdf)``; RobotNotFoundError when it is
    neither a built-in robot's name nor a file."""
    from . import robots
    from .urdf import is_urdf

    if not isinstance(name_or_path, (str, os.PathLike)):
        raise InputError(
            f"load: give a built-in robot's name or a file's path (str or os.PathLike); got "
            f"{brief(name_or_path)}"
        )
    for what, v in (("tip", tip), ("base", base)):
        if v is not None and not isinstance(v, str):
            raise InputError(f"{what} must be a link name (a string) or None; got {brief(v)}")
    try:
        s = os.fspath(name_or_path)
        if isinstance(s, bytes):
            s = os.fsdecode(s)
        path = Path(s)
        exists, is_file, is_dir = path.exists(), path.is_file(), path.is_dir()
    except (OSError, ValueError, TypeError):  # an embedded NUL, a name too long ...
        exists = is_file = is_dir = False
        s = str(name_or_path)
        path = Path("")
    shown = brief(s, 200)
    if is_dir:
        raise RobotNotFoundError(
            f"{shown} is a directory, not a robot file (give the path of a .yaml or .urdf file "
            "in it)"
        )
    if exists and not is_file:
        raise RobotNotFoundError(f"{shown} is not a regular file (a device, a pipe, a socket?)")
    if is_file:
        return path, str(path), is_urdf(path)
    builtin = robots.path(s) if len(s) <= MAX_NAME else None
    if builtin is None:
        raise RobotNotFoundError(
            f"no built-in robot or file named {shown}; built-in robots: "
            + ", ".join(robots.names())
        )
    return builtin, f"built-in robot {builtin.stem!r} ({builtin.name})", False


def load(
    name_or_path: str | os.PathLike[str],
    *,
    tip: str | None = None,
    base: str | None = None,
    strict: bool = False,
) -> Robot:
    """A built-in robot by name (see :func:`armkit.robots.names`), a robot file (YAML) or a
    URDF file (``.urdf``, or any file that starts like XML) by path.

    Args:
        name_or_path: the name or the path.
        tip, base: URDF files only: the links the chain runs between (default: the root,
            and the only leaf; see :func:`armkit.urdf.read_urdf`).
        strict: refuse an inertia tensor no real body has (principal moments that break
            the triangle inequality) instead of loading it with a
            :class:`~armkit.PhysicallyImplausibleWarning`; a robot file can say
            ``strict: true`` itself.

    Raises:
        RobotNotFoundError: neither a built-in name nor an existing file (a directory, say);
            the message lists the built-in robots.
        FileFormatError: the file is malformed (names file, line, link and field), or
            larger than the limits in :mod:`armkit.files` (or :mod:`armkit.urdf`).
        ChainError: ``tip`` or ``base`` given for a robot that is not a URDF file, or
            not naming a chain of the URDF tree.
    """
    return read_file(name_or_path, tip=tip, base=base, strict=strict)[0]


def read_file(
    name_or_path: str | os.PathLike[str],
    *,
    tip: str | None = None,
    base: str | None = None,
    strict: bool = False,
) -> tuple[Robot, list[str]]:
    """:func:`load`, and notes on what the robot file left to defaults (a line each, for
    ``armkit info``): the robot and ``["the file gives no convention: standard DH, the
    default"]``, say."""
    flag(strict, "strict")
    path, source, urdf = _open(name_or_path, tip, base)
    if urdf:
        from .urdf import load_urdf

        return load_urdf(path, tip=tip, base=base, strict=bool(strict)), []
    if tip is not None or base is not None:
        raise ChainError(
            f"{_shown(source)}: tip= and base= choose a chain in a URDF file; this is not "
            "one (a URDF file's name ends in .urdf)"
        )
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise FileFormatError(
                f"{_shown(source)}: {size / 2**20:.1f} MiB; robot files are at most "
                f"{MAX_BYTES // 2**20} MiB"
            )
        with path.open("rb") as f:
            data = f.read(MAX_BYTES + 1)  # the file may have grown since stat
    except OSError as e:
        raise FileFormatError(
            f"{_shown(source)}: cannot read the file: {e.strerror or type(e).__name__}"
        ) from None
    return _parse(data, source, bool(strict))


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

    if not isinstance(robot, Robot):
        raise InputError(f"dumps needs an armkit.Robot; got {type(robot).__name__}")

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
    if not isinstance(robot, Robot):
        raise InputError(f"save needs an armkit.Robot; got {type(robot).__name__}")
    if not isinstance(path, (str, os.PathLike)):
        raise InputError(f"save: path must be a str or os.PathLike; got {brief(path)}")
    p = Path(os.fsdecode(os.fspath(path)))
    if p.suffix.lower() == ".urdf":
        from .urdf import dumps_urdf

        text = dumps_urdf(robot)
    else:
        text = dumps(robot)
    try:
        p.write_text(text, encoding="utf-8")
    except (OSError, ValueError) as e:  # a missing folder, no permission, a NUL in the name
        why = getattr(e, "strerror", None) or str(e)
        raise InputError(f"save: cannot write {brief(str(p), 200)}: {why}") from e
    return p
