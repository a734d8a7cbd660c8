"""The compiled kernels (numba), imported only when a function first needs them.

numba caches each compiled kernel next to its source (``__pycache__``) and checks only the
file of the function itself: a kernel that calls into another module would keep its old
code after that module changed. So the cache is keyed here on all the kernel sources: when
their fingerprint differs from the one the cache was made with, the cache is cleared first.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_HERE = Path(__file__).parent
_SOURCES = sorted(_HERE.glob("*.py")) + [_HERE.parent / "_packed.py"]


def _fingerprint() -> str:
    h = hashlib.sha256()
    for path in _SOURCES:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _refresh_cache() -> None:
    cache = _HERE / "__pycache__"
    stamp = cache / "armkit-kernels.fingerprint"
    try:
        now = _fingerprint()
        if stamp.is_file() and stamp.read_text() == now:
            return
        for old in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            old.unlink()
        cache.mkdir(exist_ok=True)
        stamp.write_text(now)
    except OSError:  # a read-only install: numba then caches elsewhere, per user
        return


_refresh_cache()
