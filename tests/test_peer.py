"""The peer stack of ``cosim bench --peer`` (TraCI + cvxpy) solves the same QP as cosim (libsumo + PIQP).

Skipped where the ``peer`` extra (cvxpy, traci) is not installed.
"""

from __future__ import annotations

import pytest

pytest.importorskip("cvxpy")
pytest.importorskip("traci")

from cosim import peer  # noqa: E402

TICKS = 40  # includes the first relaxed tick of dynamic_obstacle (t = 0.25 s): both QPs are exercised


@pytest.fixture(scope="module")
def compared() -> dict:
    return peer.compare("scenarios/dynamic_obstacle.toml", "hoclf-hocbf", ticks=TICKS, repeat=1)


@pytest.mark.parametrize("variant", ["traci_cvxpy_rebuilt", "traci_cvxpy_param"])
def test_peer_steers_as_cosim(compared: dict, variant: str) -> None:
    r = compared[variant]
    assert r["ticks_compared"] == TICKS
    assert r["max_steer_deviation_rad"] < 1e-4  # PIQP's tolerance in cosim is 1e-6
    assert r["max_position_deviation_m"] < 1e-3
    assert r["relaxed_ticks"] >= 1  # the bicyclist's barrier made the hard QP infeasible at least once
    assert r["qp_mismatch_ticks"] <= 1  # a barely (in)feasible tick may go either way within tolerance


@pytest.mark.parametrize(
    ("args", "option"),
    [(["--controller", "hoclf-hocbf-brake"], "--controller"), (["--peer-solver", "NO_SUCH_QP"], "--peer-solver")],
)
def test_peer_rejects_bad_options_as_input_errors(capsys, args: list[str], option: str) -> None:
    """Bad input, exit 2 with one line naming the option, before anything runs (no SUMO, no cvxpy solve)."""
    from cosim import cli

    assert cli.main(["bench", "--peer", "--peer-ticks", "5", "--repeat", "1", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"cosim: error: {option}:"), err


def test_peer_without_fcd_runs_every_sumo_without_it(monkeypatch) -> None:
    """``fcd=False`` (``cosim bench --peer --no-fcd``): neither cosim's SUMO nor the TraCI one writes FCD."""
    from cosim.sumo_bridge import SumoBridge

    started = []
    start = SumoBridge.start

    def spy(self, net_file, dt_s, seed, files, extra=()):
        started.append((self.client, files.fcd))
        return start(self, net_file, dt_s, seed, files, extra)

    monkeypatch.setattr(SumoBridge, "start", spy)
    r = peer.compare("scenarios/dynamic_obstacle.toml", "hoclf-hocbf", ticks=5, repeat=1, fcd=False)
    assert r["fcd"] is False and r["traci_cvxpy_param"]["max_steer_deviation_rad"] < 1e-4
    assert sorted(c for c, _ in started) == ["libsumo", "traci", "traci"] and all(f is None for _, f in started)
