"""Compiles the modules of the tick loop with Cython. Their Python source is compiled as it is (annotations
not used as C types): the same Python objects and the same float arithmetic, so every run is bit-identical
to the plain-Python one; what goes is the interpreter's dispatch between the calls. Where a kernel declares
C doubles (``cython.locals``: the plant's RK4 and tyre forces), its arithmetic runs on them in the same
order (no FMA: x86-64's baseline has none, and ``-ffp-contract=off`` keeps it so), again bit-identical.
Optional: where no C compiler is at hand, or with COSIM_PURE=1 set at install, cosim installs and runs as
plain Python."""

import os
import tomllib
from pathlib import Path

from setuptools import Extension, setup

# the modules a tick runs through: pyproject.toml's [tool.cosim] compiled
TICK_MODULES = tomllib.loads((Path(__file__).parent / "pyproject.toml").read_text())["tool"]["cosim"]["compiled"]


def extensions() -> list[Extension]:
    if os.environ.get("COSIM_PURE"):
        return []
    from Cython.Build import cythonize

    flags = ["-ffp-contract=off"]  # a*b+c stays two roundings, as in Python
    modules = [
        Extension(f"cosim.{m}", [f"cosim/{m}.py"], optional=True, extra_compile_args=flags) for m in TICK_MODULES
    ]
    return cythonize(
        modules,
        language_level=3,
        quiet=True,
        compiler_directives={"annotation_typing": False, "binding": True},
    )


setup(ext_modules=extensions(), options={"build_ext": {"parallel": os.cpu_count() or 1}})
