"""Config types validate themselves: code that builds them gets the same clear errors as a scenario file."""

from __future__ import annotations

import math
import re

import pytest

from cosim.config import CONTROLLERS, ConfigError, Gains, Limits, Robustness, SumoOptions, VehicleParams
from cosim.controller import DESIGNS

BAD = [
    (Gains, {"cbf_a3": -1.0}, "cbf_a3: expected a positive value, got -1.0"),
    (Gains, {"slack_weight": 0.0}, "slack_weight: expected a positive value"),
    (Gains, {"barrier_shape": "ellipse"}, "barrier_shape: unknown value 'ellipse', expected one of circle, discs"),
    (Gains, {"barrier_radius_m": 3.0, "barrier_shape": "discs"}, "barrier_radius_m: sets the circle's radius"),
    (Gains, {"barrier_margin_m": -0.1}, "barrier_margin_m: expected a non-negative value"),
    (Gains, {"barrier_model": "frozen"}, "barrier_model: unknown value 'frozen', expected one of moving, static"),
    (Gains, {"kinematic_below_mps": 0.1}, "kinematic_below_mps: expected at least 0.5, got 0.1"),
    (Gains, {"kinematic_below_mps": 0.4999}, "kinematic_below_mps: expected at least 0.5, got 0.4999"),
    (Gains, {"disc_barrier": "distance"}, "disc_barrier: 'distance' is a form of disc pairs: it needs barrier_shape"),
    (Robustness, {"seed": -1}, "seed: expected a non-negative integer, got -1"),
    (Gains, {"clf_a1": math.nan}, "clf_a1: expected a finite number"),
    (Gains, {"cbf_a4": math.inf}, "cbf_a4: expected a finite number"),
    (Limits, {"friction_mu": 0.0}, "friction_mu: expected a positive value"),
    (Limits, {"steer_max_rad": 2.0}, "steer_max_rad: expected more than 0 and at most 1.5708, got 2.0"),
    (Limits, {"decel_max_mps2": -8.0}, "decel_max_mps2: expected a positive value"),
    (VehicleParams, {"mass_kg": -1575.0}, "mass_kg: expected a positive value"),
    (VehicleParams, {"length_m": 3.0}, "length_m: expected at least lf_m + lr_m + front_overhang_m = 3.654"),
    (VehicleParams, {"cf_n_per_rad": "38000"}, "cf_n_per_rad: expected a finite number, got '38000'"),
    (Robustness, {"seed": -1}, "seed: expected a non-negative integer"),
    (Robustness, {"position_noise_m": -0.1}, "position_noise_m: expected a non-negative value"),
    (SumoOptions, {"lateral_resolution_m": -0.2}, "lateral_resolution_m: expected a non-negative value"),
]


@pytest.mark.parametrize(("cls", "kwargs", "message"), BAD, ids=[f"{c.__name__}-{next(iter(k))}" for c, k, _ in BAD])
def test_impossible_values_raise_a_clear_error(cls, kwargs, message):
    with pytest.raises(ConfigError, match="^" + re.escape(message)) as info:
        cls(**kwargs)
    assert info.value.field == next(iter(kwargs))


def test_defaults_are_valid_and_physical():
    p, lim = VehicleParams(), Limits()
    assert p.wheelbase_m == pytest.approx(2.8)
    assert p.cg_to_front_m + p.cg_to_rear_m == pytest.approx(p.length_m)
    assert p.circumradius_m >= math.hypot(p.length_m / 2, p.width_m / 2)
    assert lim.lat_accel_max_mps2 == pytest.approx(0.9 * 9.81)
    assert Gains().cbf_a3 ** 2 >= 4 * Gains().cbf_a4  # both class-K roots real
    assert SumoOptions().arguments() == ()
    assert SumoOptions(lateral_resolution_m=0.2).arguments() == ("--lateral-resolution", "0.2")


def test_every_controller_name_has_a_design():
    assert tuple(DESIGNS) == CONTROLLERS
    assert [d.accel_input for d in DESIGNS.values()] == [False, False, True]


def test_the_boundary_values_of_a_range_are_valid():
    """The lowest documented values: a seed of 0 and a kinematic threshold of exactly 0.5 m/s."""
    assert Robustness(seed=0).seed == 0
    assert Gains(kinematic_below_mps=0.5).kinematic_below_mps == 0.5
