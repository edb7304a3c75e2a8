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
    [gains]      any field of cosim.controller.Gains
    [[obstacles]] static circular obstacles: id, edge, lane, pos_m, lat_m, radius_m
    [[actors]]   SUMO road users: id, vclass, route, lane, depart_pos_m, depart_s, speed_mps, depart_lat_m
    [[actors.script]] steps of the actor above: one trigger, one or more actions (see ScriptStep)
    [sumo]       lateral_resolution_m (SUMO's sublane model; 0 = off), lanechange_duration_s
    [limits]     any field of cosim.vehicle.Limits (steer angle and rate, acceleration, friction)
    [robustness] actuation_delay_s, position_noise_m, velocity_noise_mps, seed

Unknown keys are rejected. Lengths are metres, speeds metres per second, times seconds.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path

from cosim.controller import BARRIER_MODELS, CONTROLLERS, TRACKING, Gains
from cosim.errors import InputError
from cosim.network import Network, find_network, read_net, route_polyline
from cosim.vehicle import Limits


@dataclass(frozen=True)
class EgoSpec:
    route: tuple[str, ...]  # SUMO edge ids
    lane: int  # lane index on the first edge
    depart_pos_m: float  # front bumper's position along that lane
    speed_mps: float
    lateral_offset_m: float = 0.0  # start offset to the left of the lane centre
    heading_offset_deg: float = 0.0  # start heading relative to the lane, counter-clockwise


@dataclass(frozen=True)
class LaneChange:
    start_m: float  # arc length along the route where the change begins
    length_m: float  # arc length over which it blends to the other lane
    to_lane: int  # lane index of the target lane (on every edge of the route)


@dataclass(frozen=True)
class LanePoint:
    edge: str
    lane: int
    pos_m: float  # along the lane
    lat_m: float = 0.0  # to the left of the lane centre


@dataclass(frozen=True)
class ReferenceSpec:
    tracking: str = "sliding"  # sliding | cross_track | lookahead | goal
    lookahead_m: float = 5.0  # for tracking = "lookahead"
    lane_change: LaneChange | None = None
    goal: LanePoint | None = None  # for tracking = "goal"; the run ends on reaching it
    goal_tolerance_m: float = 0.5


@dataclass(frozen=True)
class StaticObstacle:
    id: str
    edge: str
    lane: int
    pos_m: float
    radius_m: float
    lat_m: float = 0.0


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


@dataclass(frozen=True)
class ActorSpec:
    id: str
    route: tuple[str, ...]
    lane: int
    depart_pos_m: float  # front bumper
    speed_mps: float  # the actor's desired (and departure) speed
    vclass: str = "bicycle"  # bicycle | passenger
    depart_s: float = 0.0
    depart_lat_m: float | None = None  # left of the lane centre; default: bicycles keep right, others centre
    accel_mps2: float | None = None  # SUMO's maximum acceleration (vType accel); default: the vClass's
    depart_speed_mps: float | None = None  # default: speed_mps
    script: tuple[ScriptStep, ...] = ()  # [[actors.script]] tables


VCLASSES = ("bicycle", "passenger")  # SUMO vehicle classes an actor may have


@dataclass(frozen=True)
class SumoSpec:
    """SUMO options a scenario may set."""

    lateral_resolution_m: float = 0.0  # > 0 turns SUMO's sublane model on (gradual lateral moves); 0: off
    lanechange_duration_s: float = 0.0  # > 0: lane changes take this long (continuous model); 0: instant


@dataclass(frozen=True)
class Robustness:
    """Seeded disturbances (all off by default)."""

    actuation_delay_s: float = 0.0  # commands take effect this much later (rounded to ticks)
    position_noise_m: float = 0.0  # std. dev. of Gaussian noise on each road user's position as sensed
    velocity_noise_mps: float = 0.0  # std. dev. of Gaussian noise on each road user's velocity as sensed
    seed: int = 1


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
    obstacles: tuple[StaticObstacle, ...] = ()
    actors: tuple[ActorSpec, ...] = ()
    sumo: SumoSpec = field(default_factory=SumoSpec)
    limits: Limits = field(default_factory=Limits)
    robustness: Robustness = field(default_factory=Robustness)
    description: str = ""
    seed: int = 42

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
        if not math.isfinite(value):
            raise InputError(f"{src}: {where}: expected a finite number, got {value!r}")
        return float(value)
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


def _build(cls: type, table: dict, where: str, src: Path, extra: dict | None = None) -> object:
    """An instance of dataclass ``cls`` from a TOML table; ``extra`` supplies fields not read from TOML."""
    extra = extra or {}
    skip = tuple(extra)
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)} - set(skip)
    prefix = f"{where}." if where else ""
    for key in table:
        if key not in names:
            raise InputError(f"{src}: {prefix}{key}: unknown key (expected one of: {', '.join(sorted(names))})")
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        if f.name in table:
            kwargs[f.name] = _convert(table[f.name], hints[f.name], prefix + f.name, src)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise InputError(f"{src}: {prefix}{f.name}: missing required key")
    return cls(**kwargs, **extra)


# --- semantic checks ------------------------------------------------------------------------------


def _positive(src: Path, where: str, value: float, allow_zero: bool = False) -> None:
    if value < 0 or (value == 0 and not allow_zero):
        raise InputError(
            f"{src}: {where}: expected a {'non-negative' if allow_zero else 'positive'} value, got {value}"
        )


def _network_search(src: Path) -> list[Path]:
    return [src.resolve().parent.parent / "networks", Path.cwd() / "networks"]


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file; raises :class:`InputError` naming the file and the field."""
    src = Path(path)
    try:
        raw = tomllib.loads(src.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{src}: no such scenario file") from None
    except OSError as e:
        raise InputError(f"{src}: cannot read the scenario file ({e.strerror or e})") from None
    except UnicodeDecodeError as e:
        raise InputError(f"{src}: not UTF-8 text ({e.reason})") from None
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{src}: not valid TOML: {e}") from None
    raw.setdefault("name", src.stem)
    if "network" in raw and not isinstance(raw["network"], str):
        raise InputError(f"{src}: network: expected a string, got {raw['network']!r}")
    net_name = raw.pop("network", None)
    if net_name is None:
        raise InputError(f"{src}: network: missing required key")
    network = find_network(net_name, _network_search(src))
    if network is None:
        raise InputError(
            f"{src}: network: no network folder {net_name!r} in {', '.join(map(str, _network_search(src)))}"
        )
    sc = _build(Scenario, raw, "", src, extra={"path": src, "network": network})
    _check(sc)
    return sc


NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def _check(sc: Scenario) -> None:
    src = sc.path
    if not NAME_RE.match(sc.name):
        raise InputError(f"{src}: name: expected letters, digits, '_', '.', '-' (a folder name), got {sc.name!r}")
    _positive(src, "dt_s", sc.dt_s)
    if abs(sc.dt_s * 1000.0 - round(sc.dt_s * 1000.0)) > 1e-6:
        raise InputError(f"{src}: dt_s: expected a whole number of ms (SUMO's time resolution), got {sc.dt_s}")
    if not 0 <= sc.seed < 2**31:
        raise InputError(f"{src}: seed: expected 0 .. 2^31 - 1, got {sc.seed}")
    _positive(src, "duration_s", sc.duration_s)
    if sc.duration_s < sc.dt_s:
        raise InputError(f"{src}: duration_s: expected at least dt_s = {sc.dt_s}, got {sc.duration_s}")
    if not sc.controllers:
        raise InputError(f"{src}: controllers: expected at least one of {', '.join(CONTROLLERS)}")
    for i, c in enumerate(sc.controllers):
        if c not in CONTROLLERS:
            raise InputError(
                f"{src}: controllers[{i}]: unknown controller {c!r}, expected one of {', '.join(CONTROLLERS)}"
            )
    _positive(src, "ego.speed_mps", sc.ego.speed_mps)
    ref = sc.reference
    if ref.tracking not in TRACKING:
        raise InputError(
            f"{src}: reference.tracking: unknown tracking {ref.tracking!r}, expected one of {', '.join(TRACKING)}"
        )
    if ref.tracking == "goal" and ref.goal is None:
        raise InputError(f'{src}: reference.goal: missing required key (tracking = "goal" needs a goal)')
    _positive(src, "reference.lookahead_m", ref.lookahead_m)
    _positive(src, "reference.goal_tolerance_m", ref.goal_tolerance_m)
    if ref.lane_change is not None:
        _positive(src, "reference.lane_change.length_m", ref.lane_change.length_m)
        _positive(src, "reference.lane_change.start_m", ref.lane_change.start_m, allow_zero=True)
    g = sc.gains
    if g.barrier_model not in BARRIER_MODELS:
        raise InputError(
            f"{src}: gains.barrier_model: unknown model {g.barrier_model!r}, "
            f"expected one of {', '.join(BARRIER_MODELS)}"
        )
    zero_ok = ("barrier_margin_m", "barrier_radius_m", "road_margin_m", "accel_weight", "kinematic_below_mps")
    for f in dataclasses.fields(Gains):
        v = getattr(g, f.name)
        if isinstance(v, float):
            _positive(src, f"gains.{f.name}", v, allow_zero=f.name in zero_ok)
    for f in dataclasses.fields(Limits):
        _positive(src, f"limits.{f.name}", getattr(sc.limits, f.name))
    if g.kinematic_below_mps < 0.5:
        raise InputError(
            f"{src}: gains.kinematic_below_mps: expected at least 0.5 (the dynamic model's 1/v terms are too stiff "
            f"for RK4 below it), got {g.kinematic_below_mps}"
        )
    rb = sc.robustness
    for name in ("actuation_delay_s", "position_noise_m", "velocity_noise_mps"):
        _positive(src, f"robustness.{name}", getattr(rb, name), allow_zero=True)
    if rb.seed < 0:
        raise InputError(f"{src}: robustness.seed: expected a non-negative integer, got {rb.seed}")
    _positive(src, "sumo.lateral_resolution_m", sc.sumo.lateral_resolution_m, allow_zero=True)
    _positive(src, "sumo.lanechange_duration_s", sc.sumo.lanechange_duration_s, allow_zero=True)
    for i, o in enumerate(sc.obstacles):
        _positive(src, f"obstacles[{i}].radius_m", o.radius_m)
    ids = [a.id for a in sc.actors] + [o.id for o in sc.obstacles]
    for i, o in enumerate(sc.obstacles):
        if ids.count(o.id) > 1:
            raise InputError(f"{src}: obstacles[{i}].id: {o.id!r} is used twice")
    for i, a in enumerate(sc.actors):
        if a.vclass not in VCLASSES:
            raise InputError(
                f"{src}: actors[{i}].vclass: unknown vclass {a.vclass!r}, expected one of {', '.join(VCLASSES)}"
            )
        _positive(src, f"actors[{i}].speed_mps", a.speed_mps)
        _positive(src, f"actors[{i}].depart_s", a.depart_s, allow_zero=True)
        if a.depart_speed_mps is not None:
            _positive(src, f"actors[{i}].depart_speed_mps", a.depart_speed_mps, allow_zero=True)
        if a.accel_mps2 is not None:
            _positive(src, f"actors[{i}].accel_mps2", a.accel_mps2)
        for j, st in enumerate(a.script):
            where = f"actors[{i}].script[{j}]"
            trig = [t for t in TRIGGERS if getattr(st, t) is not None]
            if len(trig) != 1:
                raise InputError(
                    f"{src}: {where}: expected exactly one trigger of {', '.join(TRIGGERS)}, got {len(trig)}"
                )
            _positive(src, f"{where}.{trig[0]}", getattr(st, trig[0]), allow_zero=True)
            if all(getattr(st, x) is None for x in ACTIONS):
                raise InputError(f"{src}: {where}: expected at least one action of {', '.join(ACTIONS)}")
            _positive(src, f"{where}.lane_change_duration_s", st.lane_change_duration_s, allow_zero=True)
            if st.speed_mode is not None and not 0 <= st.speed_mode < 256:
                raise InputError(f"{src}: {where}.speed_mode: expected a bit set 0..255, got {st.speed_mode}")
        if a.id == "ego" or ids.count(a.id) > 1:
            raise InputError(f"{src}: actors[{i}].id: {a.id!r} is used twice (or is the reserved id 'ego')")
    _check_network(sc)


def _check_network(sc: Scenario) -> None:
    src = sc.path
    if sc.network.is_stale() and not sc.network.sources():
        raise InputError(f"{src}: network: {sc.network.folder} has neither sources nor a built net")
    if sc.network.is_stale():
        return  # built (and checked again) by the runner; a failed build is reported there
    try:
        net = read_net(str(sc.network.net_file))
    except Exception as e:  # sumolib raises the XML parser's errors
        raise InputError(f"{src}: network: cannot read {sc.network.net_file}: {e}") from None

    def lane_ok(where: str, edge: str, lane: int, pos_field: str = "", pos: float = 0.0) -> None:
        if not net.hasEdge(edge):
            raise InputError(f"{src}: {where}: no edge {edge!r} in network {sc.network.name}")
        n = len(net.getEdge(edge).getLanes())
        if not 0 <= lane < n:
            raise InputError(f"{src}: {where}: edge {edge!r} has lanes 0..{n - 1}, got lane {lane}")
        length = net.getEdge(edge).getLane(lane).getLength()
        if pos_field and not 0.0 <= pos <= length:
            raise InputError(f"{src}: {pos_field}: expected 0..{length:.2f} m along lane {edge}_{lane}, got {pos}")

    def route_ok(where: str, route: tuple[str, ...], lane: int, pos: float | None = None) -> None:
        if not route:
            raise InputError(f"{src}: {where}.route: expected at least one edge")
        for j, e in enumerate(route):
            if not net.hasEdge(e):
                raise InputError(f"{src}: {where}.route[{j}]: no edge {e!r} in network {sc.network.name}")
        lane_ok(f"{where}.lane", route[0], lane, f"{where}.depart_pos_m" if pos is not None else "", pos or 0.0)
        try:
            route_polyline(net, list(route), lane)
        except ValueError as e:
            raise InputError(f"{src}: {where}.route: {e}") from None

    route_ok("ego", sc.ego.route, sc.ego.lane, sc.ego.depart_pos_m)
    if sc.reference.lane_change is not None:
        route_ok("reference.lane_change.to_lane", sc.ego.route, sc.reference.lane_change.to_lane)
    if sc.reference.goal is not None:
        gp = sc.reference.goal
        lane_ok("reference.goal", gp.edge, gp.lane, "reference.goal.pos_m", gp.pos_m)
    for i, o in enumerate(sc.obstacles):
        lane_ok(f"obstacles[{i}]", o.edge, o.lane, f"obstacles[{i}].pos_m", o.pos_m)
    for i, a in enumerate(sc.actors):
        route_ok(f"actors[{i}]", a.route, a.lane, a.depart_pos_m)
        first = net.getEdge(a.route[0]).getLane(a.lane)
        if not first.allows(a.vclass):
            raise InputError(f"{src}: actors[{i}].lane: lane {first.getID()} does not allow vclass {a.vclass!r}")
        most = max(len(net.getEdge(e).getLanes()) for e in a.route)
        for j, st in enumerate(a.script):
            if st.lane is not None and not 0 <= st.lane < most:
                raise InputError(
                    f"{src}: actors[{i}].script[{j}].lane: the route's edges have lanes 0..{most - 1}, got {st.lane}"
                )
            for k, e in enumerate(st.route or ()):
                if not net.hasEdge(e):
                    raise InputError(
                        f"{src}: actors[{i}].script[{j}].route[{k}]: no edge {e!r} in network {sc.network.name}"
                    )
