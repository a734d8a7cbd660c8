"""The one compiled C extension of armkit, ``armkit._fastcall`` (everything else is in
pyproject.toml): it calls a numba-compiled kernel on float64 arrays in one step, without
numba's dispatcher (docs/benchmarks.md, "Where the time goes"). It is optional: without a
C compiler armkit installs without it and its single calls take numba's dispatcher."""

import numpy
from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "armkit._fastcall",
            ["src/armkit/_fastcall.c"],
            include_dirs=[numpy.get_include()],
            extra_compile_args=["-O2"],
            optional=True,
        )
    ]
)
