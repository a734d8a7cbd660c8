"""The layers of docs/dev/design.md, checked on the source: model -> kernels -> API -> CLI, no
private name imported from a sibling module, the names at the kernel boundary defined once
and no result column read by its number, and ``import armkit`` light."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import armkit

SRC = Path(armkit.__file__).parent
MODULES = sorted(p for p in SRC.rglob("*.py"))


def module_name(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports(path: Path) -> list[tuple[str, list[str]]]:
    """``(absolute module, names)`` of every ``from ... import`` in the file."""
    tree = ast.parse(path.read_text())
    here = module_name(path).split(".")
    if path.name != "__init__.py":
        here = here[:-1]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = here[: len(here) - (node.level - 1)] if node.level else []
            mod = ".".join([*base, node.module] if node.module else base)
            out.append((mod, [a.name for a in node.names]))
    return out


def test_no_private_name_crosses_a_module_boundary():
    bad = []
    for path in MODULES:
        for mod, names in imports(path):
            if not mod.startswith("armkit"):
                continue
            for name in names:
                submodule = (SRC.parent / mod.replace(".", "/") / name).with_suffix(".py")
                if name.startswith("_") and not name.startswith("__") and not submodule.exists():
                    bad.append(f"{module_name(path)} imports {name} from {mod}")
    assert not bad, "\n".join(bad)


#: What a kernel module may import besides the kernels: the packed layout, the names at the
#: boundary and the shared numerics (none of them imports numba or an API module).
BELOW_THE_KERNELS = {"armkit._packed", "armkit._boundary", "armkit._linalg", "armkit._simlayout"}


def test_the_layers_point_one_way():
    """Kernels import only kernels and the modules below them (the packed layouts, the
    robot's and the simulation's); nothing below the CLI imports the CLI; the model imports
    no API module."""
    api = {"kinematics", "dynamics", "statics", "velocity", "singularity", "ik", "motion"}
    bad = []
    for path in MODULES:
        me = module_name(path)
        for mod, _ in imports(path):
            if not mod.startswith("armkit"):
                continue
            parts = mod.split(".")
            if me.startswith("armkit._kernels") and not (
                mod.startswith("armkit._kernels") or mod in BELOW_THE_KERNELS
            ):
                bad.append(f"kernel module {me} imports {mod}")
            if not me.startswith("armkit.cli") and mod.startswith("armkit.cli"):
                bad.append(f"{me} imports the CLI ({mod})")
            if me in ("armkit.model", "armkit._packed") and len(parts) > 1 and parts[1] in api:
                bad.append(f"{me} imports the API module {mod}")
    assert not bad, "\n".join(bad)


def test_layout_constants_are_defined_once():
    """The packed layout's names (armkit._packed) and the boundary's (armkit._boundary:
    statuses, codes, result columns) are assigned nowhere else."""
    from armkit import _boundary, _packed

    names = {n for m in (_packed, _boundary) for n in dir(m) if n.isupper()}
    bad = []
    for path in MODULES:
        if path.name in ("_packed.py", "_boundary.py"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Assign):
                for t in node.targets:  # a name, or names unpacked (not an index: info[V_RANK])
                    for e in t.elts if isinstance(t, ast.Tuple) else [t]:
                        if isinstance(e, ast.Name) and e.id in names:
                            bad.append(f"{module_name(path)} assigns {e.id}")
    assert not bad, "\n".join(bad)


def _column_number(index: ast.expr) -> bool:
    """An index whose last part is a whole number: ``info[3]``, ``info[..., 3]``,
    ``info[b, 2]``, ``info[3:4]``."""
    last = index.elts[-1] if isinstance(index, ast.Tuple) else index
    if isinstance(last, ast.Slice):
        last = last.lower
    return isinstance(last, ast.Constant) and isinstance(last.value, int)


def test_no_result_column_is_read_or_written_by_its_number():
    """A kernel's ``info`` rows (velocity solving, inverse kinematics) are indexed by the
    names of armkit._boundary, in the kernels and in the API alike: ``info[..., V_RANK]``,
    never ``info[..., 3]``."""
    bad = []
    for path in MODULES:
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Subscript)
                and isinstance(node.value, ast.Name)
                and node.value.id == "info"
                and _column_number(node.slice)
            ):
                bad.append(f"{module_name(path)}:{node.lineno}: {ast.unparse(node)}")
    assert not bad, "\n".join(bad)


def test_import_armkit_is_light():
    code = (
        "import sys, armkit; heavy = [m for m in ('numba', 'scipy', 'matplotlib', 'sympy', "
        "'yaml', 'tqdm') if m in sys.modules]; print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"import armkit loaded {out.stdout.strip()}"
