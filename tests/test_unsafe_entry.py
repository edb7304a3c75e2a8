"""Road users that appear already inside their barrier are counted apart from barrier failures."""

from __future__ import annotations

import math

import pandas as pd

from cosim import cli
from cosim.unsafe_entry import entered_unsafe

DT = 0.1


def frame(rows: list[tuple[int, str, float]]) -> pd.DataFrame:
    return pd.DataFrame([(k * DT, a, h) for k, a, h in rows], columns=["t_s", "actor", "h"])


def test_a_sighting_that_begins_inside_the_barrier_is_flagged_until_h_is_reached():
    rows = [
        # a: first sensed inside (h < 0) for two ticks, then outside; its later h < 0 is the barrier's failure
        (0, "a", -2.0), (1, "a", -1.0), (2, "a", 0.5), (3, "a", -0.1),
        # b: sensed safe, lost for a tick, sensed again inside: the second sighting is flagged
        (0, "b", 1.0), (1, "b", 2.0), (3, "b", -3.0), (4, "b", -2.0), (5, "b", 0.0), (6, "b", -1.0),
        # c: never outside its barrier from the start of its only sighting
        (4, "c", -1.0), (5, "c", -1.0),
    ]  # fmt: skip
    ac = frame(rows).sample(frac=1.0, random_state=3)  # the order of the rows must not matter
    keys = zip((ac.t_s / DT).round().astype(int), ac.actor, strict=True)
    got = dict(zip(keys, entered_unsafe(ac, DT), strict=True))
    flagged = {key for key, f in got.items() if f}
    assert flagged == {(0, "a"), (1, "a"), (3, "b"), (4, "b"), (4, "c"), (5, "c")}
    assert len(entered_unsafe(frame([]), DT)) == 0


def test_a_car_that_appears_inside_the_circle_is_counted_and_left_out_of_min_h_solved(workspace):
    # passing_car_circle with a 5 m sensing range: the car is first sensed beside the ego, inside the paper's
    # 5.7 m circle; every h < 0 of the run belongs to that entry, none to a barrier that failed
    path = str(workspace / "scenarios" / "passing_car_circle.toml")
    out = workspace / "out"
    args = ["run", path, "--out", str(out), "--no-figures", "--no-fcd", "--controller", "hoclf-hocbf-brake"]
    assert cli.main([*args, "--set", "gains.sensing_range_m=5"]) == 0
    near = pd.read_csv(out / "summary.csv").iloc[0]
    ac = pd.read_csv(out / "passing_car_circle" / "hoclf-hocbf-brake" / "actors.csv")
    assert ac.h.iloc[0] < 0 and near.entered_unsafe_ticks == (ac.h < 0).sum() > 50
    assert math.isnan(near.min_h_solved)  # no h of a solved tick is left once the entry is set apart
    assert cli.main(args) == 0  # sensed from 40 m: it enters the circle from outside, a barrier failure
    far = pd.read_csv(out / "summary.csv").iloc[0]
    assert far.entered_unsafe_ticks == 0 and far.min_h_solved < -10
