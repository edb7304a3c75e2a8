"""cosim: SUMO co-simulation of a HOCLF-HOCBF-QP ego vehicle for bicyclist-safety research."""

import importlib.machinery
import sys
from pathlib import Path

__version__ = "0.1.0"

_PACKAGE = Path(__file__).resolve().parent


def stale_compiled(package: Path = _PACKAGE) -> list[str]:
    """The modules of a source checkout whose ``.py`` changed after ``setup.py`` compiled them (their
    extension module, which Python imports first, runs the old code)."""
    out = []
    for so in package.glob("*" + importlib.machinery.EXTENSION_SUFFIXES[0]):
        py = so.with_name(so.name.split(".", 1)[0] + ".py")
        if py.exists() and py.stat().st_mtime > so.stat().st_mtime:
            out.append(py.stem)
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
        f"{_PACKAGE}: {', '.join(f'{m}.py' for m in _stale)} changed since it was compiled; "
        "run `pip install -e .` again to compile it, or delete cosim/*.so to run plain Python"
    )
