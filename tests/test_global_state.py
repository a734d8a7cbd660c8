"""No state outlives a call unless the caller asked for it: ``armkit warm`` leaves the
environment as it found it, compiled LLVM code lives as long as the function that runs it,
and a word about compiling is silenced only within ``quiet()`` (or by ARMKIT_QUIET)."""

from __future__ import annotations

import gc
import os
import weakref

import numpy as np
import sympy as sp

from armkit import _dispatch, _warm


def test_warm_in_this_process_leaves_the_environment_as_it_was(monkeypatch):
    monkeypatch.delenv("ARMKIT_QUIET", raising=False)
    before = dict(os.environ)
    _warm._run(("velocity",))  # (what `armkit warm -j 1` runs in the calling process)
    assert dict(os.environ) == before


def test_quiet_holds_within_its_block_only(monkeypatch, capsys):
    monkeypatch.delenv("ARMKIT_QUIET", raising=False)
    monkeypatch.setattr(_dispatch, "ANNOUNCE_AFTER", 0.0)

    def compile_for_a_moment(what):
        with _dispatch.announce(what):
            import time

            time.sleep(0.05)

    with _dispatch.quiet():
        compile_for_a_moment("a kernel in the block")
    assert capsys.readouterr().err == ""
    compile_for_a_moment("a kernel after it")
    assert "compiling a kernel after it" in capsys.readouterr().err


def test_compiled_llvm_code_goes_with_its_function():
    """``lambdify``'s LLVM backend: the engine holding the machine code is kept by the
    function that calls it, not by a list for the life of the process."""
    from armkit.symbolic import lambdify

    x = sp.Symbol("x")
    engines = []
    for k in range(3):
        f = lambdify(sp.sin(x) * (k + 2), [x], backend="llvm")
        assert np.isclose(f(0.5), np.sin(0.5) * (k + 2))
        engines.append(weakref.ref(f.kernel.engine))
        del f
    gc.collect()
    assert all(e() is None for e in engines)
