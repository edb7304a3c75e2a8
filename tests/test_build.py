"""The compiled build (setup.py): which modules run compiled, and a stale compiled module is refused."""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import importlib.machinery
import importlib.util
import json
import math
import os
import struct
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from hypothesis import example, given, settings
from hypothesis import strategies as st

import cosim
from cosim import barriers, controller, frames, qp, reference, sumo_bridge, tuples, tyres, vehicle
from cosim.config import Gains, Limits, VehicleParams
from cosim.reference import Projection

SUFFIX = importlib.machinery.EXTENSION_SUFFIXES[0]
LISTED = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["cosim"]["compiled"]
CYTHON_ONLY = ["libsumo_cpp", "tuples_c"]  # written in Cython (.pyx): compiled where it builds, else absent


def built_modules() -> set[str]:
    """The modules that have an extension module in the package."""
    return {stem for f in Path(cosim.__file__).parent.iterdir() if (stem := cosim._extension_stem(f.name))}


def test_the_listed_modules_exist_and_those_built_are_the_ones_imported():
    assert LISTED and all((ROOT / "cosim" / f"{m}.py").exists() for m in LISTED)
    assert all((ROOT / "cosim" / f"{m}.pyx").exists() for m in CYTHON_ONLY)
    for m in LISTED:
        importlib.import_module(f"cosim.{m}")  # sumo_bridge imports libsumo_cpp where it is built
    assert built_modules() <= {*LISTED, *CYTHON_ONLY}
    assert set(cosim.compiled_modules()) == built_modules()  # an extension next to the source is what runs


def test_where_the_compiler_works_the_install_built_every_module_it_tried_and_those_are_imported():
    """setup.py's record of the last build in place (cosim/build-record.json): a module that failed to compile
    while a compiler of its language works is a broken build, not plain Python by choice; with COSIM_PURE
    nothing is built."""
    path = ROOT / "cosim" / "build-record.json"
    assert path.exists(), f"no {path}: reinstall cosim (pip install -e .) so that setup.py records its build"
    record = json.loads(path.read_text())
    if record["pure"]:
        assert built_modules() == set()
        return
    assert "compilers" in record, f"{path} is of an older setup.py: pip install -e . again"
    modules, compilers = record["modules"], record["compilers"]
    failed = {
        name: m["outcome"]
        for name, m in modules.items()
        if m["outcome"] != "built" and compilers.get(m["language"], False)
    }
    assert not failed, f"modules that failed to compile with a working compiler (pip install -e . again): {failed}"
    if compilers.get("c"):
        assert set(LISTED) <= {name.removeprefix("cosim.") for name in modules}  # every tick module was tried
    built = {name.removeprefix("cosim.") for name, m in modules.items() if m["outcome"] == "built"}
    assert built_modules() == built, "the compiled modules are not those of the last build: pip install -e . again"


def test_a_compiled_cython_module_is_stale_when_its_pyx_changed(tmp_path):
    so = tmp_path / f"fast{SUFFIX}"
    so.write_bytes(b"")
    (tmp_path / "fast.pyx").write_text("x = 2\n")
    Path(f"{so}.sha256").write_text(hashlib.sha256(b"x = 1\n").hexdigest() + "\n")
    assert cosim.stale_compiled(tmp_path) == ["fast"]
    Path(f"{so}.sha256").write_text(hashlib.sha256(b"x = 2\n").hexdigest() + "\n")
    assert cosim.stale_compiled(tmp_path) == []


def _module(folder: Path, stem: str, source: str | None, recorded: str | None, suffix: str = SUFFIX) -> None:
    """A made-up compiled module ``stem`` in ``folder``: its ``.py`` (None: none), and the source
    setup.py recorded for it (None: no record)."""
    so = folder / f"{stem}{suffix}"
    so.write_bytes(b"")
    if source is not None:
        (folder / f"{stem}.py").write_text(source)
    if recorded is not None:
        Path(f"{so}.sha256").write_text(hashlib.sha256(recorded.encode()).hexdigest() + "\n")


def test_stale_compiled_names_the_modules_not_compiled_from_the_source_beside_them(tmp_path):
    _module(tmp_path, "fresh", "x = 1\n", "x = 1\n")
    _module(tmp_path, "edited", "x = 2\n", "x = 1\n")
    _module(tmp_path, "unrecorded", "x = 1\n", None)  # not compiled by setup.py
    _module(tmp_path, "orphan", None, "x = 1\n")  # its .py removed: the extension would still import
    _module(tmp_path, "stable", "x = 2\n", "x = 1\n", suffix=".abi3.so")  # any suffix Python imports
    (tmp_path / "plain.py").write_text("x = 1\n")  # no extension: nothing to be stale
    os.utime(tmp_path / "fresh.py", (1e9, 1e9))  # times do not matter (a checkout rewrites them), content does
    assert cosim.stale_compiled(tmp_path) == ["edited", "orphan", "stable", "unrecorded"]


def test_a_checkout_with_a_stale_compiled_module_does_not_import(tmp_path):
    pkg = tmp_path / "cosim"
    pkg.mkdir()
    (tmp_path / "setup.py").write_text("")
    (pkg / "__init__.py").write_text((ROOT / "cosim" / "__init__.py").read_text())
    _module(pkg, "vehicle", "x = 2\n", "x = 1\n")
    run = subprocess.run([sys.executable, "-c", "import cosim"], cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode != 0
    assert "the compiled vehicle not of the .py beside it" in run.stderr
    assert "pip install -e ." in run.stderr.splitlines()[-1]


def _setup_py():
    """setup.py as a module (its setup() call runs only as __main__, as setuptools runs it)."""
    spec = importlib.util.spec_from_file_location("_cosim_setup", ROOT / "setup.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up by name
    spec.loader.exec_module(mod)
    return mod


def test_every_compiled_module_is_optional_so_that_no_compiler_means_plain_python(monkeypatch):
    setup_py = _setup_py()
    monkeypatch.setattr(setup_py, "TICK_MODULES", ["frames"])  # one small module: cythonize is quick
    monkeypatch.setattr(setup_py, "sumo_include", lambda: None)  # and not cosim.libsumo_cpp (below)
    monkeypatch.delenv("COSIM_PURE", raising=False)
    exts = setup_py.extensions()
    assert [e.name for e in exts] == ["cosim.frames", "cosim.tuples_c"]
    assert all(e.optional for e in exts)  # cythonize returns new Extensions, without the flag
    assert all("-ffp-contract=off" in e.extra_compile_args for e in exts)


def test_the_libsumo_module_is_built_as_cpp_against_sumos_headers_and_optional(monkeypatch):
    setup_py = _setup_py()
    monkeypatch.setattr(setup_py, "TICK_MODULES", [])
    monkeypatch.delenv("COSIM_PURE", raising=False)
    (ext,) = setup_py.extensions()
    assert ext.name == "cosim.libsumo_cpp" and ext.optional and ext.language == "c++"
    assert any((Path(d) / "libsumo" / "TraCIDefs.h").exists() for d in ext.include_dirs)
    monkeypatch.setattr(setup_py, "sumo_include", lambda: None)  # no SUMO headers: not built, not an error
    assert setup_py.extensions() == []


def test_cosim_pure_removes_an_earlier_build(monkeypatch, tmp_path):
    setup_py = _setup_py()
    (tmp_path / "cosim").mkdir()
    _module(tmp_path / "cosim", "vehicle", "x = 1\n", "x = 1\n")
    monkeypatch.setattr(setup_py, "ROOT", tmp_path)
    monkeypatch.setenv("COSIM_PURE", "1")
    assert setup_py.extensions() == []
    assert sorted(p.name for p in (tmp_path / "cosim").iterdir()) == ["build-record.json", "vehicle.py"]
    record = json.loads((tmp_path / "cosim" / "build-record.json").read_text())
    assert record == {"pure": True, "compilers": {}, "modules": {}}


def test_the_build_record_names_a_module_that_failed_to_compile_beside_one_that_built(monkeypatch, tmp_path):
    """setup.py's build_ext in place on two optional C extensions, one that compiles and one that does not:
    the build goes on (optional), and cosim/build-record.json says which failed and whether a C compiler
    works at all (a file with Python's headers compiles)."""
    from setuptools import Extension
    from setuptools.dist import Distribution

    setup_py = _setup_py()
    (tmp_path / "cosim").mkdir()
    module = (
        '#include <Python.h>\nstatic struct PyModuleDef m = {PyModuleDef_HEAD_INIT, "good"};\n'
        "PyMODINIT_FUNC PyInit_good(void) { return PyModule_Create(&m); }\n"
    )
    (tmp_path / "cosim" / "good.c").write_text(module)
    (tmp_path / "cosim" / "good.py").write_text("x = 1\n")  # the source its .sha256 is of
    (tmp_path / "cosim" / "broken.c").write_text("#error this module does not compile\n")
    monkeypatch.setattr(setup_py, "ROOT", tmp_path)
    monkeypatch.chdir(tmp_path)  # in place: the modules go beside their sources, as an editable install's
    exts = [Extension(f"cosim.{m}", [f"cosim/{m}.c"], optional=True) for m in ("good", "broken")]
    dist = Distribution({"ext_modules": exts, "cmdclass": {"build_ext": setup_py.BuildExt}, "script_args": ["-q"]})
    cmd = dist.get_command_obj("build_ext")
    cmd.inplace = True
    cmd.ensure_finalized()
    cmd.run()
    record = json.loads((tmp_path / "cosim" / "build-record.json").read_text())
    assert record["pure"] is False and set(record["compilers"]) == {"c"}
    good, broken = record["modules"]["cosim.good"], record["modules"]["cosim.broken"]
    assert good["language"] == broken["language"] == "c"
    assert broken["outcome"].startswith("CompileError") and not (tmp_path / "cosim" / f"broken{SUFFIX}").exists()
    if record["compilers"]["c"]:
        assert good["outcome"] == "built" and (tmp_path / "cosim" / f"good{SUFFIX}.sha256").exists()
    else:  # no working C compiler here: neither compiles, and the record says why that is no broken build
        assert good["outcome"].startswith("CompileError")


def _plain(name: str):
    """cosim/<name>.py run as plain Python under another name, whether or not cosim.<name> is compiled."""
    spec = importlib.util.spec_from_file_location(f"_plain_{name}", ROOT / "cosim" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up by name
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


PLAIN_BARRIERS = _plain("barriers")
COORD, RATE = st.floats(-500.0, 500.0, **FINITE), st.floats(-50.0, 50.0, **FINITE)


def _bits(values) -> list[bytes]:
    """Each float as its 8 bytes: equal only if equal to the last bit (0.0 and -0.0 differ)."""
    return [struct.pack("<d", x) for x in values]


@settings(derandomize=True, database=None, deadline=None, max_examples=300)
@given(
    state=st.tuples(st.floats(-0.3, 0.3, **FINITE), st.floats(-1.5, 1.5, **FINITE), COORD, COORD,
                    st.floats(-7.0, 7.0, **FINITE)),
    v=st.floats(0.0, 40.0, **FINITE),
    rates=st.tuples(RATE, RATE, RATE),
    accel_input=st.booleans(),
    circles=st.lists(st.tuples(COORD, COORD, RATE, RATE, RATE, RATE, st.floats(0.0, 10.0, **FINITE)), max_size=4),
    projection=st.tuples(st.floats(0.0, 500.0, **FINITE), st.floats(-10.0, 10.0, **FINITE),
                         st.floats(-7.0, 7.0, **FINITE), st.floats(-0.09, 0.09, **FINITE)),
    lam=st.floats(0.0, 5.0, **FINITE),
)  # fmt: skip
def test_the_compiled_barrier_kernels_give_their_python_sources_floats_to_the_last_bit(
    state, v, rates, accel_input, circles, projection, lam
):
    """circles_rates, lateral and sliding run on C doubles where compiled (cython.locals): the same
    operations in the same order as the module run as plain Python (|kappa e_y| < 1: the path's
    curvature centre is beyond the ego)."""
    s, rt = vehicle.State(*state), vehicle.Rates(*rates)
    obstacles = [barriers.Circle(*c) for c in circles]
    radii = [c[-1] for c in circles]
    pr = Projection(*projection, 0)
    out = []
    for mod in (barriers, PLAIN_BARRIERS):
        terms = mod.circles_rates(s, v, rt, accel_input, obstacles, radii)
        lat = mod.lateral(s, v, rt, accel_input, pr)
        out.append(_bits([x for t in terms for x in t] + list(lat) + list(mod.sliding(lat, lam))))
    assert out[0] == out[1]


PLAIN_REFERENCE = _plain("reference")


@settings(derandomize=True, database=None, deadline=None, max_examples=200)
@given(
    steps=st.lists(st.tuples(st.floats(0.5, 30.0, **FINITE), st.floats(-20.0, 20.0, **FINITE)), min_size=1,
                   max_size=6),
    queries=st.lists(st.tuples(st.floats(-50.0, 150.0, **FINITE), st.floats(-60.0, 60.0, **FINITE),
                               st.integers(-1, 400)), min_size=1, max_size=8),
)  # fmt: skip
def test_the_compiled_projection_is_its_python_sources_to_the_last_bit(steps, queries):
    """ReferencePath.project runs on C doubles where compiled: the same foot point (arc length, offset,
    heading, curvature) and segment as the module run as plain Python, from any hint or none."""
    points = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])
    compiled, plain = reference.ReferencePath(points), PLAIN_REFERENCE.ReferencePath(points)
    for x, y, hint in queries:
        a, b = compiled.project(x, y, hint), plain.project(x, y, hint)
        assert _bits(a[:4]) == _bits(b[:4]) and a.index == b.index


@settings(derandomize=True, database=None, deadline=None, max_examples=300)
@given(x=st.floats(allow_nan=True, allow_infinity=True))
def test_the_degree_factors_are_those_math_radians_and_degrees_multiply_by(x):
    """frames converts degrees by a product with RAD_PER_DEG / DEG_PER_RAD instead of a Python call: the same
    floats as math.radians and math.degrees, to the last bit."""
    assert _bits([x * frames.RAD_PER_DEG, x * frames.DEG_PER_RAD]) == _bits([math.radians(x), math.degrees(x)])


PLAIN_FRAMES, PLAIN_BRIDGE = _plain("frames"), _plain("sumo_bridge")
ANGLE = st.floats(-720.0, 720.0, **FINITE)


@settings(derandomize=True, database=None, deadline=None, max_examples=300)
@given(
    front=st.tuples(COORD, COORD), angle=ANGLE, speed=st.floats(0.0, 40.0, **FINITE), accel=RATE,
    size=st.tuples(st.floats(0.5, 20.0, **FINITE), st.floats(0.3, 3.0, **FINITE)), yaw=st.floats(-20.0, 20.0, **FINITE),
)  # fmt: skip
def test_the_compiled_frames_and_road_users_are_their_python_sources_to_the_last_bit(front, angle, speed, accel,
                                                                                      size, yaw):  # fmt: skip
    """The ego's front bumper, SUMO's angles both ways and a road user as the bridge reads it (C doubles and
    libm's sine and cosine where compiled): the same floats as the modules run as plain Python."""
    out = []
    for fr, mod in ((frames, sumo_bridge), (PLAIN_FRAMES, PLAIN_BRIDGE)):
        bridge = mod.SumoBridge()
        length, width = size
        bridge._dims["bike"] = (length, width, "bicycle", 0.5 * math.hypot(length, width))  # read once from SUMO
        actor = bridge._actor("bike", *front, angle, speed, accel)
        values = [*actor[2:], *fr.front_from_cg(P, *front, yaw), fr.yaw_from_sumo(angle), fr.sumo_angle(yaw)]
        out.append((actor[:2], _bits(values)))
    assert out[0] == out[1]


PLAIN_CONTROLLER = _plain("controller")


@settings(derandomize=True, database=None, deadline=None, max_examples=300)
@given(
    v=st.floats(0.0, 40.0, **FINITE), rates=st.tuples(RATE, RATE, RATE),
    rows=st.lists(st.tuples(*[st.floats(-1e3, 1e3, **FINITE)] * 5), max_size=5),
    lo=st.floats(-0.6, 0.6, **FINITE), width=st.floats(0.0, 0.2, **FINITE),
)  # fmt: skip
def test_the_compiled_hard_interval_is_its_python_sources_to_the_last_bit(v, rates, rows, lo, width):
    """Controller.hard_interval (the steer-only hard QP's feasible steers) runs on C doubles where compiled:
    the same interval, or None, as the module run as plain Python."""
    out = []
    for mod in (controller, PLAIN_CONTROLLER):
        ctl = mod.Controller(mod.DESIGNS["hoclf-hocbf"], Gains(), Limits(), 0.01)
        box = ctl.hard_interval(v, vehicle.Rates(*rates), [barriers.Terms(*r) for r in rows], (lo, lo + width))
        out.append(None if box is None else _bits(box))
    assert out[0] == out[1]


@settings(derandomize=True, database=None, deadline=None, max_examples=300)
@given(
    v=st.floats(0.0, 40.0, **FINITE), v_des=st.floats(0.0, 40.0, **FINITE), rates=st.tuples(RATE, RATE, RATE),
    track=st.tuples(*[st.floats(-1e3, 1e3, **FINITE)] * 3),
    rows=st.lists(st.tuples(*[st.floats(-1e3, 1e3, **FINITE)] * 5), max_size=5),
    lo=st.floats(-0.6, 0.6, **FINITE), width=st.floats(0.0, 0.2, **FINITE),
    gains=st.tuples(*[st.floats(0.1, 10.0, **FINITE)] * 3),
)  # fmt: skip
def test_the_compiled_braking_hard_qp_fill_is_its_python_sources_to_the_last_bit(v, v_des, rates, track, rows, lo,
                                                                                  width, gains):  # fmt: skip
    """Controller._fill_hard writes the braking controller's hard QP straight into the workspace where
    compiled, through the blocks as plain Python: the same G and h_u to the last bit (speeds from 0: the
    stopping limit v / dt is below the deceleration limit there; gains other than 1, where a product's
    order shows)."""
    a3, a4, c_v = gains
    g = dataclasses.replace(Gains(), cbf_a3=a3, cbf_a4=a4, speed_clf_gain=c_v)
    filled = []
    for mod in (controller, PLAIN_CONTROLLER):
        ctl = mod.Controller(mod.DESIGNS["hoclf-hocbf-brake"], g, Limits(), 0.01)
        ws = ctl._workspace(len(rows), 0, 0)
        terms = [barriers.Terms(*r) for r in rows]
        ctl._fill_hard(ws, v, v_des, vehicle.Rates(*rates), controller.ClfRow(*track), (lo, lo + width), terms)
        filled.append([_bits(a.ravel(order="F")) for a in (ws.G, ws.h_u)])
    assert filled[0] == filled[1]


@settings(derandomize=True, database=None, deadline=None, max_examples=300)
@given(
    v=st.floats(), v_des=st.floats(-50.0, 50.0), rates=st.tuples(*[st.floats()] * 3),
    track=st.tuples(*[st.floats(-1e308, 1e308)] * 3), rows=st.lists(st.tuples(*[st.floats()] * 5), max_size=5),
)  # fmt: skip
# a sum that sum() from Python 3.12 on (compensated) makes infinite and the plain one does not; and one that
# overflows only if a sign is lost
@example(
    v=1.7976931348623157e308, v_des=0.0, rates=(0.0,) * 3, track=(0.0,) * 3, rows=[(1.5 * 2.0**969,) * 2 + (0.0,) * 3]
)
@example(v=1e308, v_des=0.0, rates=(0.0,) * 3, track=(0.0,) * 3, rows=[(-1e308, 1e308, 0.0, 0.0, 0.0)])
# at PIQP's infinity and just below it (a sum of magnitudes: signs do not cancel)
@example(v=5e29, v_des=0.0, rates=(0.0,) * 3, track=(0.0,) * 3, rows=[(-5e29, 0.0, 0.0, 0.0, 0.0)])
@example(v=5e29, v_des=0.0, rates=(0.0,) * 3, track=(0.0,) * 3, rows=[(-4.99e29, 0.0, 0.0, 0.0, 0.0)])
def test_the_compiled_finite_data_check_is_its_python_sources(v, v_des, rates, track, rows):
    """finite_data adds every number's magnitude in order to one double (in C where compiled): the verdict
    ``total < PIQP's infinity`` of that sum, compiled and as plain Python, for NaN, infinities, numbers
    near PIQP's infinity and sums that overflow (floats of any size)."""
    numbers = [v, v_des, *rates, *track, *(x for r in rows for x in r)]
    total = abs(numbers[0])
    for x in numbers[1:]:  # the sum as it is specified: left to right, no compensation
        total += abs(x)
    args = (v, v_des, vehicle.Rates(*rates), controller.ClfRow(*track), [barriers.Terms(*r) for r in rows])
    expected = total < qp.PIQP_INFINITY
    assert controller.finite_data(*args) == PLAIN_CONTROLLER.finite_data(*args) == expected


def test_new_tuple_makes_the_namedtuple_tuple_new_makes():
    """cosim.tuples.new_tuple (C where tuples_c is built): the same object as tuple.__new__ and the keyword
    constructor, of the class asked for; a class that is not a tuple's is a TypeError."""
    fields = (1.0, -0.0, 3.5, float("nan"), 2.0)
    made = tuples.new_tuple(barriers.Terms, fields)
    assert type(made) is barriers.Terms and made._fields == barriers.Terms._fields
    assert _bits(made) == _bits(tuple.__new__(barriers.Terms, fields)) == _bits(barriers.Terms(*fields))
    assert made.lf2 == 3.5 and made._replace(lf2=0.0).lf2 == 0.0
    assert hash(made) == hash(tuple.__new__(barriers.Terms, fields))  # its hash is computed, not cached as 0
    assert (tuples.new_tuple is tuple.__new__) == ("tuples_c" not in built_modules())
    with pytest.raises(TypeError):
        tuples.new_tuple(3, (1.0,))
    with pytest.raises(TypeError):
        tuples.new_tuple(dict, (1.0,))


PLAIN_QP = _plain("qp")
ENTRY = st.floats(-1e6, 1e6, **FINITE)


@settings(derandomize=True, database=None, deadline=None, max_examples=150)
@given(accel_input=st.booleans(), n_barriers=st.integers(0, 4), data=st.data())
def test_the_compiled_workspace_fills_the_matrices_as_its_python_source(accel_input, n_barriers, data):
    """Workspace.fill writes the changing entries through C arrays where compiled, a column at a time as
    plain Python: the same G and h_u to the last bit, for every layout; the box QP's fill_box too; and a
    block one entry short is a ValueError either way."""
    layout = qp.controller_layout(accel_input, n_barriers, n_barriers)
    columns = {}  # the same entries for both modules
    for name in layout.row_names:
        n = layout.rows(name)
        if name != "relax_nonneg" and n:
            column = st.lists(ENTRY, min_size=n, max_size=n)
            columns[name] = (data.draw(column), data.draw(column) if accel_input else (), data.draw(column))
    box_entries = data.draw(st.tuples(ENTRY, ENTRY, ENTRY, ENTRY))
    filled = []
    for mod in (qp, PLAIN_QP):
        ws = mod.Workspace(mod.controller_layout(accel_input, n_barriers, n_barriers), {"steer": 2.0})
        blocks = {name: mod.Rows(*entries) for name, entries in columns.items()}
        ws.fill(blocks)
        box = mod.Workspace(mod.box_layout(), {"steer": 2.0})
        box.fill_box(*box_entries)
        filled.append([_bits(a.ravel(order="F")) for a in (ws.G, ws.h_u, box.G, box.h_u)])
        short = {**blocks, "tracking": blocks["tracking"]._replace(bound=())}
        with pytest.raises(ValueError):
            ws.fill(short)
    assert filled[0] == filled[1]
    assert box.h_u.tolist() == [box_entries[1], box_entries[3], -box_entries[2]]  # (gd, b, lo, hi)
