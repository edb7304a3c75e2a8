"""What produced a run: written into every run folder as ``provenance.json``, beside ``scenario.toml``
(the scenario file exactly as it was read).

Holds the cosim version and, when cosim runs from a git checkout, its commit (with ``-dirty`` when the
checkout has uncommitted changes); the SUMO, PIQP, numpy, shapely and Python versions; the scenario
file; the network and the SHA-256 of its built net file; the controller; the meetings ``meet`` resolved
(where each such actor and the ego start); when the run ended (UTC).
"""

from __future__ import annotations

import dataclasses
import datetime
import functools
import importlib.metadata
import platform
import subprocess
from pathlib import Path

import cosim
from cosim.scene import Scene

PACKAGES = ("eclipse-sumo", "libsumo", "sumolib", "piqp", "numpy", "shapely", "pandas")
FILES = ("provenance.json", "scenario.toml")  # what a run folder holds of its provenance


@functools.cache
def git_commit() -> str:
    """The commit of the checkout cosim runs from (``-dirty`` with uncommitted changes), or "" outside git."""
    here = Path(cosim.__file__).resolve().parent

    def git(*args: str) -> str:
        out = subprocess.run(["git", "-C", str(here), *args], capture_output=True, text=True, timeout=10)
        return out.stdout.strip() if out.returncode == 0 else ""

    try:
        commit = git("rev-parse", "HEAD")
        if commit and git("status", "--porcelain", "--untracked-files=no", "--", "."):
            commit += "-dirty"
        return commit
    except (OSError, subprocess.SubprocessError):
        return ""


@functools.cache
def versions() -> dict[str, str]:
    """Installed versions of cosim's main dependencies, and Python's."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = ""
    return out


def record(scene: Scene, controller: str, sumo_version: str) -> dict:
    """The provenance of one run of ``scene`` with ``controller``; ``sumo_version`` as SUMO reports it."""
    sc = scene.scenario
    return {
        "cosim": cosim.__version__,
        "cosim_commit": git_commit(),
        "sumo": sumo_version,
        "versions": versions(),
        "scenario": sc.name,
        "scenario_file": str(sc.path),
        "controller": controller,
        # the placements meet resolved (cosim.meet.Meeting), per actor
        "meetings": {a.id: dataclasses.asdict(a.meeting) for a in sc.actors if a.meeting is not None},
        "network": sc.network.name,
        "net_file": str(sc.network.net_file),
        "net_sha256": scene.network.sha256,
        "finished_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
