"""cosim: SUMO co-simulation of a HOCLF-HOCBF-QP ego vehicle for bicyclist-safety research."""

import hashlib
import importlib.machinery
import sys
from pathlib import Path

__version__ = "0.1.0"

_PACKAGE = Path(__file__).resolve().parent


def _extension_stem(name: str) -> str | None:
    """``vehicle`` for ``vehicle.cpython-311-x86_64-linux-gnu.so`` (the most specific suffix first), else None."""
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return None


def stale_compiled(package: Path = _PACKAGE) -> list[str]:
    """The compiled modules of ``package`` that do not run the source beside them: the source (``.py``, or
    ``.pyx`` for a module written in Cython) is gone, or its SHA-256 is not the one setup.py wrote next to the
    module when it compiled it (``<module>.sha256``; none: not compiled by this setup.py). Python imports an
    extension before the ``.py`` of the same name."""
    out = []
    for f in package.iterdir():
        stem = _extension_stem(f.name)
        if stem is None:
            continue
        py, record = package / f"{stem}.py", Path(f"{f}.sha256")
        if not py.exists():
            py = package / f"{stem}.pyx"
        if not (py.exists() and record.exists()):
            out.append(stem)
        elif record.read_text().strip() != hashlib.sha256(py.read_bytes()).hexdigest():
            out.append(stem)
    return sorted(out)


def compiled_modules() -> list[str]:
    """The cosim modules imported so far that run compiled (setup.py), by name: ``cosim bench`` reports them
    with its timings."""
    extension = importlib.machinery.ExtensionFileLoader
    return sorted(
        name.split(".", 1)[1]
        for name, mod in list(sys.modules.items())
        if name.startswith("cosim.") and isinstance(getattr(mod, "__loader__", None), extension)
    )


# a source checkout (an editable install): its compiled modules must be of the source next to them
if (_PACKAGE.parent / "setup.py").exists() and (_stale := stale_compiled()):
    raise ImportError(
        f"{_PACKAGE}: the compiled {', '.join(_stale)} not of the .py beside it (changed or removed since); "
        "run `pip install -e .` again to compile, or delete cosim/*.so to run plain Python"
    )
