"""Property-based fuzz of scenario files: whatever a file holds, cosim exits 0 or 2, never with a traceback.

The shipped scenarios are mutated field by field (out-of-range and non-finite numbers, wrong types,
huge integers, bad strings, unknown and missing keys, duplicate ids, bad routes, lanes and script
steps) and corrupted as whole files (truncated, random bytes, other encodings, deep nesting, huge).
Most cases are validated in-process by ``cosim check``; a few plausible ones run for 0.5-1 s. On exit 2:
one line on stderr naming the file, nothing written. On exit 0: only the documented files, and no NaN,
inf or undocumented empty cell in any CSV (``tests/fuzz/checks.py``). Seeded: every run tests the same
cases (``derandomize``). The outside campaign, ``tests/fuzz/campaign.py``, runs thousands in processes.
"""

from __future__ import annotations

import contextlib
import io
import math
import shutil
from pathlib import Path

import pytest
from fuzz import checks, mutations
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from cosim import cli

FUZZ = settings(derandomize=True, database=None, deadline=None, suppress_health_check=list(HealthCheck))


@pytest.fixture(scope="module")
def fuzz_ws(tmp_path_factory) -> Path:
    """A project folder with the networks; generated cases go into its cases/."""
    ws = tmp_path_factory.mktemp("fuzz")
    shutil.copytree(mutations.NETWORKS, ws / "networks")
    (ws / "cases").mkdir()
    return ws


def cosim(*argv: str) -> tuple[int, str, str]:
    """``cosim ARGV`` in this process: exit status, stdout, stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(list(argv))
    return code, out.getvalue(), err.getvalue()


def assert_contract(path: Path, code: int, err: str, out_dir: Path | None = None) -> None:
    event(f"exit {code}")
    assert "Traceback" not in err, err
    assert code in (0, 2), err
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and str(path) in lines[0], err
        assert ": " in lines[0].removeprefix(f"cosim: error: {path}"), err  # what is wrong, after the file
        if out_dir is not None:
            assert not out_dir.exists() or not any(out_dir.iterdir())
    elif out_dir is not None:
        stray, cells = checks.inspect_output(out_dir)
        assert not stray and not cells, (stray, cells)


def check_case(ws: Path, data: bytes) -> None:
    path = ws / "cases" / "case.toml"
    path.write_bytes(data)
    code, _, err = cosim("check", str(path))
    assert_contract(path, code, err)


values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([10**400, -(10**400), 5e-324, 1e-300, 1e308, math.nan, math.inf, -math.inf]),
    st.text(max_size=120),
    st.sampled_from(mutations.BAD_STRINGS),
    st.booleans(),
    st.lists(st.one_of(st.integers(), st.text(max_size=6), st.floats()), max_size=3),
    st.sampled_from(mutations.OTHER_VALUES),
)


@settings(FUZZ, max_examples=150)
@given(base=st.sampled_from(mutations.shipped()), data=st.data())
def test_any_value_in_any_field(fuzz_ws, base, data):
    """Every field of every shipped scenario, replaced by any value: exit 0 or 2, never a traceback."""
    doc = mutations.load(base)
    path = data.draw(st.sampled_from(mutations.leaves(doc)), label="field")
    mutations.put(doc, path, data.draw(values, label="value"))
    check_case(fuzz_ws, mutations.dumps(doc).encode("utf-8"))


@settings(FUZZ, max_examples=150)
@given(rng=st.randoms(use_true_random=False))
def test_field_mutations(fuzz_ws, rng):
    """Missing and unknown keys, tables of the wrong type, duplicate ids, bad routes and script steps."""
    check_case(fuzz_ws, mutations.case(rng, "field")[1])


@settings(FUZZ, max_examples=40)
@given(rng=st.randoms(use_true_random=False), corrupt=st.sampled_from(mutations.CORRUPTIONS))
def test_whole_file_corruptions(fuzz_ws, rng, corrupt):
    """Truncated, changed or random bytes, other encodings, deep nesting, huge files."""
    base = rng.choice(mutations.shipped())
    check_case(fuzz_ws, corrupt(rng, base.read_bytes())[1])


@settings(FUZZ, max_examples=30)
@given(rng=st.randoms(use_true_random=False))
def test_short_runs_write_numbers(fuzz_ws, rng):
    """Plausible variants run for 0.5-1 s: exit 0 with only numbers in the CSVs, or exit 2 and nothing."""
    _, data = mutations.case(rng, "run")
    path = fuzz_ws / "cases" / "run.toml"
    path.write_bytes(data)
    out = fuzz_ws / "out"
    shutil.rmtree(out, ignore_errors=True)
    code, _, err = cosim("run", str(path), "--out", str(out), "--no-figures")
    assert_contract(path, code, err, out)
    if code == 0:
        assert list(out.glob("*/*/timeseries.csv"))
