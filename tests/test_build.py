"""The compiled build (setup.py): which modules run compiled, and a stale compiled module is refused."""

from __future__ import annotations

import importlib
import importlib.machinery
import os
import subprocess
import sys
import tomllib

from conftest import ROOT

import cosim

SUFFIX = importlib.machinery.EXTENSION_SUFFIXES[0]
LISTED = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["cosim"]["compiled"]


def test_the_listed_modules_exist_and_those_built_are_the_ones_imported():
    package = ROOT / "cosim"
    assert LISTED and all((package / f"{m}.py").exists() for m in LISTED)
    for m in LISTED:
        importlib.import_module(f"cosim.{m}")
    built = {m for m in LISTED if (package / f"{m}{SUFFIX}").exists()}
    assert set(cosim.compiled_modules()) == built  # an extension next to the source is what runs


def test_stale_compiled_names_the_modules_older_than_their_source(tmp_path):
    for name, so_age_s in (("fresh", 0.0), ("edited", 100.0)):
        py, so = tmp_path / f"{name}.py", tmp_path / f"{name}{SUFFIX}"
        py.write_text("x = 1\n")
        so.write_bytes(b"")
        now = py.stat().st_mtime
        os.utime(so, (now - so_age_s, now - so_age_s))
    (tmp_path / "plain.py").write_text("x = 1\n")  # no extension: nothing to be stale
    assert cosim.stale_compiled(tmp_path) == ["edited"]


def test_a_checkout_with_a_stale_compiled_module_does_not_import(tmp_path):
    pkg = tmp_path / "cosim"
    pkg.mkdir()
    (tmp_path / "setup.py").write_text("")
    (pkg / "__init__.py").write_text((ROOT / "cosim" / "__init__.py").read_text())
    (pkg / f"vehicle{SUFFIX}").write_bytes(b"")
    (pkg / "vehicle.py").write_text("x = 1\n")
    t = (pkg / "vehicle.py").stat().st_mtime - 10.0
    os.utime(pkg / f"vehicle{SUFFIX}", (t, t))
    run = subprocess.run([sys.executable, "-c", "import cosim"], cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode != 0
    assert "vehicle.py changed since it was compiled" in run.stderr
    assert "pip install -e ." in run.stderr.splitlines()[-1]
