"""The engine on a real local Dask cluster: a run that hangs in code that never checks its deadline is
stopped from outside and its worker replaced; a task that raises is its own row, and so is one whose
worker the memory limit ends; --set validated."""

from __future__ import annotations

import time
import tomllib
from pathlib import Path

import pandas as pd
import pytest

from cosim import cli, engine, overrides, scenario, tomlfile
from cosim.errors import InputError


class Hang:
    """A run stuck where no deadline is checked (as C code can be)."""

    def run(self, deadline: float) -> dict:
        time.sleep(3600)
        return {"status": "ok"}

    def failed(self, status: str) -> dict:
        return {"status": status}

    def cleanup(self) -> None:
        pass


class Quick(Hang):
    def run(self, deadline: float) -> dict:
        return {"status": "ok", "deadline_left_s": deadline - time.monotonic()}


class Raises(Hang):
    def run(self, deadline: float) -> dict:
        raise RuntimeError("a bug outside the run's own error handling")


def test_a_hanging_run_is_a_timeout_and_its_worker_is_replaced():
    settings = engine.Settings(workers=1, time_budget_s=0.5, hard_grace_s=1.0, progress=False)
    out = engine.run([Hang(), Quick(), Raises()], settings)
    assert not out.interrupted and out.workers == 1
    assert out.rows[0]["status"].startswith("timeout: still running 1.5 s after it started")
    assert out.rows[1]["status"] == "ok" and 0 < out.rows[1]["deadline_left_s"] <= 0.5  # ran on the new worker
    assert out.rows[2]["status"] == "error: RuntimeError: a bug outside the run's own error handling"


def test_set_overrides_a_run_and_the_run_folder_says_so(workspace):
    f = workspace / "scenarios" / "path_tracking.toml"
    out = workspace / "out"
    sets = ["--set", "ego.speed_mps=8", "--set", "duration_s=2", "--set", "vehicle.tyre=linear"]
    assert cli.main(["run", str(f), "--out", str(out), "--controller", "hoclf", "--no-fcd", "--no-figures", *sets]) == 0
    folder = out / "path_tracking" / "hoclf"
    written = tomllib.loads((folder / "scenario.toml").read_text())
    assert written["ego"]["speed_mps"] == 8 and written["duration_s"] == 2 and written["vehicle"]["tyre"] == "linear"
    row = pd.read_csv(folder / "summary.csv").iloc[0]
    assert row.ticks == 200 and row.min_speed_mps == pytest.approx(8.0)
    assert scenario.load(folder / "scenario.toml").ego.speed_mps == 8.0  # the written file runs as it ran


@pytest.mark.parametrize(
    "assignment, message",
    [
        ("actors.bik.speed_mps=3", "--set actors.bik.speed_mps=3: no actor 'bik'; the file has 'bike'"),
        ("actors.bike.script.4.at_s=1", "--set actors.bike.script.4.at_s=1: actors.bike.script has steps 0..1"),
        ("actors.bike.script.2.at_s=1", "--set actors.bike.script.2.at_s=1: actors.bike.script has steps 0..1"),
        # a sweep's --set must not reach a swept step by another spelling of its index
        ("actors.bike.script.00.at_s=1", "actors.bike.script: expected a step index 0..1, got '00'"),
        ("ego.speed_mps=100", "ego.speed_mps: expected at least 0.5 and at most 50, got 100.0"),
        ("ego.sped_mps=1", "ego.sped_mps: unknown key"),
        ("ego.speed_mps.x=1", "ego.speed_mps is not a table"),
        # a road user or a step is a table of its own: the value goes to one of its keys
        ("actors.bike=4.0", "actors.bike is a whole actor: set one of its keys, e.g. actors.bike.speed_mps"),
        # e.g. a key the step has: step 1's trigger is ego_time_to_conflict_s, and a second is an error
        (
            "actors.bike.script.1=4.0",
            "actors.bike.script.1 is a whole script step: set one of its keys, e.g. "
            "actors.bike.script.1.ego_time_to_conflict_s",
        ),
        (
            "actors.bike.script.0=4.0",
            "actors.bike.script.0 is a whole script step: set one of its keys, e.g. actors.bike.script.0.at_s",
        ),
        ("actors.bik=4.0", "no actor 'bik'; the file has 'bike'"),
        ("speed", "--set speed: expected PATH=VALUE"),
        # TOML read the first line and dropped the rest: duration_s stayed as the file has it
        ("ego.speed_mps=9\nduration_s=99", "one PATH=VALUE a --set, without a line break"),
    ],
)
def test_a_bad_set_is_one_line_and_exit_2(workspace, capsys, assignment, message):
    f = workspace / "scenarios" / "fars310.toml"
    code = cli.main(["run", str(f), "--out", str(workspace / "out"), "--set", assignment])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not (workspace / "out").exists()


def test_a_step_of_an_empty_script_says_there_is_none():
    raw = {"actors": [{"id": "bike", "script": []}]}
    for step in ("0", "x"):
        with pytest.raises(overrides.PathError, match=rf"^actors.bike.script has no script steps, got step '{step}'$"):
            overrides.set_value(raw, f"actors.bike.script.{step}.at_s", 1.0)


def test_paths_address_tables_actors_and_script_steps(workspace):
    raw = scenario.read_raw(workspace / "scenarios" / "fars310.toml")
    new = overrides.apply(raw, [("gains.cbf_a3", 2.5), ("actors.bike.script.1.speed_mps", 6.0),
                                ("actors.bike.meet.impact_point", 0.5)])  # fmt: skip
    assert new["gains"] == {"cbf_a3": 2.5} and "gains" not in raw  # a copy; the table is created
    assert new["actors"][0]["script"][1]["speed_mps"] == 6.0
    assert new["actors"][0]["meet"] == {"impact_point": 0.5}
    assert overrides.parse_value("3") == 3 and overrides.parse_value("linear") == "linear"
    assert overrides.parse_value("[1, 2]") == [1, 2] and overrides.parse_value('"x y"') == "x y"
    with pytest.raises(InputError, match="expected PATH=VALUE"):
        overrides.parse_assignment("=3")


def test_the_toml_writer_round_trips_every_shipped_scenario(workspace):
    for f in sorted((workspace / "scenarios").glob("*.toml")):
        raw = scenario.read_raw(f)
        assert tomllib.loads(tomlfile.dumps(raw)) == raw, f.name
    odd = {"a b": 'quote " backslash \\ newline \n tab \t del \x7f é', "x": [1.5e-300, -0.0, 10**18], "t": {"u": True}}
    assert tomllib.loads(tomlfile.dumps(odd)) == odd


class Hog(Hang):
    """A run that allocates far beyond its worker's limit (a leak, or a scene far too large): 32 MiB every
    10 ms, touched, up to 1.5 GiB (a bound, so that a limit not enforced fails the test, not the machine),
    then held until its deadline. Each start appends a line to ``starts``."""

    def __init__(self, starts: Path):
        self.starts = starts

    def run(self, deadline: float) -> dict:
        with self.starts.open("a") as f:
            f.write("started\n")
        held = []
        while time.monotonic() < deadline:
            if len(held) < 48:
                held.append(bytearray(b"\x01" * (32 * 2**20)))
            time.sleep(0.01)
        return {"status": "ok", "held_mib": 32 * len(held)}


def test_a_run_over_the_memory_limit_is_its_own_row_and_the_runs_after_it_go_on(tmp_path):
    # the nanny ends a worker at 95 % of its limit; the run is reported, not retried on the next worker
    settings = engine.Settings(workers=1, time_budget_s=60.0, memory_limit="600MiB", progress=False)
    starts = tmp_path / "starts"
    out = engine.run([Hog(starts), Quick(), Quick()], settings)
    assert not out.interrupted
    assert out.rows[0]["status"] == (
        "worker died: its process ended during the run (a crash; the 600MiB memory limit; a kill)"
    )
    assert [out.rows[i]["status"] for i in (1, 2)] == ["ok", "ok"]  # on the worker the nanny started anew
    assert starts.read_text() == "started\n"  # once: a run that killed its worker is not run again


def test_a_dotted_path_has_at_most_sixteen_parts():
    """16 parts are a path (deeper than any scenario table, but allowed); 17 address nothing."""
    assert len(overrides.check_path(".".join(["a"] * overrides.MAX_PATH_PARTS))) == 16
    with pytest.raises(overrides.PathError, match="a path of 17 parts addresses nothing"):
        overrides.check_path(".".join(["a"] * (overrides.MAX_PATH_PARTS + 1)))
    with pytest.raises(overrides.PathError, match="an empty part"):
        overrides.check_path("ego..speed_mps")


def test_the_default_worker_count_is_one_a_core_but_no_more_than_the_memory_holds():
    from dask.system import CPU_COUNT
    from distributed.system import memory_limit

    total = memory_limit()
    assert engine.Settings(memory_limit="512MiB").n_workers == min(CPU_COUNT, total // 2**29)
    assert engine.Settings(memory_limit=f"{total // 2 + 1}B").n_workers == 1  # two would not fit
    assert engine.Settings(memory_limit=f"{total + 1}B").n_workers == 1  # not even one: one all the same
    assert engine.Settings(workers=3, memory_limit=f"{total // 3}B").n_workers == 3  # said: as said


def test_workers_are_counted_against_what_this_process_may_use_not_the_host(monkeypatch):
    """In a container or a Slurm job the cgroup's memory and CPUs count, as Dask reads them."""
    import dask.system
    import distributed.system

    monkeypatch.setattr(distributed.system, "memory_limit", lambda: 5 * 2**30)  # a 5 GiB cgroup on a big host
    monkeypatch.setattr(dask.system, "CPU_COUNT", 8)
    fits = r"--workers 3: at most 2 local workers of --memory-limit 2GiB fit the 5.0 GiB"
    with pytest.raises(InputError, match=fits):
        engine.Settings(workers=3, memory_limit="2GiB")
    assert engine.Settings(memory_limit="2GiB").n_workers == 2
    assert engine.Settings(memory_limit="1GiB").n_workers == 5
    monkeypatch.setattr(dask.system, "CPU_COUNT", 1)  # taskset -c 0
    assert engine.Settings(memory_limit="1GiB").n_workers == 1
    monkeypatch.setattr(distributed.system, "memory_limit", lambda: 3 * 2**30)
    with pytest.raises(InputError, match=r"at most 1 local worker of "):
        engine.Settings(workers=2, memory_limit="2GiB")
