"""Configuration: the vehicle, its limits, the controller gains, the disturbances and SUMO's options.

Every type here is a frozen dataclass that validates itself when constructed, so code that builds one
directly gets the same errors as a scenario file: :class:`ConfigError` names the field, what was got
and what was expected. The scenario loader adds the file and the table (``gains.cbf_a3: ...``).
Units are in the field names (SI throughout).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

G_MPS2 = 9.81  # gravitational acceleration [m/s^2]

CONTROLLERS = ("hoclf", "hoclf-hocbf", "hoclf-hocbf-brake")  # implemented in cosim.controller
TRACKING = ("sliding", "cross_track", "lookahead", "goal")  # the HOCLF targets of cosim.tracking
BARRIER_MODELS = ("moving", "static")
BARRIER_SHAPES = ("circle", "discs")  # cosim.constraints: the paper's circle, or disc covers of both footprints
ONCOMING_RULES = ("auto", "always", "when_free", "never")  # cosim.passing: when the oncoming lanes are drivable
PASS_RULES = ("auto", "on", "off")  # cosim.passing: shift the reference past a stopped obstacle
DISC_FORMS = ("squared", "distance", "cone")  # cosim.discs: h = |d|^2 - R^2, |d| - R, or the collision cone
TYRES = ("linear", "fiala")  # the plant's tyre models (cosim.tyres)


class ConfigError(ValueError):
    """An impossible configuration value: ``field`` names it, ``reason`` says what was expected."""

    def __init__(self, field: str, reason: str):
        super().__init__(f"{field}: {reason}")
        self.field = field
        self.reason = reason


def check_number(obj: object, name: str, *, low: float = 0.0, allow_low: bool = False, high: float = math.inf) -> None:
    """Field ``name`` of ``obj`` is a finite number above ``low`` (or equal, with ``allow_low``) and <= ``high``."""
    value = getattr(obj, name)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(name, f"expected a finite number, got {value!r}")
    if value < low or (value == low and not allow_low) or value > high:
        if low == 0.0 and high == math.inf:
            raise ConfigError(name, f"expected a {'non-negative' if allow_low else 'positive'} value, got {value}")
        lo = f"at least {low:g}" if allow_low else f"more than {low:g}"
        hi = f" and at most {high:g}" if high < math.inf else ""
        raise ConfigError(name, f"expected {lo}{hi}, got {value}")


def check_ranges(obj: object, ranges: dict[str, tuple[float, float]]) -> None:
    """Each field named in ``ranges`` lies in its documented ``(low, high)`` (both allowed)."""
    for name, (low, high) in ranges.items():
        check_number(obj, name, low=low, allow_low=True, high=high)


def check_choice(obj: object, name: str, choices: tuple[str, ...]) -> None:
    value = getattr(obj, name)
    if value not in choices:
        raise ConfigError(name, f"unknown value {value!r}, expected one of {', '.join(choices)}")


def check_positive_fields(obj: object, zero_ok: tuple[str, ...] = ()) -> None:
    """Every float field of dataclass ``obj`` is positive (non-negative for the names in ``zero_ok``)."""
    for f in dataclasses.fields(obj):  # type: ignore[arg-type]
        if f.type in ("float", float):
            check_number(obj, f.name, allow_low=f.name in zero_ok)


@dataclass(frozen=True)
class VehicleParams:
    """Passenger-car parameters.

    Dynamics: the mid-size passenger car of the MathWorks lane-keeping MPC example
    (m = 1575 kg, Iz = 2875 kg m^2, lf = 1.2 m, lr = 1.6 m, 19000 / 33000 N/rad per tyre, i.e.
    38000 / 66000 N/rad per axle). Footprint: CommonRoad vehicle 2 (BMW 320i), 4.508 m x 1.610 m.
    The front overhang splits the remaining length (4.508 - 2.8 m) evenly between front and rear.
    """

    mass_kg: float = 1575.0
    yaw_inertia_kgm2: float = 2875.0
    lf_m: float = 1.2  # CG to front axle
    lr_m: float = 1.6  # CG to rear axle
    cf_n_per_rad: float = 38000.0  # front axle cornering stiffness
    cr_n_per_rad: float = 66000.0  # rear axle cornering stiffness
    length_m: float = 4.508
    width_m: float = 1.610
    front_overhang_m: float = 0.854  # front axle to front bumper
    tyre: str = "fiala"  # the plant's tyres: fiala (saturating, the default) | linear (the paper's eq. 4)

    # documented ranges (README: Writing a scenario): a bicycle-sized car to a heavy truck; outside them
    # the single-track terms overflow or divide by zero
    RANGES = {
        "mass_kg": (100.0, 60000.0), "yaw_inertia_kgm2": (10.0, 1.0e6), "lf_m": (0.1, 10.0), "lr_m": (0.1, 10.0),
        "cf_n_per_rad": (1.0e3, 1.0e7), "cr_n_per_rad": (1.0e3, 1.0e7), "length_m": (0.5, 30.0),
        "width_m": (0.3, 3.5), "front_overhang_m": (0.0, 5.0),
    }  # fmt: skip

    def __post_init__(self) -> None:
        check_positive_fields(self, zero_ok=("front_overhang_m",))
        check_ranges(self, self.RANGES)
        check_choice(self, "tyre", TYRES)
        body = self.lf_m + self.lr_m + self.front_overhang_m  # front bumper to rear axle
        if body > self.length_m:
            raise ConfigError(
                "length_m",
                f"expected at least lf_m + lr_m + front_overhang_m = {body:g} (axles inside), got {self.length_m}",
            )

    # derived lengths: cached (the tick loop reads them every tick)
    @functools.cached_property
    def wheelbase_m(self) -> float:
        return self.lf_m + self.lr_m

    @functools.cached_property
    def cg_to_front_m(self) -> float:
        """Distance from the centre of gravity forward to the front bumper [m]."""
        return self.lf_m + self.front_overhang_m

    @functools.cached_property
    def cg_to_center_m(self) -> float:
        """Signed distance from the CG forward to the footprint centre [m] (negative: centre behind)."""
        return self.cg_to_front_m - 0.5 * self.length_m

    @functools.cached_property
    def cg_to_rear_m(self) -> float:
        """Distance from the CG back to the rear bumper [m]."""
        return self.length_m - self.cg_to_front_m

    @functools.cached_property
    def circumradius_m(self) -> float:
        """Radius of the smallest CG-centred circle that holds the footprint [m]."""
        return math.hypot(0.5 * self.length_m + abs(self.cg_to_center_m), 0.5 * self.width_m)


@dataclass(frozen=True)
class Limits:
    """What the tyres and actuators allow; every field can be set in a scenario's ``[limits]`` table.

    Steer angle: a passenger car's front wheels turn about 0.5-0.6 rad. Steer rate: a steering-wheel
    rate of about 700 deg/s through a 15:1 ratio gives 0.8 rad/s at the wheels. Deceleration: emergency
    braking on dry asphalt, about mu g. Friction: mu = 0.9 (dry asphalt); the lateral acceleration
    ``v (beta' + r)`` stays within ``mu g``.
    """

    steer_max_rad: float = 0.5
    steer_rate_max_radps: float = 0.8
    accel_max_mps2: float = 2.0
    decel_max_mps2: float = 8.0
    friction_mu: float = 0.9

    def __post_init__(self) -> None:
        check_positive_fields(self)
        check_number(self, "steer_max_rad", high=0.5 * math.pi)

    @property
    def lat_accel_max_mps2(self) -> float:
        return self.friction_mu * G_MPS2

    @property
    def decel_limit_mps2(self) -> float:
        """The deceleration the controller may ask [m/s^2]: ``decel_max_mps2``, at most what the road's
        friction gives (``mu g``; on ice, mu = 0.1, about 1 m/s^2)."""
        return min(self.decel_max_mps2, self.lat_accel_max_mps2)

    @property
    def accel_limit_mps2(self) -> float:
        """The acceleration the controller may ask [m/s^2]: ``accel_max_mps2``, at most ``mu g``."""
        return min(self.accel_max_mps2, self.lat_accel_max_mps2)


@dataclass(frozen=True)
class Gains:
    """Controller gains; every field can be set in a scenario's ``[gains]`` table.

    The class-K functions of eq. (19) and (24) are linear gains. For the barrier, ``a3 = p1 + p2`` and
    ``a4 = p1 p2`` of the cascaded form ``psi1 = h' + p1 h``; a3 = 3, a4 = 2.25 puts both roots at 1.5 1/s.
    For the cross-track HOCLF, ``V'' + a1 V' + a2 V = 2 e'^2 + 2 e (e'' + a1 e' + a2/2 e)``: the error
    dynamics are ``e'' + a1 e' + a2/2 e``, so a1 = 2 w and a2 = 2 w^2 would make them critically damped at
    w; the defaults (a1 = 6, a2 = 4) give ``e'' + 6 e' + 2 e``, overdamped (roots -0.35 and -5.65 1/s).
    """

    clf_a1: float = 6.0  # [1/s]
    clf_a2: float = 4.0  # [1/s^2]
    cbf_a3: float = 3.0  # [1/s]
    cbf_a4: float = 2.25  # [1/s^2]
    slack_weight: float = 1.0e4  # q of eq. (25) [rad^2 per slack^2]
    barrier_margin_m: float = 0.5  # added to the footprint circumradii for the barrier radius
    barrier_radius_m: float = 0.0  # > 0 overrides the radius computed from the footprints
    sensing_range_m: float = 40.0  # road users farther from the ego get no barrier
    sliding_lambda: float = 1.0  # [1/s] tracking = "sliding": the error decays as exp(-lambda t) on sigma = 0
    sliding_rate: float = 2.0  # [1/s] c of V' + c V <= slack for tracking = "sliding"
    barrier_model: str = "moving"  # moving: obstacle velocity and acceleration from SUMO; static: frozen
    barrier_shape: str = "circle"  # circle: one per road user about the ego's CG (eq. 20); discs: disc covers
    relaxation_penalty: float = 1.0e6  # weight of each barrier slack in the relaxed QP
    # a disc pair whose road-user disc is behind the ego's and catches up with it gets no row; for the circle,
    # with the braking controller only: a road user whose centre is behind the ego's CG and catches up
    overtakers_exempt: bool = True
    disc_barrier: str = "squared"  # discs only: h = |d|^2 - R^2 (the paper's form) | distance: h = |d| - R | cone
    # hoclf-hocbf-brake only
    accel_weight: float = 0.01  # w_a [rad^2 per (m/s^2)^2]: 1 m/s^2 costs as much as 0.1 rad of steer
    speed_clf_gain: float = 1.0  # c_v [1/s]
    speed_slack_weight: float = 1.0  # q_v
    road_margin_m: float = 0.3  # kept between the footprint's side and the drivable edge
    kinematic_below_mps: float = 3.0  # below this speed the kinematic single-track model runs
    # lane use and passing (cosim.passing; "auto": when_free and on with discs, always and off with the circle)
    oncoming_lane: str = "auto"  # always | when_free (no road user in the oncoming lanes ahead) | never | auto
    pass_stopped: str = "auto"  # on: shift the reference sideways past a stopped obstacle on the path | off | auto
    yield_on_turns: bool = True  # stop before a turn of the path for a road user on its inside (cosim.passing)
    # speed target through curves (cosim.passing): v^2 kappa at most this on the path ahead; 0: off
    turn_lat_accel_mps2: float = 3.0

    # documented ranges of the lengths (README: Writing a scenario); beyond them squares overflow
    RANGES = {"barrier_margin_m": (0.0, 10.0), "barrier_radius_m": (0.0, 100.0), "sensing_range_m": (1.0, 1000.0),
              "road_margin_m": (0.0, 5.0)}  # fmt: skip

    def __post_init__(self) -> None:
        zero_ok = ("barrier_margin_m", "barrier_radius_m", "road_margin_m", "accel_weight", "turn_lat_accel_mps2")
        check_positive_fields(self, zero_ok=zero_ok)
        check_ranges(self, self.RANGES)
        check_choice(self, "barrier_model", BARRIER_MODELS)
        check_choice(self, "barrier_shape", BARRIER_SHAPES)
        check_choice(self, "oncoming_lane", ONCOMING_RULES)
        check_choice(self, "pass_stopped", PASS_RULES)
        check_choice(self, "disc_barrier", DISC_FORMS)
        if self.barrier_shape == "discs" and self.barrier_radius_m > 0:
            raise ConfigError("barrier_radius_m", 'sets the circle\'s radius; with barrier_shape = "discs" leave it 0')
        if self.barrier_shape != "discs" and self.disc_barrier != "squared":
            raise ConfigError(
                "disc_barrier", f'{self.disc_barrier!r} is a form of disc pairs: it needs barrier_shape = "discs"'
            )
        # below it the dynamic model's 1/v terms are too stiff for RK4 at a 0.01 s tick
        check_number(self, "kinematic_below_mps", low=0.5, allow_low=True)


@dataclass(frozen=True)
class Robustness:
    """Seeded disturbances (all off by default)."""

    actuation_delay_s: float = 0.0  # commands take effect this much later: a whole number of ticks (loader)
    position_noise_m: float = 0.0  # std. dev. of Gaussian noise on each road user's position as sensed
    velocity_noise_mps: float = 0.0  # std. dev. of Gaussian noise on each road user's velocity as sensed
    seed: int = 1

    def __post_init__(self) -> None:
        check_positive_fields(self, zero_ok=("actuation_delay_s", "position_noise_m", "velocity_noise_mps"))
        check_number(self, "actuation_delay_s", allow_low=True, high=1.0)
        if self.seed < 0:
            raise ConfigError("seed", f"expected a non-negative integer, got {self.seed}")


@dataclass(frozen=True)
class SumoOptions:
    """SUMO options a scenario may set (``[sumo]``)."""

    lateral_resolution_m: float = 0.0  # > 0 turns SUMO's sublane model on (gradual lateral moves); 0: off
    lanechange_duration_s: float = 0.0  # > 0: lane changes take this long (continuous model); 0: instant
    ssm_device: bool = False  # SUMO's own SSM device on the ego: ssm.xml in the run folder (lane-based TTC, PET)

    def __post_init__(self) -> None:
        check_positive_fields(self, zero_ok=("lateral_resolution_m", "lanechange_duration_s"))
        if self.lateral_resolution_m > 0:  # finer than 0.1 m makes SUMO's step many times slower
            check_number(self, "lateral_resolution_m", low=0.1, allow_low=True, high=2.0)
        check_number(self, "lanechange_duration_s", allow_low=True, high=60.0)
        if self.lateral_resolution_m > 0 and self.lanechange_duration_s > 0:
            raise ConfigError(
                "lanechange_duration_s", "SUMO takes either the sublane model (lateral_resolution_m) or this, not both"
            )

    def arguments(self) -> tuple[str, ...]:
        """SUMO command-line arguments for these options."""
        args: tuple[str, ...] = ()
        if self.lateral_resolution_m > 0:
            args += ("--lateral-resolution", repr(self.lateral_resolution_m))
        if self.lanechange_duration_s > 0:
            args += ("--lanechange.duration", repr(self.lanechange_duration_s))
        return args
