"""numba's cache of armkit's kernels (armkit._kernels.compile): keyed on every kernel source,
so a change to one module is never answered by another module's old machine code; nothing
written or deleted at import."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import armkit

SRC = Path(armkit.__file__).parent

CALL = """
import armkit
from armkit._kernels import chain
r = armkit.load("puma560")
assert chain.dynamic_joints(r.packed) == 6
s = chain.dynamic_joints.stats
print(sum(s.cache_hits.values()), sum(s.cache_misses.values()))
"""


def _files(root: Path) -> dict[str, float]:
    return {str(p.relative_to(root)): p.stat().st_mtime for p in root.rglob("*") if p.is_file()}


def test_a_change_to_any_kernel_source_makes_every_cached_kernel_stale(tmp_path):
    """A copy of the package: a kernel compiled and cached is loaded from the cache by the
    next process; after a change to another kernel module (spatial.py, which chain.py's
    kernels inline) it is compiled again, though its own file did not change. Importing the
    kernels writes and deletes nothing in the package."""
    pkg = tmp_path / "armkit"
    shutil.copytree(SRC, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    env.update(PYTHONPATH=str(tmp_path), ARMKIT_QUIET="1")

    def run(code: str) -> list[int]:
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, check=True, timeout=600)  # fmt: skip
        return [int(x) for x in out.stdout.split()]

    before = _files(pkg)
    run("import armkit._kernels.chain")
    assert _files(pkg) == before  # nothing written or deleted at import
    assert run(CALL) == [0, 1]  # compiled, and cached
    assert run(CALL) == [1, 0]  # loaded from the cache
    spatial = pkg / "_kernels" / "spatial.py"
    spatial.write_text(spatial.read_text() + "\n# a change\n")
    assert run(CALL) == [0, 1]  # stale: compiled again
    assert run(CALL) == [1, 0]
