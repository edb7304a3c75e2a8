"""The compiled build (setup.py): which modules run compiled, and a stale compiled module is refused."""

from __future__ import annotations

import dataclasses
import importlib
import importlib.machinery
import importlib.util
import os
import subprocess
import sys
import tomllib

from conftest import ROOT
from hypothesis import given, settings
from hypothesis import strategies as st

import cosim
from cosim import tyres, vehicle
from cosim.config import VehicleParams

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


def _plain(name: str):
    """cosim/<name>.py run as plain Python under another name, whether or not cosim.<name> is compiled."""
    spec = importlib.util.spec_from_file_location(f"_plain_{name}", ROOT / "cosim" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


PLAIN_TYRES, PLAIN_VEHICLE = _plain("tyres"), _plain("vehicle")
P = VehicleParams()
FINITE = dict(allow_nan=False, allow_infinity=False)


@settings(derandomize=True, database=None, deadline=None, max_examples=300)
@given(
    tyre=st.sampled_from(["fiala", "linear"]),
    state=st.tuples(
        st.floats(-0.3, 0.3, **FINITE), st.floats(-1.5, 1.5, **FINITE), st.floats(-1e3, 1e3, **FINITE),
        st.floats(-1e3, 1e3, **FINITE), st.floats(-7.0, 7.0, **FINITE),
    ),
    v=st.floats(0.05, 40.0, **FINITE),
    steer=st.floats(-0.6, 0.6, **FINITE),
    accel=st.floats(-9.0, 4.0, **FINITE),
)  # fmt: skip
def test_the_compiled_plant_steps_as_its_python_source_to_the_last_bit(tyre, state, v, steer, accel):
    """The plant's kernels run on C doubles where compiled (cython.locals): the same operations in the
    same order, so the same floats as the module run as plain Python (friction 0.3: the Fiala curve's
    sliding branch is reached too)."""
    p = dataclasses.replace(P, tyre=tyre)
    plants = []
    for tyres_mod, vehicle_mod in ((tyres, vehicle), (PLAIN_TYRES, PLAIN_VEHICLE)):
        t = tyres_mod.Tyres(p, 0.3)
        plants.append((vehicle_mod.VariableSpeed(p, 1.0, t), vehicle_mod.ConstantSpeed(p, v, t), vehicle_mod.State))
    (var_c, const_c, state_c), (var_p, const_p, state_p) = plants
    for compiled, plain in ((var_c, var_p), (const_c, const_p)):
        a = compiled.step(state_c(*state), v, steer, accel, 0.01)
        b = plain.step(state_p(*state), v, steer, accel, 0.01)
        assert (tuple(a.state), a.speed_mps, a.kinematic) == (tuple(b.state), b.speed_mps, b.kinematic)
