"""Beyond the paper, end to end: the braking controller in every scenario, its limits, the road edge,
late and fast bicyclists, Euro NCAP cases, and the seeded robustness knobs."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import SCENARIOS

from cosim import cli
from cosim.config import Limits, Robustness
from cosim.simulate import SensorModel
from cosim.sumo_bridge import Actor

STATIC_DEMO = "fars310_fast_static"  # shows where frozen-obstacle barriers fail: excluded below
RIGHT_HOOK = "right_hook"  # the braking controller waits at the turn (yield_on_turns): tested on its own


@pytest.fixture(scope="module")
def batch_out(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("all")
    code = cli.main(["batch", str(SCENARIOS), "--out", str(out), "--jobs", "2", "--quiet"])
    assert code == 0
    return out


@pytest.fixture(scope="module")
def summary(batch_out) -> pd.DataFrame:
    df = pd.read_csv(batch_out / "summary.csv")
    assert (df.status == "ok").all()
    return df


def test_braking_controller_never_collides_nor_leaves_the_road(summary):
    brake = summary[(summary.controller == "hoclf-hocbf-brake") & ~summary.scenario.isin([STATIC_DEMO, RIGHT_HOOK])]
    assert len(brake) >= 12
    for r in brake.itertuples():
        assert not r.collided, r.scenario
        assert r.offroad_ticks == 0, r.scenario


def test_the_paper_controller_swerves_past_the_right_hook(summary):
    r = summary[(summary.scenario == RIGHT_HOOK) & (summary.controller == "hoclf-hocbf")].iloc[0]
    assert not r.collided and r.min_gap_m > 0.5 and r.max_lateral_error_m > 5.0  # by leaving its path


def test_the_braking_controller_yields_to_a_bicyclist_it_turns_across(summary):
    # yield_on_turns: it stops before the turn and lets the bicyclist pass (without the rule and the turn
    # speed it hits it)
    r = summary[(summary.scenario == RIGHT_HOOK) & (summary.controller == "hoclf-hocbf-brake")].iloc[0]
    assert not r.collided and r.min_gap_m > 1.0 and r.min_speed_mps < 1.0 and r.relaxed_ticks == 0


def test_each_yield_at_a_turn_is_one_wait_for_one_road_user_and_recorded(batch_out, summary):
    # the four turns: the braking controller waits once, for the bike, named in yield_to of every waiting
    # tick and counted in yield_ticks; it does not switch the wait on and off as it slows (the turn's
    # look-ahead is taken at the desired speed). right_hook and fars210_same: a bicyclist riding along on
    # the inside of the turn; fars210: one crossing it; fars210_oncoming: one coming the other way. No
    # other run yields
    turns = (RIGHT_HOOK, "fars210_same", "fars210", "fars210_oncoming")
    for name in turns:
        ts = pd.read_csv(batch_out / name / "hoclf-hocbf-brake" / "timeseries.csv", keep_default_na=False)
        waiting = (ts.yield_to != "").to_numpy()
        assert set(ts.yield_to[waiting]) == {"bike"}, name
        assert int(np.count_nonzero(np.diff(waiting.astype(int)) == 1)) + int(waiting[0]) == 1, name
        r = summary[(summary.scenario == name) & (summary.controller == "hoclf-hocbf-brake")].iloc[0]
        assert r.yield_ticks == waiting.sum() > 100, name
        assert ts.ego_v_mps[waiting].min() < 1.5, name  # it slowed for the bicyclist
    others = summary[~summary.scenario.isin(turns) | (summary.controller != "hoclf-hocbf-brake")]
    assert (others.yield_ticks == 0).all()


def test_limits_hold_for_every_controller(summary):
    lim = Limits()
    assert (summary.max_abs_steer_rad <= lim.steer_max_rad + 1e-9).all()
    assert (summary.max_steer_rate_radps <= lim.steer_rate_max_radps + 1e-6).all()
    assert (summary.max_lat_accel_mps2 <= lim.lat_accel_max_mps2 + 1e-3).all()
    assert (summary.max_decel_mps2 <= lim.decel_max_mps2 + 1e-9).all()


def test_baseline_collides_in_every_crash_case(summary):
    for name in ("fars210", "fars220", "fars310", "fars310_late", "ncap_cbna", "ncap_cbfa", "ncap_cbla", RIGHT_HOOK):
        r = summary[(summary.scenario == name) & (summary.controller == "hoclf")].iloc[0]
        assert r.collided, name


def test_late_bicyclist_needs_braking(summary):
    steer = summary[(summary.scenario == "fars310_late") & (summary.controller == "hoclf-hocbf")].iloc[0]
    brake = summary[(summary.scenario == "fars310_late") & (summary.controller == "hoclf-hocbf-brake")].iloc[0]
    assert steer.collided  # steering within the friction limit cannot clear it in 12 m
    assert not brake.collided and brake.min_gap_m > 0.5 and brake.max_decel_mps2 > 3.0


def test_frozen_obstacle_barriers_fail_on_a_fast_bicyclist(summary):
    for c in ("hoclf-hocbf", "hoclf-hocbf-brake"):
        moving = summary[(summary.scenario == "fars310_fast") & (summary.controller == c)].iloc[0]
        static = summary[(summary.scenario == STATIC_DEMO) & (summary.controller == c)].iloc[0]
        assert not moving.collided and static.collided, c


def run_dynamic(tmp_path: Path, robustness: str, name: str) -> pd.DataFrame:
    (tmp_path / "scenarios").mkdir(exist_ok=True)
    if not (tmp_path / "networks").exists():
        shutil.copytree(SCENARIOS.parent / "networks", tmp_path / "networks")
    f = tmp_path / "scenarios" / f"{name}.toml"
    f.write_text((SCENARIOS / "dynamic_obstacle.toml").read_text() + "\n[robustness]\n" + robustness)
    out = tmp_path / "out"
    assert cli.main(["run", str(f), "--controller", "hoclf-hocbf", "--out", str(out)]) == 0
    return pd.read_csv(out / name / "hoclf-hocbf" / "timeseries.csv")


def test_noise_is_seeded(tmp_path):
    a = run_dynamic(tmp_path, "position_noise_m = 0.3\nvelocity_noise_mps = 0.5\nseed = 7\n", "a")
    b = run_dynamic(tmp_path, "position_noise_m = 0.3\nvelocity_noise_mps = 0.5\nseed = 7\n", "b")
    c = run_dynamic(tmp_path, "position_noise_m = 0.3\nvelocity_noise_mps = 0.5\nseed = 8\n", "c")
    clean = run_dynamic(tmp_path, "", "clean")
    assert a.steer_rad.equals(b.steer_rad)  # same seed, same run
    assert not a.steer_rad.equals(c.steer_rad)
    assert not a.steer_rad.equals(clean.steer_rad)


def test_sensed_speed_is_that_of_the_sensed_velocity():
    """With velocity noise a road user's sensed speed is |(vx, vy)| as sensed, so what reads it (the cone
    form, the passing rule's stopped test) sees one road user, not a noisy velocity with the true speed."""
    bike = Actor("bike", "bicycle", 3.0, 1.0, 0.0, 1.8, 0.6, 0.2, 0.2, 0.0, 0.0, 0.0, 0.95)
    barrel = Actor("barrel", "static", 9.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.7)
    sensor = SensorModel(Robustness(position_noise_m=0.1, velocity_noise_mps=0.5, seed=3))
    for _ in range(50):
        seen_bike, seen_barrel = sensor([bike, barrel])
        assert seen_bike.speed == pytest.approx(math.hypot(seen_bike.vx, seen_bike.vy), abs=1e-12)
        assert seen_barrel == barrel  # static obstacles are not perturbed
    position_only = SensorModel(Robustness(position_noise_m=0.1, seed=3))
    assert position_only([bike])[0].speed == bike.speed  # no velocity noise: SUMO's speed


def test_actuation_delay_shifts_the_steer(tmp_path):
    clean = run_dynamic(tmp_path, "", "clean")
    late = run_dynamic(tmp_path, "actuation_delay_s = 0.2\n", "late")
    first = clean.index[clean.steer_rad.abs() > 1e-3][0]
    first_late = late.index[late.steer_rad.abs() > 1e-3][0]
    assert (late.steer_rad.iloc[:20] == 0.0).all()  # 20 ticks of 0.01 s in flight
    # until a steer takes effect both runs are in the same state and command the same: the first one
    # applied is the clean run's first, 20 ticks later
    assert first_late == first + 20
    assert late.steer_rad.iloc[first_late] == clean.steer_rad.iloc[first]


def test_saturating_tyres_never_exceed_the_road_grip(summary):
    assert (summary.max_front_friction_use <= 1.0 + 1e-6).all()
    assert (summary.max_rear_friction_use <= 1.0 + 1e-6).all()


def test_lane_use_is_reported(summary):
    r = summary[(summary.scenario == "dynamic_obstacle") & (summary.controller == "hoclf-hocbf")].iloc[0]
    assert r.oncoming_ticks > 200  # the paper's controller overtakes through the oncoming lanes
    brake = summary[summary.controller == "hoclf-hocbf-brake"]
    assert (brake[["bike_lane_ticks", "sidewalk_ticks", "off_pavement_ticks", "offroad_ticks"]] == 0).all().all()
    # the braking controller keeps to its own side, but for the goal past three obstacles, which it
    # passes on the left through the (empty) oncoming lanes: its road barrier is the drivable road; and
    # passing_oncoming, where it passes a van through the oncoming lane once the oncoming car is by
    own_side = brake[~brake.scenario.isin(["static_obstacles_goal", "passing_oncoming"])]
    assert (own_side.oncoming_ticks == 0).all()


def test_standing_is_counted_and_a_standing_ego_is_not_what_relaxed_its_qp(batch_out, summary):
    # standing: below SUMO's halting speed, 0.1 m/s. The paper's controllers never stand (constant speed);
    # the braking controller waits for the oncoming bicyclist (fars210_oncoming) and car (passing_oncoming)
    # standing, and every relaxed tick of those runs is one where a road user came close to the standing
    # ego (it cannot back away); before the static obstacle it stops for good, the run ends with it standing
    for r in summary.itertuples():
        ts = pd.read_csv(batch_out / r.scenario / r.controller / "timeseries.csv")
        standing = (ts.ego_v_mps < 0.1).to_numpy()
        moving_at = np.flatnonzero(~standing)
        final = len(ts) - 1 - moving_at[-1] if len(moving_at) else len(ts)
        assert r.standing_s == pytest.approx(standing.sum() * 0.01, abs=1e-9), r.scenario
        assert r.final_standing_s == pytest.approx(final * 0.01, abs=1e-9), r.scenario
        assert r.relaxed_standing_ticks == (ts.relaxed & ~ts.fallback & standing).sum(), r.scenario
    paper = summary[summary.controller != "hoclf-hocbf-brake"]
    assert (paper.standing_s == 0).all() and (paper.relaxed_standing_ticks == 0).all()
    brake = summary[summary.controller == "hoclf-hocbf-brake"].set_index("scenario")
    for name in ("fars210_oncoming", "passing_oncoming"):
        assert brake.relaxed_ticks[name] == brake.relaxed_standing_ticks[name] > 50, name
        assert brake.final_standing_s[name] == 0, name  # it drives on after the wait
    stop = brake.loc["static_obstacle"]
    assert stop.final_standing_s == stop.standing_s > 5.0 and not stop.collided and stop.relaxed_ticks == 0


def test_solver_counts_add_up(summary):
    assert (summary.qp_failed_ticks == summary.relaxed_ticks + summary.fallback_ticks).all()
    for r in summary.itertuples():
        counts = dict(item.split("=") for item in r.qp_status_counts.split())
        assert sum(map(int, counts.values())) == r.ticks
        assert int(counts.get("solved", 0)) == r.ticks - r.qp_failed_ticks


def test_a_car_passing_in_the_next_lane_is_no_conflict_for_the_disc_barriers(summary):
    # passing_car (disc barriers) and passing_car_circle: the same scene with the paper's circle
    def row(scenario: str, controller: str):
        return summary[(summary.scenario == scenario) & (summary.controller == controller)].iloc[0]

    for c in ("hoclf-hocbf", "hoclf-hocbf-brake"):
        discs = row("passing_car", c)
        assert discs.relaxed_ticks == 0 and discs.max_lateral_error_m <= 0.1, c
        assert discs.min_h_solved >= 0 and discs.min_speed_mps >= 8.0 - 1e-6, c
    # the paper's circle, wider than a lane, reads the car as a threat, and the paper's controller swerves
    paper = row("passing_car_circle", "hoclf-hocbf")
    assert paper.relaxed_ticks > 20 and paper.max_lateral_error_m > 3.0
    # the braking controller's circle exempts the overtaking car (overtakers_exempt): it drives on
    brake = row("passing_car_circle", "hoclf-hocbf-brake")
    assert brake.relaxed_ticks == 0 and brake.max_lateral_error_m <= 0.1 and brake.min_speed_mps >= 8.0 - 1e-6


def test_every_tick_count_is_its_flag_counted_in_the_timeseries(batch_out, summary):
    """Each run's summary counts are its timeseries.csv's flags, counted: the lane-use classes (which differ
    from each other in some runs: off the road is not off the pavement), fallback, relaxed (a relaxed QP
    applied, the last resort aside) and yielding."""
    flags = {f"{k}_ticks": k for k in ("offroad", "oncoming", "bike_lane", "sidewalk", "off_pavement", "fallback")}
    differ = 0
    for r in summary.itertuples():
        ts = pd.read_csv(batch_out / r.scenario / r.controller / "timeseries.csv", keep_default_na=False)
        for count, flag in flags.items():
            assert getattr(r, count) == ts[flag].sum(), (r.scenario, r.controller, count)
        assert r.relaxed_ticks == (ts["relaxed"] & ~ts["fallback"]).sum()
        assert r.yield_ticks == (ts["yield_to"] != "").sum()
        differ += r.offroad_ticks != r.off_pavement_ticks
    assert differ > 0  # so that the test tells the classes apart


def test_the_plants_tyres_never_give_more_lateral_acceleration_than_mu_g(summary):
    """Fiala tyres saturate at mu Fz per axle: the plant's lateral acceleration, its tyre forces over its
    mass, stays within mu g in every shipped run, while the design model's (linear tyres) may reach it."""
    mu_g = 0.9 * 9.81
    assert (summary.max_tyre_lat_accel_mps2 <= mu_g + 1e-9).all()
    steered = summary.max_abs_steer_rad > 0.01
    assert (summary.max_tyre_lat_accel_mps2[steered] > 0.1).all() and steered.sum() > 20
    assert (summary.max_lat_accel_mps2 >= mu_g - 1e-3).any()  # the design model at its friction rows' bound
