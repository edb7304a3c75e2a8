"""Surrogate safety measures: TTC against closed forms and brute-force sampling, PET, first contact."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import shapely

from cosim import ssm

# ---- TTC ------------------------------------------------------------------------------------------


def ttc(ego=(0.0, 0.0, 0.0, 0.0, 0.0, 4.0, 2.0), actor=(10.0, 0.0, 0.0, 0.0, 0.0, 2.0, 1.0), **kw) -> float:
    """TTC of one case; ego and actor are (x, y, yaw, vx, vy, length, width)."""
    out = ssm.ttc_s(ssm.Box(*ego), ssm.Box(*actor), **kw)
    assert out.shape == (1,)
    return float(out[0])


def test_head_on_is_gap_over_closing_speed():
    # ego 4.5 m long at 10 m/s, a bicycle 1.8 m long at 5 m/s towards it, centres 30 m apart, 0.4 m offset
    got = ttc((0, 0, 0, 10, 0, 4.5, 1.6), (30, 0.4, math.pi, -5, 0, 1.8, 0.6))
    assert got == pytest.approx((30 - 2.25 - 0.9) / 15, abs=1e-12)


def test_following_at_a_speed_difference():
    got = ttc((0, 0, 0, 12, 0, 4.0, 2.0), (20, 0, 0, 4, 0, 2.0, 1.0))
    assert got == pytest.approx((20 - 2 - 1) / 8, abs=1e-12)


def test_overlapping_is_zero_even_when_moving_apart():
    assert ttc((0, 0, 0, -5, 0, 4, 2), (2.5, 0.5, 0.3, 5, 0, 2, 1)) == 0.0
    assert ttc((0, 0, 0, 0, 0, 4, 2), (3.0, 0, 0, 0, 0, 2, 1)) == 0.0  # touching counts


def test_apart_and_parallel_or_receding_never_meet():
    assert math.isnan(ttc((0, 0, 0, 10, 0, 4, 2), (10, 0, 0, 10, 0, 2, 1)))  # same velocity
    assert math.isnan(ttc((0, 0, 0, 10, 0, 4, 2), (10, 0, 0, 15, 0, 2, 1)))  # faster ahead
    assert math.isnan(ttc((0, 0, 0, 10, 0, 4, 2), (0, 2.0, 0, 0, 0, 2, 1)))  # beside, 0.5 m lateral gap


def test_crossing_paths_that_miss():
    # the bicycle crosses the ego's path 20 m ahead; the ego's rear clears before the bicycle reaches it
    assert math.isnan(ttc((0, 0, 0, 10, 0, 4, 2), (20, -13.4, math.pi / 2, 0, 5, 2, 1)))


def test_perpendicular_crossing_corner_geometry():
    # Minkowski sum in the relative frame: [x0 - 2.5, x0 + 2.5] x [y0 - 2, y0 + 2], relative velocity
    # (10, -5): x overlap for t in [1.75, 2.25], y overlap for t in [(-y0 - 2) / 5, (-y0 + 2) / 5]. The
    # bicycle's front corner reaches the ego's rear corner at 2.22 s; 0.3 m further back it misses.
    assert ttc((0, 0, 0, 10, 0, 4, 2), (20, -13.1, math.pi / 2, 0, 5, 2, 1)) == pytest.approx(2.22, abs=1e-12)
    # the ego reaches the bicycle's path while it is already there: the x slab binds
    assert ttc((0, 0, 0, 10, 0, 4, 2), (20, -10, math.pi / 2, 0, 5, 2, 1)) == pytest.approx(1.75, abs=1e-12)


def test_rotated_square_corner_against_edge():
    # a square of side sqrt(2) turned 45 deg (a diamond of half-diagonal 1) at (cx, 1.2), the ego 4 x 2
    # closing at 4 m/s: the ego's front-left corner (2 + s, 1) meets the diamond's edge x + y = cx + 0.2
    side = math.sqrt(2)
    got = ttc((0, 0, 0, 4, 0, 4, 2), (10.8, 1.2, math.pi / 4, 0, 0, side, side))
    assert got == pytest.approx((10.8 - 2.8) / 4, abs=1e-12)
    # centred on the ego's axis its left vertex meets the ego's front edge
    got = ttc((0, 0, 0, 4, 0, 4, 2), (10.8, 0.0, math.pi / 4, 0, 0, side, side))
    assert got == pytest.approx((10.8 - 3.0) / 4, abs=1e-12)


def test_horizon():
    case = ((0, 0, 0, 1, 0, 4, 2), (20, 0, 0, 0, 0, 2, 1))  # meets after 17 s
    assert math.isnan(ttc(*case))
    assert ttc(*case, horizon_s=20.0) == pytest.approx(17.0)
    with pytest.raises(ValueError):
        ttc(*case, horizon_s=0.0)


def test_non_finite_input_gives_nan():
    assert math.isnan(ttc((0, 0, 0, 10, 0, 4, 2), (20, 0, 0, math.nan, 0, 2, 1)))


def random_cases(n: int, seed: int) -> dict[str, np.ndarray]:
    """Random pairs within 7 m of each other, the road user heading roughly at the ego (a mix of
    overlaps, hits and misses within a few seconds)."""
    rng = np.random.default_rng(seed)
    speed, course = rng.uniform(0, 15, n), rng.uniform(-np.pi, np.pi, n)
    ex, ey, x, y = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-7, 7, n), rng.uniform(-7, 7, n)
    evx, evy = speed * np.cos(course), speed * np.sin(course)
    meet = rng.uniform(0.5, 6.0, n)  # the centres would meet then
    return {
        "ego_x_m": ex,
        "ego_y_m": ey,
        "ego_yaw_rad": rng.uniform(-np.pi, np.pi, n),
        "ego_vx_mps": evx,
        "ego_vy_mps": evy,
        "ego_length_m": rng.uniform(3, 5, n),
        "ego_width_m": rng.uniform(1.4, 2.0, n),
        "x_m": x,
        "y_m": y,
        "yaw_rad": rng.uniform(-np.pi, np.pi, n),
        "vx_mps": evx + (ex - x) / meet + rng.normal(0, 1.5, n),
        "vy_mps": evy + (ey - y) / meet + rng.normal(0, 1.5, n),
        "length_m": rng.uniform(0.5, 5, n),
        "width_m": rng.uniform(0.3, 2, n),
    }


def distance_at(case: dict[str, np.ndarray], i: int, t: np.ndarray) -> np.ndarray:
    """Shapely distance of the two translated footprints of case i at the times t."""
    ego = ssm.footprints(
        case["ego_x_m"][i] + case["ego_vx_mps"][i] * t,
        case["ego_y_m"][i] + case["ego_vy_mps"][i] * t,
        case["ego_yaw_rad"][i],
        case["ego_length_m"][i],
        case["ego_width_m"][i],
    )
    act = ssm.footprints(
        case["x_m"][i] + case["vx_mps"][i] * t,
        case["y_m"][i] + case["vy_mps"][i] * t,
        case["yaw_rad"][i],
        case["length_m"][i],
        case["width_m"][i],
    )
    return shapely.distance(ego, act)


def boxes(case: dict) -> tuple[ssm.Box, ssm.Box]:
    """The ego's and the road user's boxes of a case dict (``ego_x_m``, ..., ``x_m``, ...)."""
    return ssm.Box(*(case[f"ego_{n}"] for n in ssm.Box._fields)), ssm.Box(*(case[n] for n in ssm.Box._fields))


def test_agrees_with_brute_force_sampling():
    horizon, dt, n = 4.0, 2e-3, 300
    case = random_cases(n, seed=20261212)
    got = ssm.ttc_s(*boxes(case), horizon_s=horizon)
    grid = np.linspace(0.0, horizon, round(horizon / dt) + 1)
    kinds = {"overlap": 0, "hit": 0, "miss": 0}
    for i in range(n):
        d = distance_at(case, i, grid)
        touching = grid[d <= 1e-9]
        if math.isnan(got[i]):
            kinds["miss"] += 1
            assert touching.size == 0, f"case {i}: sampled contact at {touching[:1]} s, TTC empty"
            continue
        kinds["overlap" if got[i] == 0 else "hit"] += 1
        # the footprints touch at the TTC exactly
        assert distance_at(case, i, np.array([got[i]]))[0] <= 1e-7, f"case {i}"
        # the contact times form one interval (convex sets, straight relative motion): the first
        # sampled contact is the first grid point at or after the TTC, unless the contact is shorter
        # than a step; then the sampled distance near the TTC is within a step's travel
        if touching.size:
            assert got[i] - 1e-9 <= touching[0] <= got[i] + dt + 1e-9, f"case {i}"
        else:
            w = math.hypot(case["ego_vx_mps"][i] - case["vx_mps"][i], case["ego_vy_mps"][i] - case["vy_mps"][i])
            near = np.abs(grid - got[i]) <= dt
            assert d[near].min() <= w * dt + 1e-9, f"case {i}"
    assert min(kinds.values()) >= 20, kinds  # every kind of outcome is exercised


def test_symmetric_in_ego_and_road_user():
    case = random_cases(500, seed=7)
    swapped = {}
    for k, v in case.items():
        swapped[k[4:] if k.startswith("ego_") else f"ego_{k}"] = v
    a, b = ssm.ttc_s(*boxes(case)), ssm.ttc_s(*boxes(swapped))
    np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
    np.testing.assert_allclose(a[~np.isnan(a)], b[~np.isnan(b)], atol=1e-9)
    assert np.isfinite(a).sum() >= 50


# ---- PET ------------------------------------------------------------------------------------------

DT = 0.01
T = np.round(np.arange(0.0, 5.0 + DT / 2, DT), 10)


def ego_crossing(x0: float) -> np.ndarray:
    """Ego 4 x 2 along +x at 10 m/s through the crossing at the origin (covers x in [-2.5, 2.5])."""
    return ssm.footprints(x0 + 10 * T, 0 * T, 0 * T, 4.0, 2.0)


def bike_crossing(y0: float, t: np.ndarray = T) -> np.ndarray:
    """Bicycle 2 x 1 along +y at 5 m/s through the crossing (in it while its centre is in [-2, 2])."""
    return ssm.footprints(0 * t, y0 + 5 * t, np.full_like(t, math.pi / 2), 2.0, 1.0)


def test_pet_ego_first_then_bicycle():
    # the conflict area is [-0.5, 0.5] x [-1, 1]; the ego is in it while its centre x is in [-2.5, 2.5],
    # t in [1.7503, 2.2503]; the bicycle enters when its centre y reaches -2, at t = 3.0037
    x0, y0 = -20.003, -17.0185
    pet = ssm.post_encroachment_time_s(T, ego_crossing(x0), T, bike_crossing(y0))
    assert 0 <= pet - (3.0037 - 2.2503) < 2 * DT  # sampled occupancy: leaving before, entering after
    assert pet == pytest.approx(3.01 - 2.25, abs=1e-9)  # the ticks of leaving and entering
    assert ssm.post_encroachment_time_s(T, bike_crossing(y0), T, ego_crossing(x0)) == pet


def test_pet_bicycle_first_then_ego():
    # bicycle in the area for its centre y in [-2, 2]: t in [0.4037, 1.2037]; the ego enters at 1.7503
    pet = ssm.post_encroachment_time_s(T, ego_crossing(-20.003), T, bike_crossing(-4.0185))
    assert 0 <= pet - (1.7503 - 1.2037) < 2 * DT


def test_pet_zero_when_both_in_the_area_at_once():
    # bicycle in the area for t in [1.6037, 2.4037], overlapping the ego's [1.7503, 2.2503]
    assert ssm.post_encroachment_time_s(T, ego_crossing(-20.003), T, bike_crossing(-10.0185)) == 0.0


def test_pet_empty_when_the_paths_do_not_meet():
    # the bicycle rides from y = 5 to 30 m: its swept area never reaches the ego's strip |y| <= 1
    assert math.isnan(ssm.post_encroachment_time_s(T, ego_crossing(-20.003), T, bike_crossing(5.0)))


def test_pet_road_user_seen_on_part_of_the_run():
    t = T[(T >= 2.5) & (T <= 4.0)]  # recorded only while within sensing range
    pet = ssm.post_encroachment_time_s(T, ego_crossing(-20.003), t, bike_crossing(-17.0185, t))
    assert pet == pytest.approx(3.01 - 2.25, abs=1e-9)


def pet_of_every_touching_pair(t_a, polys_a, t_b, polys_b) -> float:
    """PET from every pair of footprints that touch (the definition, pair by pair)."""
    a, b = list(zip(t_a, polys_a, strict=True)), list(zip(t_b, polys_b, strict=True))
    pairs = [(ta, tb) for ta, pa in a for tb, pb in b if pa.intersects(pb)]
    if not pairs:
        return math.nan
    in_a, out_a = min(p[0] for p in pairs), max(p[0] for p in pairs)
    in_b, out_b = min(p[1] for p in pairs), max(p[1] for p in pairs)
    return max(in_b - out_a if in_a <= in_b else in_a - out_b, 0.0)


def test_pet_matches_the_touching_pairs_on_crossing_and_following_tracks():
    """The PET search (first and last touching tick from either end) against every pair: crossing tracks,
    a follower on the same line, rectangles that only touch, and tracks that miss."""
    rng = np.random.default_rng(5)
    finite = 0
    for trial in range(300):
        n, m = int(rng.integers(1, 60)), int(rng.integers(1, 60))
        t_a, t_b = np.arange(n) * 0.1, (np.arange(m) + int(rng.integers(0, 5))) * 0.1
        a0, va = rng.uniform(-8, 0, 2), rng.uniform(-1, 3, 2)
        b0, vb = rng.uniform(-8, 0, 2), rng.uniform(-1, 3, 2)
        yaw_a, yaw_b = rng.uniform(-math.pi, math.pi, 2)
        if trial % 3 == 0:  # the same line: following or overtaking, or side by side 2 m apart (touching)
            vb, yaw_a, yaw_b = va * rng.uniform(0.5, 1.5), 0.0, 0.0
            b0 = a0 + np.array([rng.choice([0.0, 3.0]), rng.choice([0.0, 2.0, 2.5])])
        xa, xb = a0 + np.outer(t_a, va), b0 + np.outer(t_b, vb)
        pa = ssm.footprints(xa[:, 0], xa[:, 1], np.full(n, yaw_a), 4.0, 2.0)
        pb = ssm.footprints(xb[:, 0], xb[:, 1], np.full(m, yaw_b), 2.0, rng.choice([1.0, 2.0]))
        want = pet_of_every_touching_pair(t_a, pa, t_b, pb)
        got = ssm.post_encroachment_time_s(t_a, pa, t_b, pb)
        assert got == want or (math.isnan(got) and math.isnan(want)), trial
        finite += math.isfinite(want)
    assert 50 < finite < 280  # both kinds of case were drawn


# ---- first contact --------------------------------------------------------------------------------


def test_first_contact_time_and_impact_speed():
    t = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    gap = np.array([3.0, 2.0, 0.5, 0.0, 0.0, 0.2])
    vx, vy = np.array([9, 9, 9, 6, 2, 1.0]), np.array([0, 0, 0, 8, 1, 0.0])
    assert ssm.first_contact(t, gap, vx, vy) == (0.3, 10.0)
    order = np.array([4, 5, 3, 0, 2, 1])  # rows need not be sorted by time: the later contact first
    assert ssm.first_contact(t[order], gap[order], vx[order], vy[order]) == (0.3, 10.0)


def test_no_contact_is_empty():
    t, gap = np.arange(4.0), np.array([3.0, 0.01, 0.2, np.nan])
    got = ssm.first_contact(t, gap, np.ones(4), np.ones(4))
    assert math.isnan(got[0]) and math.isnan(got[1])


# ---- a run's tables -------------------------------------------------------------------------------

EGO_L, EGO_W = 4.0, 2.0


def run_tables(bike_y0: float, wall_x: float, beta_rad: float = 0.0) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The ego of the PET tests (along +x at 10 m/s, centre from x = -20.003), the crossing bicycle from
    ``bike_y0`` and a static square of side 2 at (wall_x, 0), as metrics.tables has them."""
    v = 10.0
    ts = pd.DataFrame({"t_s": T, "ego_cx_m": -20.003 + v * T, "ego_cy_m": 0.0, "ego_psi_rad": 0.0})
    ts = ts.assign(ego_beta_rad=0.0, ego_v_mps=v)
    bike = pd.DataFrame({"t_s": T, "actor": "b0", "kind": "bicycle", "x_m": 0.0, "y_m": bike_y0 + 5 * T})
    bike = bike.assign(heading_rad=math.pi / 2, vx_mps=0.0, vy_mps=5.0, length_m=2.0, width_m=1.0)
    wall = pd.DataFrame({"t_s": T, "actor": "wall", "kind": "static", "x_m": wall_x, "y_m": 0.0})
    wall = wall.assign(heading_rad=0.0, vx_mps=3.0, vy_mps=0.0, length_m=2.0, width_m=2.0)  # static: vx ignored
    ac = pd.concat([bike, wall], ignore_index=True)
    ego = ts.set_index("t_s").loc[ac["t_s"]]
    ego_poly = ssm.footprints(ego["ego_cx_m"], ego["ego_cy_m"], ego["ego_psi_rad"], EGO_L, EGO_W)
    act_poly = ssm.footprints(ac["x_m"], ac["y_m"], ac["heading_rad"], ac["length_m"], ac["width_m"])
    ac["gap_m"] = shapely.distance(ego_poly, act_poly)
    return ts, ac


def test_run_measures_ego_into_a_wall_bicycle_behind():
    # the ego's front (centre + 2) reaches the wall's face x = 31 at t = 4.9003 s; the bicycle crosses
    # 0.76 s after the ego left the crossing
    ts, ac = run_tables(bike_y0=-17.0185, wall_x=32.0)
    col, run = ssm.run_measures(ts, ac, EGO_L, EGO_W)
    assert col.shape == (len(ac),)
    t, wall = ac["t_s"].to_numpy(), (ac["actor"] == "wall").to_numpy()
    np.testing.assert_allclose(col[wall], np.maximum(4.9003 - t[wall], 0.0), atol=1e-9)  # at rest, not 3 m/s
    assert np.isnan(col[~wall]).all()  # their actual paths, at constant velocities, never touch
    assert run["min_ttc_s"] == 0.0
    assert run["pet_s"] == 0.0  # the wall: a collision
    assert run["t_first_contact_s"] == pytest.approx(4.91, abs=1e-9)  # the first tick at or after 4.9003 s
    assert run["impact_speed_mps"] == pytest.approx(10.0)  # relative to the wall at rest


def test_run_measures_bicycle_hit_wall_not_reached():
    # relative frame of ego and bicycle: [20.003 -+ 2.5] x [-10.0185 -+ 2], relative velocity (10, -5):
    # in contact for t in [1.7503, 2.2503]; the ego's front stops 27 m short of the wall at x = 59
    ts, ac = run_tables(bike_y0=-10.0185, wall_x=60.0)
    col, run = ssm.run_measures(ts, ac, EGO_L, EGO_W)
    t, bike = ac["t_s"].to_numpy(), (ac["actor"] == "b0").to_numpy()
    expected = np.where(t < 1.7503, 1.7503 - t, np.where(t <= 2.2503, 0.0, np.nan))
    np.testing.assert_allclose(col[bike], expected[bike], atol=1e-9)
    np.testing.assert_allclose(col[~bike], (59 + 18.003) / 10 - t[~bike], atol=1e-9)
    assert run["min_ttc_s"] == 0.0
    assert run["pet_s"] == 0.0  # the bicycle, hit; the wall's swept area never meets the ego's
    assert run["t_first_contact_s"] == pytest.approx(1.76, abs=1e-9)
    assert run["impact_speed_mps"] == pytest.approx(math.hypot(10, 5))


def test_run_measures_two_first_contacts_at_one_tick_give_the_larger_impact_speed():
    # the wall's face at x = -0.5 is reached at t = 1.7503 s, when the bicycle's contact begins: both first
    # touch at the tick of 1.76 s, the wall at 10 m/s, the bicycle at |(10, -5)| = 11.18 m/s
    ts, ac = run_tables(bike_y0=-10.0185, wall_x=0.5)
    _, run = ssm.run_measures(ts, ac, EGO_L, EGO_W)
    assert run["t_first_contact_s"] == pytest.approx(1.76, abs=1e-9)
    first = ac[ac["gap_m"] <= 0].groupby("actor")["t_s"].min()
    assert first.to_dict() == pytest.approx({"b0": 1.76, "wall": 1.76}, abs=1e-9)
    assert run["impact_speed_mps"] == pytest.approx(math.hypot(10, 5))


def test_run_measures_pet_without_contact():
    ts, ac = run_tables(bike_y0=-17.0185, wall_x=60.0)
    _, run = ssm.run_measures(ts, ac, EGO_L, EGO_W)
    assert run["pet_s"] == pytest.approx(3.01 - 2.25, abs=1e-9)
    assert run["min_ttc_s"] == pytest.approx((59 + 18.003) / 10 - 5.0, abs=1e-9)  # the wall at the last tick
    assert math.isnan(run["t_first_contact_s"]) and math.isnan(run["impact_speed_mps"])


def test_run_measures_static_polygons_for_pet():
    # the wall row is a square of side 2 at (32, 0) the ego runs into; its polygon, a 0.2 m square at
    # (32.9, 0), lies beyond the ego's last front position x = 31.997, so with it there is no conflict area
    ts, ac = run_tables(bike_y0=5.0, wall_x=32.0)
    assert ssm.run_measures(ts, ac, EGO_L, EGO_W)[1]["pet_s"] == 0.0
    shape = [(32.8, -0.1), (33.0, -0.1), (33.0, 0.1), (32.8, 0.1), (32.8, -0.1)]
    _, run = ssm.run_measures(ts, ac, EGO_L, EGO_W, static_shapes={"wall": shape})
    assert math.isnan(run["pet_s"])


def test_run_measures_ego_velocity_includes_side_slip():
    # a square of side 1 at (20, 2.5), beside the ego's strip |y| <= 1: heading straight the ego passes;
    # with a side slip of 0.1 rad its course climbs and its front edge meets the square's left face
    ts = pd.DataFrame({"t_s": [0.0], "ego_cx_m": [0.0], "ego_cy_m": [0.0], "ego_psi_rad": [0.0], "ego_v_mps": [10.0]})
    ac = pd.DataFrame({"t_s": [0.0], "actor": ["s"], "kind": ["static"], "x_m": [20.0], "y_m": [2.5]})
    ac = ac.assign(heading_rad=0.0, vx_mps=0.0, vy_mps=0.0, length_m=1.0, width_m=1.0, gap_m=10.0)
    straight, _ = ssm.run_measures(ts.assign(ego_beta_rad=0.0), ac, EGO_L, EGO_W)
    slipping, run = ssm.run_measures(ts.assign(ego_beta_rad=0.1), ac, EGO_L, EGO_W)
    assert np.isnan(straight[0])
    t_face = (19.5 - 2) / (10 * math.cos(0.1))  # front edge x = 2 reaches the face x = 19.5
    t_side = (2 - 1) / (10 * math.sin(0.1))  # upper edge y = 1 reaches the face y = 2 (earlier)
    assert t_side < t_face
    assert slipping[0] == pytest.approx(t_face, abs=1e-9)
    assert run["min_ttc_s"] == slipping[0]


def test_a_runs_measures_are_the_same_from_the_footprints_its_tables_built():
    """metrics.tables hands run_measures the footprints it built for the gaps (ego per tick, road users per
    row, the static obstacle's polygon): the TTC column and the run's measures are those run_measures
    computes on its own, for the baseline hitting static_obstacle's barrel (its polygon, through real SUMO)."""
    import tempfile
    from pathlib import Path

    from conftest import SCENARIOS

    from cosim import batch, metrics, scene, simulate
    from cosim.sumo_bridge import RunFiles, SumoBridge

    sc = batch.prepare(SCENARIOS / "static_obstacle.toml")
    with tempfile.TemporaryDirectory() as tmp:
        files = RunFiles(None, str(Path(tmp) / "log"), str(Path(tmp) / "rou"))
        rec = simulate.run(scene.build(sc), "hoclf", SumoBridge(), files)
    tab = metrics.tables(rec)
    p = rec.params
    ttc, run = ssm.run_measures(tab.timeseries, tab.actors, p.length_m, p.width_m, static_shapes=rec.static_shapes)
    assert rec.static_shapes and (tab.actors["kind"] == "static").any()
    np.testing.assert_array_equal(tab.actors["ttc_s"].to_numpy(), ttc)
    assert run.keys() == tab.measures.keys()
    assert all(run[k] == tab.measures[k] or (math.isnan(run[k]) and math.isnan(tab.measures[k])) for k in run)


def test_run_measures_without_road_users():
    ts, ac = run_tables(bike_y0=-17.0185, wall_x=60.0)
    col, run = ssm.run_measures(ts, ac.iloc[:0], EGO_L, EGO_W)
    assert col.shape == (0,)
    assert all(math.isnan(v) for v in run.values())
