"""Scenario files: TOML in, frozen dataclasses out, every mistake reported with its file and field.

A scenario (see README.md, "Writing a scenario") has top-level keys and tables::

    name = "dynamic_obstacle"          # optional, defaults to the file name
    description = "..."                # optional
    network = "urban_straight"         # a folder of networks/ (next to the scenarios folder, or ./networks)
    duration_s = 8.0                   # simulated time [s]
    dt_s = 0.01                        # tick [s], also SUMO's step length
    controllers = ["hoclf", "hoclf-hocbf"]
    seed = 42                          # SUMO's random seed (optional)
    [ego]        route, lane, depart_pos_m, speed_mps, lateral_offset_m, heading_offset_deg
    [reference]  tracking, lookahead_m, lane_change = {start_m, length_m, to_lane}, goal = {edge, lane, pos_m, lat_m}
    [gains]      any field of cosim.config.Gains
    [[obstacles]] static circular obstacles: id, edge, lane, pos_m, lat_m, radius_m
    [[actors]]   SUMO road users: id, vclass, route, lane, depart_pos_m, depart_s, speed_mps, depart_lat_m
    [[actors.script]] steps of the actor above: one trigger, one or more actions (see ScriptStep)
    [sumo]       lateral_resolution_m (SUMO's sublane model; 0 = off), lanechange_duration_s
    [limits]     any field of cosim.config.Limits (steer angle and rate, acceleration, friction)
    [robustness] actuation_delay_s, position_noise_m, velocity_noise_mps, seed
    [vehicle]    any field of cosim.config.VehicleParams (mass, inertia, axles, stiffnesses, footprint, tyre)

Unknown keys are rejected. Lengths are metres, speeds metres per second, times seconds. Every type
checks its own values when constructed (:class:`cosim.config.ConfigError`); the loader adds the file and
the table to the message. What needs the network (edges, lanes, routes) is checked by the loader.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import sys
import types
import typing
import weakref
from dataclasses import dataclass, field
from pathlib import Path

from cosim import tomlfile
from cosim.config import (
    CONTROLLERS,
    TRACKING,
    ConfigError,
    Gains,
    Limits,
    Robustness,
    SumoOptions,
    VehicleParams,
    check_choice,
    check_number,
)
from cosim.errors import InputError
from cosim.frames import center_from_front
from cosim.meet import ActorMotion, EgoMotion, MeetError, Meeting, MeetSpec, solve
from cosim.network import Network, find_network, lane_position, load_network, route_lanes, route_polyline
from cosim.overrides import Override, PathError
from cosim.overrides import apply as apply_overrides
from cosim.reference import ReferencePath, blend

# documented ranges of what a scenario may set (README: Writing a scenario)
DT_RANGE_S = (0.001, 0.1)  # SUMO's 1 ms grid; above 0.1 s the discrete-time barrier conditions are too coarse
MAX_DURATION_S = 3600.0
EGO_SPEED_RANGE_MPS = (0.5, 50.0)  # below it the single-track model's 1/v terms are stiff; 50 m/s = 180 km/h
MAX_ACTOR_SPEED_MPS = 50.0
MAX_HEADING_OFFSET_DEG = 45.0
MAX_NAME_LENGTH = 100
MAX_OBSTACLE_RADIUS_M = 5.0
EGO_ID = "ego"  # the ego's SUMO vehicle id (cosim.sumo_bridge.EGO): no actor or obstacle may take it
MAX_LATERAL_M = 50.0  # a static obstacle or goal point beside its lane: at most this far from its centre
CURVE_WINDOW_M = 5.0  # the route's curvature is measured over this much arc length
# SUMO's default footprint of each vehicle class a scenario may use (length, width) [m]
VCLASS_SIZE_M = {"bicycle": (1.6, 0.65), "passenger": (5.0, 1.8)}
NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")  # folder names and SUMO ids alike


def check_name(obj: object, name: str, what: str) -> None:
    """A name usable as a folder and as a SUMO id: letters, digits, '_', '.', '-', at most 100 characters."""
    value = getattr(obj, name)
    if not isinstance(value, str) or not NAME_RE.fullmatch(value) or len(value) > MAX_NAME_LENGTH:
        raise ConfigError(
            name, f"expected letters, digits, '_', '.', '-' ({what}, at most {MAX_NAME_LENGTH}), got {value!r}"
        )


@dataclass(frozen=True)
class EgoSpec:
    route: tuple[str, ...]  # SUMO edge ids
    lane: int  # lane index on the first edge
    depart_pos_m: float | None  # front bumper's position along that lane; None (omitted): an actor's meet places it
    speed_mps: float
    lateral_offset_m: float = 0.0  # start offset to the left of the lane centre
    heading_offset_deg: float = 0.0  # start heading relative to the lane, counter-clockwise

    def __post_init__(self) -> None:
        check_number(self, "speed_mps", low=EGO_SPEED_RANGE_MPS[0], allow_low=True, high=EGO_SPEED_RANGE_MPS[1])
        check_number(
            self, "heading_offset_deg", low=-MAX_HEADING_OFFSET_DEG, allow_low=True, high=MAX_HEADING_OFFSET_DEG
        )

    def start_front(self, net) -> tuple[float, float, float]:
        """The ego's front bumper at its start in ``net`` (a sumolib net): x, y [m] and heading [rad], with
        the lateral and heading offsets (``depart_pos_m`` must be set: after the loader's meetings it is)."""
        xf, yf, yaw = lane_position(net, self.route[0], self.lane, self.depart_pos_m, self.lateral_offset_m)
        return xf, yf, yaw + math.radians(self.heading_offset_deg)


@dataclass(frozen=True)
class LaneChange:
    start_m: float  # arc length along the route where the change begins
    length_m: float  # arc length over which it blends to the other lane
    to_lane: int  # lane index of the target lane (on every edge of the route)

    def __post_init__(self) -> None:
        check_number(self, "length_m")
        check_number(self, "start_m", allow_low=True)


@dataclass(frozen=True)
class LanePoint:
    edge: str
    lane: int
    pos_m: float  # along the lane
    lat_m: float = 0.0  # to the left of the lane centre

    def __post_init__(self) -> None:
        check_number(self, "lat_m", low=-MAX_LATERAL_M, allow_low=True, high=MAX_LATERAL_M)


@dataclass(frozen=True)
class ReferenceSpec:
    tracking: str = "sliding"  # sliding | cross_track | lookahead | goal
    lookahead_m: float = 5.0  # for tracking = "lookahead"
    lane_change: LaneChange | None = None
    goal: LanePoint | None = None  # for tracking = "goal"; the run ends on reaching it
    goal_tolerance_m: float = 0.5

    def __post_init__(self) -> None:
        check_choice(self, "tracking", TRACKING)
        if self.tracking == "goal" and self.goal is None:
            raise ConfigError("goal", 'missing required key (tracking = "goal" needs a goal)')
        check_number(self, "lookahead_m")
        check_number(self, "goal_tolerance_m")


@dataclass(frozen=True)
class ObstacleSpec:
    """A static circular obstacle, added to SUMO as a polygon."""

    id: str
    edge: str
    lane: int
    pos_m: float
    radius_m: float
    lat_m: float = 0.0

    def __post_init__(self) -> None:
        check_name(self, "id", "a SUMO id")
        if self.id == EGO_ID:  # its rows in actors.csv would read as the ego's
            raise ConfigError("id", f"{EGO_ID!r} is the reserved id of the ego vehicle")
        check_number(self, "radius_m", high=MAX_OBSTACLE_RADIUS_M)
        check_number(self, "lat_m", low=-MAX_LATERAL_M, allow_low=True, high=MAX_LATERAL_M)


TRIGGERS = ("at_s", "ego_distance_m", "ego_time_to_conflict_s")
ACTIONS = ("speed_mode", "speed_mps", "lane", "route")


@dataclass(frozen=True)
class ScriptStep:
    """One step of an actor's crash script: fired once, the first tick its trigger holds.

    Triggers (exactly one): ``at_s`` (time), ``ego_distance_m`` (ego CG to actor centre at most this),
    ``ego_time_to_conflict_s`` (the ego reaches the crossing of its reference path and the actor's route
    within this time at its speed). Actions (at least one): ``speed_mode`` (SUMO's bit set, e.g. 0x17 =
    23 ignores right of way), ``speed_mps`` (hold this speed; negative hands speed back to SUMO),
    ``lane`` (change to this lane index over ``lane_change_duration_s``), ``route`` (new edges).
    """

    at_s: float | None = None
    ego_distance_m: float | None = None
    ego_time_to_conflict_s: float | None = None
    speed_mode: int | None = None
    speed_mps: float | None = None
    lane: int | None = None
    lane_change_duration_s: float = 2.0
    route: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        trig = [t for t in TRIGGERS if getattr(self, t) is not None]
        if len(trig) != 1:
            raise ConfigError("", f"expected exactly one trigger of {', '.join(TRIGGERS)}, got {len(trig)}")
        check_number(self, trig[0], allow_low=True)
        if all(getattr(self, x) is None for x in ACTIONS):
            raise ConfigError("", f"expected at least one action of {', '.join(ACTIONS)}")
        check_number(self, "lane_change_duration_s", allow_low=True, high=MAX_DURATION_S)
        if self.speed_mode is not None and not 0 <= self.speed_mode < 256:
            raise ConfigError("speed_mode", f"expected a bit set 0..255, got {self.speed_mode}")
        if self.speed_mps is not None and self.speed_mps > MAX_ACTOR_SPEED_MPS:
            raise ConfigError(
                "speed_mps", f"expected at most {MAX_ACTOR_SPEED_MPS:g} (negative: SUMO's own), got {self.speed_mps}"
            )
        if self.route is not None and not self.route:
            raise ConfigError("route", "expected at least one edge")


VCLASSES = ("bicycle", "passenger")  # SUMO vehicle classes an actor may have
EGO_VCLASS = "passenger"  # the ego's class: its lanes and the connections its reference path takes


@dataclass(frozen=True)
class ActorSpec:
    id: str
    route: tuple[str, ...]
    lane: int
    depart_pos_m: float | None  # front bumper; None (omitted): placed by ``meet``
    speed_mps: float  # the actor's desired (and departure) speed
    vclass: str = "bicycle"  # bicycle | passenger
    depart_s: float = 0.0
    depart_lat_m: float | None = None  # left of the lane centre; default: bicycles keep right, others centre
    accel_mps2: float | None = None  # SUMO's maximum acceleration (vType accel); default: the vClass's
    depart_speed_mps: float | None = None  # default: speed_mps
    script: tuple[ScriptStep, ...] = ()  # [[actors.script]] tables
    meet: MeetSpec | None = None  # instead of depart_pos_m: when and where it meets the ego (cosim.meet)
    # the meeting the loader resolved (depart_pos_m, depart_s, depart_lat_m are then its values); not a TOML key
    meeting: Meeting | None = field(default=None, metadata={"toml": False})

    def __post_init__(self) -> None:
        check_name(self, "id", "a SUMO id")
        if self.meeting is None and (self.depart_pos_m is None) == (self.meet is None):
            raise ConfigError("depart_pos_m", "expected exactly one of depart_pos_m and meet")
        if self.meet is not None and self.meeting is None:
            if self.depart_speed_mps is not None:
                raise ConfigError("depart_speed_mps", "meet needs the actor at speed_mps from its departure: omit it")
            if self.depart_s != 0.0:
                raise ConfigError("depart_s", "meet sets the departure: omit it")
        if self.id == EGO_ID:
            raise ConfigError("id", f"{EGO_ID!r} is the reserved id of the ego vehicle")
        if self.vclass not in VCLASSES:
            raise ConfigError("vclass", f"unknown vclass {self.vclass!r}, expected one of {', '.join(VCLASSES)}")
        check_number(self, "speed_mps", high=MAX_ACTOR_SPEED_MPS)
        check_number(self, "depart_s", allow_low=True, high=MAX_DURATION_S)
        if self.depart_speed_mps is not None:
            check_number(self, "depart_speed_mps", allow_low=True, high=MAX_ACTOR_SPEED_MPS)
        if self.accel_mps2 is not None:
            check_number(self, "accel_mps2", high=10.0)


@dataclass(frozen=True)
class Scenario:
    name: str
    path: Path
    network: Network
    duration_s: float
    dt_s: float
    controllers: tuple[str, ...]
    ego: EgoSpec
    reference: ReferenceSpec = field(default_factory=ReferenceSpec)
    gains: Gains = field(default_factory=Gains)
    obstacles: tuple[ObstacleSpec, ...] = ()
    actors: tuple[ActorSpec, ...] = ()
    sumo: SumoOptions = field(default_factory=SumoOptions)
    limits: Limits = field(default_factory=Limits)
    robustness: Robustness = field(default_factory=Robustness)
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    description: str = ""
    seed: int = 42
    overrides: tuple[Override, ...] = field(default=(), compare=False)  # --set (path, value), not from TOML

    def __post_init__(self) -> None:
        check_name(self, "name", "a folder name")
        if self.ego.depart_pos_m is None and not any(a.meet is not None for a in self.actors):
            raise ConfigError("ego.depart_pos_m", "missing required key (only an actor's meet may place the ego)")
        check_number(self, "dt_s", low=DT_RANGE_S[0], allow_low=True, high=DT_RANGE_S[1])
        if abs(self.dt_s * 1000.0 - round(self.dt_s * 1000.0)) > 1e-6:
            raise ConfigError("dt_s", f"expected a whole number of ms (SUMO's time resolution), got {self.dt_s}")
        if not 0 <= self.seed < 2**31:
            raise ConfigError("seed", f"expected 0 .. 2^31 - 1, got {self.seed}")
        check_number(self, "duration_s", high=MAX_DURATION_S)
        if self.duration_s < self.dt_s:
            raise ConfigError("duration_s", f"expected at least dt_s = {self.dt_s}, got {self.duration_s}")
        if not self.controllers:
            raise ConfigError("controllers", f"expected at least one of {', '.join(CONTROLLERS)}")
        for i, c in enumerate(self.controllers):
            if c not in CONTROLLERS:
                raise ConfigError(
                    f"controllers[{i}]", f"unknown controller {c!r}, expected one of {', '.join(CONTROLLERS)}"
                )
            if c in self.controllers[:i]:  # both runs would write into one folder
                raise ConfigError(f"controllers[{i}]", f"{c!r} is listed twice")
        ids = [a.id for a in self.actors] + [o.id for o in self.obstacles]
        for i, o in enumerate(self.obstacles):
            if ids.count(o.id) > 1:
                raise ConfigError(f"obstacles[{i}].id", f"{o.id!r} is used twice")
        for i, a in enumerate(self.actors):
            if ids.count(a.id) > 1:
                raise ConfigError(f"actors[{i}].id", f"{a.id!r} is used twice")
            if a.depart_s > self.duration_s:
                raise ConfigError(
                    f"actors[{i}].depart_s", f"expected at most duration_s = {self.duration_s}, got {a.depart_s}"
                )
            if a.depart_s > self.duration_s - self.dt_s + 1e-9:  # SUMO inserts it at a step no tick sees
                raise ConfigError(f"actors[{i}].depart_s", f"{a.depart_s:g} s departs after the run's last tick "
                                  f"({self.duration_s - self.dt_s:g} s): the actor would never be seen")  # fmt: skip
            if any(st.lane is not None for st in a.script) and not (
                self.sumo.lanechange_duration_s > 0 or self.sumo.lateral_resolution_m > 0
            ):
                j = next(j for j, st in enumerate(a.script) if st.lane is not None)
                raise ConfigError(f"actors[{i}].script[{j}].lane", "SUMO changes lanes in one step by default: "
                                  "a jump of a lane width; set [sumo] lanechange_duration_s (e.g. 1.5) or "
                                  "lateral_resolution_m")  # fmt: skip
        ticks = self.robustness.actuation_delay_s / self.dt_s
        if abs(ticks - round(ticks)) > 1e-6:
            raise ConfigError("robustness.actuation_delay_s", f"expected a whole number of ticks of dt_s = "
                              f"{self.dt_s:g} s, got {self.robustness.actuation_delay_s:g} s")  # fmt: skip
        self._check_barrier_radius()

    def _check_barrier_radius(self) -> None:
        """A fixed barrier radius must still cover both footprints, or h >= 0 no longer means no contact."""
        r = self.gains.barrier_radius_m
        if r <= 0:
            return
        others = [0.5 * math.hypot(*VCLASS_SIZE_M[a.vclass]) for a in self.actors] + [
            o.radius_m for o in self.obstacles
        ]
        need = self.vehicle.circumradius_m + max(others, default=0.0)
        if r < need:
            raise ConfigError(
                "gains.barrier_radius_m",
                f"expected at least {need:.2f} (the ego's circumradius plus the largest road user's), got {r}",
            )

    @property
    def ticks(self) -> int:
        return int(round(self.duration_s / self.dt_s))


# --- generic TOML table -> frozen dataclass, with errors naming the field -------------------------


def _type_name(tp: object) -> str:
    return getattr(tp, "__name__", str(tp))


def _convert(value: object, tp: object, where: str, src: Path) -> object:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return _convert(value, args[0], where, src)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise InputError(f"{src}: {where}: expected a table, got {value!r}")
        return _build(tp, value, where, src)  # type: ignore[arg-type]
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, list):
            raise InputError(f"{src}: {where}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{where}[{i}]", src) for i, v in enumerate(value))
        if len(value) != len(args):
            raise InputError(f"{src}: {where}: expected {len(args)} values, got {len(value)}")
        return tuple(_convert(v, a, f"{where}[{i}]", src) for i, (v, a) in enumerate(zip(value, args, strict=True)))
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{src}: {where}: expected a number, got {value!r}")
        try:
            number = float(value)
        except OverflowError:
            raise InputError(
                f"{src}: {where}: expected a finite number, got an integer too large for a float"
            ) from None
        if not math.isfinite(number):
            raise InputError(f"{src}: {where}: expected a finite number, got {value!r}")
        if 0.0 < abs(number) < sys.float_info.min:  # SUMO's number parser rejects subnormal numbers
            raise InputError(
                f"{src}: {where}: expected 0 or at least {sys.float_info.min:g} in magnitude, got {number!r}"
            )
        return number
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{src}: {where}: expected an integer, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise InputError(f"{src}: {where}: expected a string, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise InputError(f"{src}: {where}: expected true or false, got {value!r}")
        return value
    raise TypeError(f"unsupported field type {_type_name(tp)} at {where}")


def _optional(tp: object) -> bool:
    return typing.get_origin(tp) in (typing.Union, types.UnionType) and type(None) in typing.get_args(tp)


class _TomlField(typing.NamedTuple):
    name: str
    type: object  # the resolved annotation
    omitted: str  # what a table without the key gives: "default", "none" (``X | None``) or "required"


@functools.cache
def _toml_fields(cls: type) -> tuple[_TomlField, ...]:
    """The fields of dataclass ``cls`` that TOML sets, once per class: ``typing.get_type_hints`` evaluates
    every annotation string on each call, and a sweep check builds every table of every variant."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        if not f.metadata.get("toml", True):
            continue
        tp, no_default = hints[f.name], f.default is dataclasses.MISSING
        if _optional(tp) and no_default:
            omitted = "none"  # ``X | None`` without a default: may be omitted (the type says when)
        elif no_default and f.default_factory is dataclasses.MISSING:
            omitted = "required"
        else:
            omitted = "default"
        out.append(_TomlField(f.name, tp, omitted))
    return tuple(out)


def _build(cls: type, table: dict, where: str, src: Path, extra: dict | None = None) -> object:
    """An instance of dataclass ``cls`` from a TOML table; ``extra`` supplies fields not read from TOML."""
    extra = extra or {}
    fields = [f for f in _toml_fields(cls) if f.name not in extra]
    names = {f.name for f in fields}
    prefix = f"{where}." if where else ""
    for key in table:
        if key not in names:
            raise InputError(f"{src}: {prefix}{key}: unknown key (expected one of: {', '.join(sorted(names))})")
    kwargs = {}
    for f in fields:
        if f.name in table:
            kwargs[f.name] = _convert(table[f.name], f.type, prefix + f.name, src)
        elif f.omitted == "none":
            kwargs[f.name] = None
        elif f.omitted == "required":
            raise InputError(f"{src}: {prefix}{f.name}: missing required key")
    try:
        return cls(**kwargs, **extra)
    except ConfigError as e:  # the type's own check: add the file and where the table sits
        where_field = ".".join(x for x in (where, e.field) if x)
        raise InputError(f"{src}: {where_field}: {e.reason}") from None


# --- loading ---------------------------------------------------------------------------------------


def _network_search(src: Path, networks: Path | None = None) -> list[Path]:
    """Where the network folder of scenario file ``src`` is looked for, in order: ``networks`` where given
    (a sweep's variants: its base scenario's networks folder, wherever ``--out`` puts them), a
    ``networks/`` folder beside each folder above the file (``scenarios/x.toml`` -> ``networks/``; a
    sweep's ``results/sweeps/s/variants/v0000.toml`` -> the project's ``networks/``), then ``./networks``."""
    folders = [p / "networks" for p in src.resolve().parents][1:]  # the file's own folder holds no networks/
    cwd = Path.cwd() / "networks"
    first = [networks] if networks is not None else []
    return [*first, *folders, *([cwd] if cwd not in folders else [])]


def read_raw(path: str | Path) -> dict:
    """The TOML table of a scenario file, not yet validated; raises :class:`InputError` naming the file."""
    return tomlfile.read(path, "scenario file")


def load(
    path: str | Path, overrides: tuple[Override, ...] | list[Override] = (), networks: Path | None = None
) -> Scenario:
    """Read and validate a scenario file, with ``overrides`` (dotted path, value) set first
    (:mod:`cosim.overrides`); raises :class:`InputError` naming the file and the field. ``networks``: the
    folder its network is looked for in first (:func:`_network_search`)."""
    src = Path(path)
    return from_raw(read_overridden(src, overrides), src, tuple(overrides), networks)


def read_overridden(src: Path, overrides: tuple[Override, ...] | list[Override] = ()) -> dict:
    """The TOML table of a scenario file with ``overrides`` set, not yet validated; a bad path is an
    :class:`InputError` naming the file and the ``--set``."""
    raw = read_raw(src)
    for p, v in overrides:
        try:
            raw = apply_overrides(raw, [(p, v)])
        except PathError as e:
            raise InputError(f"{src}: --set {p}={tomlfile.value(v)}: {e}") from None
    return raw


def from_raw(raw: dict, src: Path, overrides: tuple[Override, ...] = (), networks: Path | None = None) -> Scenario:
    """Validate the TOML table ``raw`` of a scenario read from (or written to) ``src``: the network is
    looked for in ``networks``, then from ``src`` (:func:`_network_search`); errors name ``src`` and the
    field."""
    raw = dict(raw)
    if "base" in raw and "network" not in raw:
        raise InputError(f"{src}: a sweep file (it has a base), not a scenario file: cosim sweep runs it")
    raw.setdefault("name", src.stem)
    if "network" in raw and not isinstance(raw["network"], str):
        raise InputError(f"{src}: network: expected a string, got {raw['network']!r}")
    net_name = raw.pop("network", None)
    if net_name is None:
        raise InputError(f"{src}: network: missing required key")
    if not NAME_RE.fullmatch(net_name) or len(net_name) > MAX_NAME_LENGTH:  # no paths: only networks/ folders
        raise InputError(f"{src}: network: expected the name of a folder of networks/, got {net_name!r}")
    network = find_network(net_name, _network_search(src, networks))
    if network is None:
        raise InputError(
            f"{src}: network: no network folder {net_name!r} in a networks/ folder above it or in ./networks"
        )
    sc = _build(Scenario, raw, "", src, extra={"path": src, "network": network, "overrides": overrides})
    return _check_network(sc)


def _check_network(sc: Scenario) -> Scenario:
    """What needs the network: edges, lanes, positions, routes, lane classes, the route's curves; and the
    actors' meetings (:func:`resolve_meetings`). Returns the scenario with its meetings resolved."""
    src = sc.path
    stale = sc.network.is_stale()
    if stale and not sc.network.sources():
        raise InputError(f"{src}: network: {sc.network.folder} has neither sources nor a built net")
    if stale:
        return sc  # built (and loaded again) by the runner; a failed build is reported there
    try:
        net = load_network(sc.network.net_file).net
    except InputError:  # the net's own check, naming the file
        raise
    except Exception as e:  # sumolib raises the XML parser's errors, a KeyError for a missing attribute
        why = f"no attribute {e} (not a SUMO network?)" if isinstance(e, KeyError) else f"{type(e).__name__}: {e}"
        raise InputError(f"{src}: network: cannot read {sc.network.net_file}: {why}") from None
    if any(a.meet is not None for a in sc.actors):
        chk = _NetworkChecks(sc, net)
        chk.ego_lane(chk.route("ego", sc.ego.route, sc.ego.lane))  # before a meeting is placed on it
        for i, a in enumerate(sc.actors):
            if a.meet is not None:
                chk.route(f"actors[{i}]", a.route, a.lane)
        sc = resolve_meetings(sc, net)
    chk = _NetworkChecks(sc, net)
    chk.ego()
    for i, o in enumerate(sc.obstacles):
        chk.lane(f"obstacles[{i}]", o.edge, o.lane, f"obstacles[{i}].pos_m", o.pos_m)
    for i, a in enumerate(sc.actors):
        chk.actor(i, a)
    chk.clear_start()
    return sc


def ego_polyline(net, sc: Scenario):
    """The ego's reference path before resampling, (N, 2) [m]: its route's lane, with its lane change."""
    ref = route_polyline(net, list(sc.ego.route), sc.ego.lane, EGO_VCLASS)
    lc = sc.reference.lane_change
    if lc is not None:
        ref = blend(ref, route_polyline(net, list(sc.ego.route), lc.to_lane, EGO_VCLASS), lc.start_m, lc.length_m)
    return ref


def default_lat_m(vclass: str, lane_width_m: float) -> float:
    """Where SUMO puts a road user without ``depart_lat_m``: a bicycle at its lane's right edge, others centred."""
    return -0.5 * (lane_width_m - VCLASS_SIZE_M[vclass][1]) if vclass == "bicycle" else 0.0


def resolve_meetings(sc: Scenario, net) -> Scenario:
    """The scenario with every ``meet`` turned into the actor's depart position, time and lateral offset
    (and the ego's depart position, when a crossing meeting places it): :func:`cosim.meet.solve`."""
    src, p = sc.path, sc.vehicle
    ego_path = ego_polyline(net, sc)
    ego_depart, actors = sc.ego.depart_pos_m, list(sc.actors)
    for i, a in enumerate(actors):
        if a.meet is None:
            continue
        lane = net.getEdge(a.route[0]).getLane(a.lane)
        length, width = VCLASS_SIZE_M[a.vclass]
        lat = default_lat_m(a.vclass, lane.getWidth()) if a.depart_lat_m is None else a.depart_lat_m
        ego = EgoMotion(ego_path, sc.ego.speed_mps, p.cg_to_front_m, p.width_m, sc.ego.depart_pos_m)
        actor = ActorMotion(route_polyline(net, list(a.route), a.lane, a.vclass), a.speed_mps, length, width, lat,
                            a.depart_lat_m is None)  # fmt: skip
        try:
            m = solve(ego, actor, a.meet.impact_point, a.meet.lead_s, sc.dt_s)
        except MeetError as e:
            where = e.field if e.field.startswith("ego.") else f"actors[{i}].{e.field}"
            raise InputError(f"{src}: {where}: {e.reason}") from None
        first = lane.getLength()
        if not 0.0 <= m.actor_depart_pos_m <= first:
            raise InputError(
                f"{src}: actors[{i}].meet: the actor would start {m.actor_depart_pos_m:.1f} m along lane "
                f"{lane.getID()}, beyond its 0..{first:.1f} m: lengthen its first edge or shorten the ride"
            )
        if abs(m.actor_lat_m) > 0.5 * lane.getWidth():
            raise InputError(
                f"{src}: actors[{i}].meet.impact_point: puts the actor {m.actor_lat_m:+.2f} m off the centre of "
                f"lane {lane.getID()}, beyond its half width {0.5 * lane.getWidth():g} m"
            )
        if m.actor_depart_s > sc.duration_s or m.time_s > sc.duration_s:
            raise InputError(
                f"{src}: actors[{i}].meet: the meeting is at t = {m.time_s:.2f} s, "
                f"beyond duration_s = {sc.duration_s:g}"
            )
        if sc.ego.depart_pos_m is None:
            ego_first = net.getEdge(sc.ego.route[0]).getLane(sc.ego.lane)
            if m.ego_depart_pos_m > ego_first.getLength():
                raise InputError(
                    f"{src}: actors[{i}].meet.lead_s: puts the ego's start {m.ego_depart_pos_m:.1f} m along lane "
                    f"{ego_first.getID()}, beyond its {ego_first.getLength():.1f} m: lengthen lead_s"
                )
            if ego_depart is not None and abs(ego_depart - m.ego_depart_pos_m) > 1e-6:
                raise InputError(f"{src}: actors[{i}].meet: a second meeting that places the ego elsewhere")
            ego_depart = m.ego_depart_pos_m
        actors[i] = dataclasses.replace(a, depart_pos_m=m.actor_depart_pos_m, depart_s=m.actor_depart_s,
                                        depart_lat_m=m.actor_lat_m, meeting=m)  # fmt: skip
    ego = dataclasses.replace(sc.ego, depart_pos_m=ego_depart)
    return dataclasses.replace(sc, ego=ego, actors=tuple(actors))


_RADII: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # sumolib net -> {(route, lane): radius [m]}


def tightest_radius_m(net, route: tuple[str, ...], lane: int) -> float:
    """The radius [m] of the tightest curve of lane ``lane`` along ``route`` in ``net`` (over
    :data:`CURVE_WINDOW_M`), kept per net: the variants of a sweep share their routes."""
    radii = _RADII.setdefault(net, {})
    key = (tuple(route), lane)
    if key not in radii:
        pts = route_polyline(net, list(route), lane, EGO_VCLASS)
        radii[key] = 1.0 / max(ReferencePath(pts).max_curvature(CURVE_WINDOW_M), 1e-9)
    return radii[key]


class _NetworkChecks:
    """The scenario's checks against its network; each raises :class:`InputError` naming file and field."""

    def __init__(self, sc: Scenario, net):
        self.sc, self.net, self.src = sc, net, sc.path

    def fail(self, where: str, reason: str) -> None:
        raise InputError(f"{self.src}: {where}: {reason}")

    def lane(self, where: str, edge: str, lane: int, pos_field: str = "", pos: float = 0.0):
        """The lane ``edge``_``lane`` (and a position along it); returns the sumolib lane."""
        if not self.net.hasEdge(edge):
            self.fail(where, f"no edge {edge!r} in network {self.sc.network.name}")
        n = len(self.net.getEdge(edge).getLanes())
        if not 0 <= lane < n:
            self.fail(where, f"edge {edge!r} has lanes 0..{n - 1}, got lane {lane}")
        ln = self.net.getEdge(edge).getLane(lane)
        if pos_field and not 0.0 <= pos <= ln.getLength():
            self.fail(pos_field, f"expected 0..{ln.getLength():.2f} m along lane {edge}_{lane}, got {pos}")
        return ln

    def route(self, where: str, route: tuple[str, ...], lane: int, pos: float | None = None, lane_field: str = ""):
        """Known, connected edges, the first lane (and depart position); returns the first lane."""
        if not route:
            self.fail(f"{where}.route", "expected at least one edge")
        for j, e in enumerate(route):
            if not self.net.hasEdge(e):
                self.fail(f"{where}.route[{j}]", f"no edge {e!r} in network {self.sc.network.name}")
        pos_field = f"{where}.depart_pos_m" if pos is not None else ""
        first = self.lane(lane_field or f"{where}.lane", route[0], lane, pos_field, pos or 0.0)
        try:
            route_polyline(self.net, list(route), lane)
        except ValueError as e:
            self.fail(f"{where}.route", str(e))
        return first

    def offset(self, field: str, lane, offset_m: float | None) -> None:
        """A lateral offset from the lane centre stays within the lane."""
        half = 0.5 * lane.getWidth()
        if offset_m is not None and abs(offset_m) > half:
            self.fail(field, f"expected at most {half:g} m from the centre of lane {lane.getID()}, got {offset_m}")

    def ego(self) -> None:
        sc = self.sc
        first = self.route("ego", sc.ego.route, sc.ego.lane, sc.ego.depart_pos_m)
        self.ego_lane(first)
        self.offset("ego.lateral_offset_m", first, sc.ego.lateral_offset_m)
        if sc.reference.lane_change is not None:
            lc = sc.reference.lane_change
            to = self.route("ego", sc.ego.route, lc.to_lane, lane_field="reference.lane_change.to_lane")
            if not to.allows(EGO_VCLASS):
                self.fail("reference.lane_change.to_lane", f"lane {to.getID()} does not allow passenger cars")
        if sc.reference.goal is not None:
            gp = sc.reference.goal
            self.lane("reference.goal", gp.edge, gp.lane, "reference.goal.pos_m", gp.pos_m)
        if sc.reference.tracking != "goal":
            self.curves()

    def ego_lane(self, first) -> None:
        """The ego's first lane (a sumolib lane) takes passenger cars."""
        if not first.allows(EGO_VCLASS):
            self.fail("ego.lane", f"lane {first.getID()} does not allow passenger cars (a sidewalk or bike lane)")

    def curves(self) -> None:
        """The reference path's tightest curve must be drivable at the ego's speed within friction."""
        sc = self.sc
        radius = tightest_radius_m(self.net, sc.ego.route, sc.ego.lane)
        need = sc.ego.speed_mps**2 / radius
        if need > sc.limits.lat_accel_max_mps2:
            self.fail(
                "ego.speed_mps",
                f"the route's tightest curve has a radius of {radius:.1f} m: at {sc.ego.speed_mps:g} m/s it needs "
                f"{need:.1f} m/s^2 of lateral acceleration, more than mu g = {sc.limits.lat_accel_max_mps2:.2f}",
            )

    def actor(self, i: int, a: ActorSpec) -> None:
        where = f"actors[{i}]"
        first = self.route(where, a.route, a.lane, a.depart_pos_m)
        if not first.allows(a.vclass):
            self.fail(f"{where}.lane", f"lane {first.getID()} does not allow vclass {a.vclass!r}")
        self.offset(f"{where}.depart_lat_m", first, a.depart_lat_m)
        most = max(len(self.net.getEdge(e).getLanes()) for e in a.route)
        for j, st in enumerate(a.script):
            if st.lane is not None and not 0 <= st.lane < most:
                self.fail(f"{where}.script[{j}].lane", f"the route's edges have lanes 0..{most - 1}, got {st.lane}")
            if st.route is not None:
                self.script_route(f"{where}.script[{j}].route", a, st.route)
        if not any(st.lane is not None for st in a.script):  # it keeps its lane: the lanes it takes are known
            self.kept_lanes(where, a)
            self.script_route_lanes(where, a)
        edges = dict.fromkeys([*a.route, *(e for st in a.script if st.route for e in st.route)])
        lanes = [self.net.getEdge(e).getLanes() for e in edges]
        for j, st in enumerate(a.script):  # SUMO would move the actor to another lane, silently
            if st.lane is not None and not any(st.lane < len(ls) and ls[st.lane].allows(a.vclass) for ls in lanes):
                self.fail(f"{where}.script[{j}].lane", f"lane {st.lane} allows vclass {a.vclass!r} on none of its "
                          f"route's edges ({', '.join(edges)})")  # fmt: skip

    def clear_start(self) -> None:
        """No road user that departs at t = 0 and no static obstacle touches the ego's footprint at its start:
        the run would begin in contact, and its summary would count that as the controller's collision."""
        import shapely

        from cosim.ssm import footprints

        sc, net, p, e = self.sc, self.net, self.sc.vehicle, self.sc.ego
        xf, yf, psi = e.start_front(net)
        ex, ey = center_from_front(xf, yf, psi, p.length_m)
        reach = 0.5 * math.hypot(p.length_m, p.width_m)  # beyond it from (ex, ey) nothing touches the footprint

        @functools.cache
        def ego() -> shapely.Polygon:  # only for a road user within reach: usually never
            return footprints(ex, ey, psi, p.length_m, p.width_m)[0]

        for i, a in enumerate(sc.actors):
            if a.depart_s > 0.0 or a.depart_pos_m is None:
                continue
            length, width = VCLASS_SIZE_M[a.vclass]
            lane_width = net.getEdge(a.route[0]).getLane(a.lane).getWidth()
            lat = default_lat_m(a.vclass, lane_width) if a.depart_lat_m is None else a.depart_lat_m
            xa, ya, a_yaw = lane_position(net, a.route[0], a.lane, a.depart_pos_m, lat)
            cx, cy = center_from_front(xa, ya, a_yaw, length)
            if math.hypot(cx - ex, cy - ey) > reach + 0.5 * math.hypot(length, width):
                continue  # the usual case, without the polygons
            if ego().intersects(footprints(cx, cy, a_yaw, length, width)[0]):
                self.fail(f"actors[{i}].depart_pos_m", f"{a.id!r} would start touching the ego's footprint (at t = 0, "
                          f"{a.depart_pos_m:g} m along lane {a.route[0]}_{a.lane}): move it or the ego")  # fmt: skip
        for i, o in enumerate(sc.obstacles):
            x, y, _ = lane_position(net, o.edge, o.lane, o.pos_m, o.lat_m)
            if math.hypot(x - ex, y - ey) <= reach + o.radius_m and ego().distance(shapely.Point(x, y)) <= o.radius_m:
                self.fail(f"obstacles[{i}].pos_m", f"{o.id!r} touches the ego's footprint at its start")

    def kept_lanes(self, where: str, a: ActorSpec) -> None:
        """A road user without a script ``lane`` step keeps its lane along its route: each connection, internal
        lane and lane it takes must allow its class, else SUMO stops it where they end (a bicyclist in a car
        lane whose turn is open to cars only), for the rest of the run, without a word."""
        try:
            route_lanes(self.net, list(a.route), a.lane, a.vclass)
        except ValueError as e:
            self.fail(f"{where}.route", f"{e}: vclass {a.vclass!r} keeps its lane (a road user changes lanes "
                      "only by a script lane step) and would stop at its end; start it on a lane open to it "
                      "there, or add a lane step")  # fmt: skip

    def script_route_lanes(self, where: str, a: ActorSpec) -> None:
        """A road user without a script ``lane`` step keeps its lane (its type has ``lcStrategic = -1``): a
        new route must be one its lane leads along, else SUMO stops it at the lane's end (a bicyclist in
        the bike lane told to turn where only the left lane turns). Its lane on the route's first edge is
        the one its own route reaches there."""
        own = route_lanes(self.net, list(a.route), a.lane, a.vclass)
        for j, st in enumerate(a.script):
            if st.route is None:
                continue
            here = own[a.route.index(st.route[0])]
            try:
                route_lanes(self.net, list(st.route), here.getIndex(), a.vclass)
            except ValueError as e:
                self.fail(f"{where}.script[{j}].route", f"{e}: {a.id!r} keeps its lane {here.getID()} (a road "
                          "user changes lanes only by a script lane step) and would stop at its end; add a lane "
                          "step onto a lane that leads there")  # fmt: skip

    def script_route(self, where: str, a: ActorSpec, route: tuple[str, ...]) -> None:
        """A new route: known edges, each connected to the next, starting on the actor's route."""
        for k, e in enumerate(route):
            if not self.net.hasEdge(e):
                self.fail(f"{where}[{k}]", f"no edge {e!r} in network {self.sc.network.name}")
        if route[0] not in a.route:
            self.fail(f"{where}[0]", f"a new route must start on the actor's route {list(a.route)}, got {route[0]!r}")
        for k in range(len(route) - 1):
            nxt = self.net.getEdge(route[k + 1])
            if nxt not in self.net.getEdge(route[k]).getOutgoing():
                self.fail(f"{where}[{k + 1}]", f"edge {route[k]!r} does not lead to {route[k + 1]!r}")
