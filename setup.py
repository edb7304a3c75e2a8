"""Compiles the modules of the tick loop with Cython. Their Python source is compiled as it is (annotations
not used as C types): the same Python objects and the same float arithmetic, so every run is bit-identical
to the plain-Python one; what goes is the interpreter's dispatch between the calls. Where a kernel declares
C doubles (``cython.locals``: the plant's RK4 and tyre forces, the barrier terms of ``cosim.barriers``,
the reference path's projection),
its arithmetic runs on them in the same order (no FMA: x86-64's baseline has none, and
``-ffp-contract=off`` keeps it so), again bit-identical. Their ``cos``, ``sin``, ``tan``, ``atan``,
``atan2``, ``sqrt``, ``copysign`` and ``isfinite`` come from ``cython.cimports.libc.math``: compiled, a C call
to libm, the same function Python's ``math`` module calls (the same floats; ``-fno-builtin-sin`` and
``-fno-builtin-cos`` keep the compiler from merging a sine and a cosine into one ``sincos``); plain Python
imports ``math``'s. One difference: where ``math`` raises ``ValueError`` (the cosine of an infinity, the
square root of a negative number), C gives NaN, which the controller's data check then catches.

Beside each compiled module in the source tree goes ``<module file>.sha256``, the SHA-256 of the source it
was compiled from (``cosim.stale_compiled`` compares it with the ``.py``). Optional: where no C compiler is
at hand, or with COSIM_PURE=1 set at install (which also removes an earlier build's compiled modules),
cosim installs and runs as plain Python. What a build in place (the editable install) did goes into
``cosim/build-record.json`` (:data:`BUILD_RECORD`): each module built or the error its compile raised,
and whether a compiler of each language they use (C, C++) compiles a file with Python's headers at all,
so that the test suite can tell a machine without one (plain Python, as intended) from a compile that
failed where one works (``tests/test_build.py`` fails on that).

``cosim/tuples_c.pyx`` (C) makes the tick's NamedTuples as tuple's constructor makes them (:mod:`cosim.tuples`).
``cosim/libsumo_cpp.pyx`` (C++) calls the libsumo functions of a tick directly; it needs SUMO's headers,
from the eclipse-sumo package (a build requirement, pyproject.toml). Without it, or where it does not
build, the SUMO bridge calls libsumo's Python module."""

import hashlib
import importlib.machinery
import json
import os
import tempfile
import tomllib
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent
# the modules a tick runs through: pyproject.toml's [tool.cosim] compiled
TICK_MODULES = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["cosim"]["compiled"]
BUILD_RECORD = "cosim/build-record.json"  # under ROOT: what the last build in place did (write_build_record)


def module_source(base: Path) -> Path:
    """A compiled module's source: ``<base>.py``, or ``<base>.pyx`` (Cython only)."""
    py = base.with_suffix(".py")
    return py if py.exists() else base.with_suffix(".pyx")


def source_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# what a compiler of each language the modules use must compile for them to build (Python's headers)
PROBES = {
    "c": ("probe.c", "#include <Python.h>\nint cosim_build_probe;\n"),
    "c++": ("probe.cpp", "#include <Python.h>\n#include <string>\nstd::string cosim_build_probe;\n"),
}


def write_build_record(pure: bool, compilers: dict[str, bool], modules: dict[str, dict[str, str]]) -> None:
    """:data:`BUILD_RECORD`. ``compilers``: per language the modules use (``c``, ``c++``), whether a file
    with Python's headers compiles (:data:`PROBES`; empty when nothing was tried). ``modules``: per
    extension tried, its ``language`` and ``outcome``, ``"built"`` or the error its compile raised."""
    record = {"pure": pure, "compilers": compilers, "modules": dict(sorted(modules.items()))}
    (ROOT / BUILD_RECORD).write_text(json.dumps(record, indent=1) + "\n")


class BuildExt(build_ext):
    """build_ext that writes the source's SHA-256 beside each module it built (not where a build failed), in
    the source tree: where an editable install puts the module (a wheel's modules are not checked); and,
    after a build in place (editable install, ``--inplace``), :data:`BUILD_RECORD`."""

    def initialize_options(self) -> None:
        super().initialize_options()
        self._outcomes: dict[str, dict[str, str]] = {}

    def run(self) -> None:
        in_place = self.inplace  # setuptools' run builds into build/ with inplace off, then copies in place
        try:
            super().run()
        finally:  # also after an error that stops the build: the record says what was built before it
            if in_place:
                write_build_record(pure=False, compilers=self._probe_compilers(), modules=self._outcomes)

    def build_extension(self, ext: Extension) -> None:
        language = ext.language or "c"
        try:
            super().build_extension(ext)
        except Exception as e:  # optional: setuptools warns and goes on; the record keeps it
            self._outcomes[ext.name] = {"language": language, "outcome": f"{type(e).__name__}: {e}".splitlines()[0]}
            raise
        self._outcomes[ext.name] = {"language": language, "outcome": "built"}
        source = module_source(ROOT / ext.name.replace(".", "/"))
        record = source.with_name(Path(self.get_ext_fullpath(ext.name)).name + ".sha256")
        record.write_text(source_sha256(source) + "\n")

    def _probe_compilers(self) -> dict[str, bool]:
        """Per language of the modules tried, whether :data:`PROBES`' file compiles with the build's
        compiler and include paths: where it does not, that language's failures are a missing compiler."""
        languages = sorted({m["language"] for m in self._outcomes.values()})
        return {language: self._compiles(*PROBES[language]) for language in languages if language in PROBES}

    def _compiles(self, name: str, text: str) -> bool:
        with tempfile.TemporaryDirectory() as tmp:
            src = Path(tmp) / name
            src.write_text(text)
            try:
                self.compiler.compile([str(src)], output_dir=tmp, include_dirs=self.include_dirs)
            except Exception:
                return False
        return True


def remove_compiled() -> None:
    """COSIM_PURE: no compiled module of an earlier build is left to shadow the source."""
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        for f in (ROOT / "cosim").glob(f"*{suffix}"):
            f.unlink()
            Path(f"{f}.sha256").unlink(missing_ok=True)


def extensions() -> list[Extension]:
    if os.environ.get("COSIM_PURE"):
        remove_compiled()
        write_build_record(pure=True, compilers={}, modules={})
        return []
    from Cython.Build import cythonize

    # a*b+c stays two roundings, as in Python; sin and cos each as Python's math calls them
    flags = ["-ffp-contract=off", "-fno-builtin-sin", "-fno-builtin-cos"]
    modules = [Extension(f"cosim.{m}", [f"cosim/{m}.py"], extra_compile_args=flags) for m in TICK_MODULES]
    if TICK_MODULES:  # what they make their NamedTuples with
        modules.append(Extension("cosim.tuples_c", ["cosim/tuples_c.pyx"], extra_compile_args=flags))
    sumo_headers = sumo_include()
    if sumo_headers is not None:
        modules.append(Extension("cosim.libsumo_cpp", ["cosim/libsumo_cpp.pyx"], include_dirs=[sumo_headers],
                                 language="c++", extra_compile_args=flags))  # fmt: skip
    compiled = cythonize(
        modules,
        language_level=3,
        quiet=True,
        compiler_directives={"annotation_typing": False, "binding": True},
    )
    for ext in compiled:  # cythonize returns new Extensions, without the flag: a failed compile is not an error
        ext.optional = True
    return compiled


def sumo_include() -> str | None:
    """SUMO's C++ headers (``sumo/include``, with ``libsumo/TraCIDefs.h``), or None where none is installed."""
    try:
        import sumo
    except ImportError:
        return None
    include = Path(sumo.__file__).parent / "include"
    return str(include) if (include / "libsumo" / "TraCIDefs.h").exists() else None


if __name__ == "__main__":  # setuptools runs it so; tests import extensions()
    setup(
        ext_modules=extensions(),
        cmdclass={"build_ext": BuildExt},
        options={"build_ext": {"parallel": os.cpu_count() or 1}},
    )
