"""The only module that talks to SUMO: libsumo, in-process, one simulation per process.

Conventions at this boundary (everything else in cosim uses centre positions and mathematical yaw):
- SUMO places and reports a vehicle by its FRONT BUMPER centre; the footprint centre is
  ``front - length/2 * (cos yaw, sin yaw)``.
- SUMO angles are navigational degrees (0 = north, clockwise): ``yaw = radians(90 - angle)``.
- Positions are network coordinates (after netconvert's offset), the same as sumolib's lane shapes.
- The ego is a SUMO vehicle moved every step with ``moveToXY(..., keepRoute=3)``: bit 1 keeps it on its
  route (so others treat it as a vehicle on that route), bit 2 places it exactly, even off its lane.
  Its speed is the model's, given with ``setSpeed`` before each step (speed mode 0: SUMO applies it
  unclipped), and it departs at its start speed. Without that SUMO infers a speed from the move
  (``implicitSpeedRemote``): the distance along its lane over the step, clipped to the lane's speed
  limit, which drops the lateral part of a swerve, falls to a fraction on the step the ego leaves its
  route's lanes, and is 0 at insertion. SUMO's acceleration is the speed's change over the step, so it
  is the model's too.
  Two steps SUMO still gets wrong, when the ego goes beyond its route's lanes (more than half the lane's
  and its own width off the outermost one) and comes back: on the step out its acceleration is 0; on the
  step back in SUMO inserts it with last step's speed and acceleration, which the next ``place_ego``
  restores with ``setPreviousSpeed``.
- Road users near the ego are read once per step. With libsumo by getters (position of every vehicle,
  then angle, speed and acceleration of those within the sensing range), not a context subscription:
  libsumo's subscription results cost about 1.7 us per road user and step (SUMO computing them in its
  step, and their conversion to Python), its getters about 0.25 us a call (measured with 50 road users
  in range: 144 against 107 us for step and read; 9.3 against 8.2 us with one). With TraCI, where each
  call is a round trip over the socket, by one context subscription around the ego. Both give the
  same road users in the same order (by id): the range test is SUMO's, front bumper to front bumper.
- SUMO's lane changer is held until a script asks for a lane change. SUMO weighs a change for every
  vehicle on a multi-lane edge in every step (LC2013's wishes towards each neighbour lane: about 8,000
  instructions per vehicle and direction), although no vehicle of a cosim run changes lanes on its own:
  the road users' wishes are off (``lc*`` 0, strategic -1) and the ego is placed by ``moveToXY``. So
  every lane's change permissions are set to none at the start (SUMO's changer then passes each vehicle
  by), and the first scripted lane change restores the network's own for the rest of the run. Not with
  SUMO's sublane model, whose changer also moves vehicles sideways within their lanes. Measured
  on dynamic_obstacle (two vehicles): SUMO's step 53.7 against 24.3 million instructions over a run, and
  every table of every shipped scenario unchanged.
- Where ``cosim.libsumo_cpp`` is compiled (``setup.py``), the libsumo getters and ``moveToXY`` / ``setSpeed``
  of a tick call SUMO's C++ functions directly, not through libsumo's Python module: the same functions
  and results, without the wrapper's conversions (a road user's four getters 0.1 against 0.7 us).

A process starts libsumo once; each later run reloads it with ``libsumo.load`` (a few milliseconds).
Each run ends with ``close()``, which flushes SUMO's output files.
"""

from __future__ import annotations

import contextlib
import io
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from math import hypot
from types import ModuleType
from typing import NamedTuple

import cython
import libsumo
from cython.cimports.libc.math import cos, sin, sqrt  # libm's, called from C where compiled (setup.py)
from libsumo import constants as tc  # the same values as traci.constants

from cosim import frames
from cosim.frames import RAD_PER_DEG, sumo_angle
from cosim.network import sumo_binary
from cosim.tuples import new_tuple

try:  # libsumo's C++ functions called directly (setup.py compiles it); else through libsumo's Python module
    from cosim import libsumo_cpp
except ImportError:
    libsumo_cpp = None

EGO = "ego"
LEFT, RIGHT = tc.LANECHANGE_LEFT, tc.LANECHANGE_RIGHT  # the directions of a lane's change permissions (1, -1)
# TraCI only: the context subscription's variables (one round trip a step instead of four per road user)
_VARS = (tc.VAR_POSITION, tc.VAR_ANGLE, tc.VAR_SPEED, tc.VAR_ACCELERATION)
_POS, _ANG, _SPD, _ACC = _VARS
OBSTACLE_POLYGON_TYPE = "cosim.obstacle"
SSM_OPTIONS = {  # SUMO's SSM device on the ego, every step of every encounter
    "--device.ssm.explicit": EGO,
    "--device.ssm.measures": "TTC DRAC PET",
    "--device.ssm.thresholds": "10 0 10",  # log TTC below 10 s (cosim's horizon), any DRAC, PET below 10 s
    "--device.ssm.trajectories": "true",
    "--device.ssm.range": "50",
}


@dataclass(frozen=True)
class RunFiles:
    """The files SUMO reads and writes during a run."""

    fcd: str | None  # SUMO's FCD output (None: none)
    log: str  # SUMO's log
    routes: str | None  # the actors' route file, written before SUMO starts (None: no road users)
    ssm: str | None = None  # SUMO's SSM device output for the ego, when asked for


class SumoError(RuntimeError):
    """SUMO refused a command or failed to load a scenario."""


class Actor(NamedTuple):
    """A road user or static obstacle as the controller sees it (footprint centre, SI units)."""

    id: str
    kind: str  # SUMO vClass ("bicycle", "passenger", ...) or "static"
    x: float  # footprint centre [m]
    y: float
    heading: float  # yaw [rad]
    length: float  # [m]
    width: float  # [m]
    speed: float  # [m/s]
    vx: float  # velocity [m/s]
    vy: float
    ax: float  # acceleration [m/s^2]
    ay: float
    radius: float  # circumradius of the footprint about (x, y) [m]


class StaticObstacle(NamedTuple):
    actor: Actor
    shape: tuple[tuple[float, float], ...]  # polygon outline [m]


class ActorRoute(NamedTuple):
    """A SUMO road user whose motion SUMO computes, as written into the run's route file."""

    id: str
    vclass: str  # SUMO vClass: "bicycle", "passenger", ...
    route: tuple[str, ...]
    lane: int
    depart_pos_m: float  # front bumper
    depart_s: float
    speed_mps: float  # desired (and departure) speed; speed deviation 0
    depart_lat_m: float | None = None  # left of the lane centre; None: bicycles right, others centre
    accel_mps2: float | None = None  # vType accel; None: SUMO's default for the vClass
    depart_speed_mps: float | None = None  # None: speed_mps
    speed_factor: float = 1.0  # the vType's: above 1 where the actor is faster than its lane's limit


def write_routes(path: str, actors: list[ActorRoute]) -> None:
    """A SUMO route file (vTypes, routes, vehicles sorted by departure) for the scene's road users.

    Bicyclists ride at the right of their lane (``latAlignment``/``departPosLat`` right, sublane model)
    unless the scenario gives a lateral position, which they then keep (``latAlignment`` arbitrary).
    Off its lane's centre line a road user's position jumps at every shape point of a curved junction
    lane, and a lane change (without the sublane model) snaps it onto the new lane's centre line at its
    end: one that turns or changes lanes should ride on the centre line (``depart_lat_m = 0``).
    Every actor keeps its lane on its own: SUMO's own lane-change wishes are off (``lc*`` = 0,
    strategic -1), so that only a scenario's scripted commands move it across lanes. Insertion checks are
    off: a scripted scene needs each actor exactly where its file puts it.
    """
    root = ET.Element("routes")
    for a in sorted(actors, key=lambda a: (a.depart_s, a.id)):
        bike = a.vclass == "bicycle"
        if a.depart_lat_m is not None:
            align, lat = "arbitrary", repr(a.depart_lat_m)
        else:
            align = lat = "right" if bike else "center"
        ET.SubElement(
            root,
            "vType",
            id=f"cosim_{a.id}",
            vClass=a.vclass,
            maxSpeed=repr(a.speed_mps),
            speedFactor="1" if a.speed_factor == 1.0 else repr(a.speed_factor),
            speedDev="0",
            latAlignment=align,
            lcStrategic="-1",
            lcCooperative="0",
            lcSpeedGain="0",
            lcKeepRight="0",
            color="0,160,60" if bike else "80,80,200",
            **({"accel": repr(a.accel_mps2)} if a.accel_mps2 is not None else {}),
        )
        ET.SubElement(root, "route", id=f"route_{a.id}", edges=" ".join(a.route))
        ET.SubElement(
            root,
            "vehicle",
            id=a.id,
            type=f"cosim_{a.id}",
            route=f"route_{a.id}",
            depart=f"{a.depart_s:.3f}",
            departLane=str(a.lane),
            departPos=repr(a.depart_pos_m),
            departSpeed=repr(a.speed_mps if a.depart_speed_mps is None else a.depart_speed_mps),
            departPosLat=lat,
            insertionChecks="none",
        )
    ET.indent(root)
    ET.ElementTree(root).write(path, encoding="UTF-8", xml_declaration=True)


def _traci() -> ModuleType:
    import traci  # SUMO's socket client: only for watching a run in sumo-gui (or checking that path)

    return traci


def _sumo_errors() -> tuple[type[Exception], ...]:
    import traci.exceptions

    return (libsumo.TraCIException, traci.exceptions.TraCIException, traci.exceptions.FatalTraCIError)


CLIENTS = ("libsumo", "traci")
PROGRAMS = ("sumo", "sumo-gui")
SUMO_ERRORS = _sumo_errors()  # what either client raises when SUMO refuses a command


def _call(what: str, fn, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except SUMO_ERRORS as e:
        raise SumoError(f"SUMO refused {what}: {e}") from None


class SumoBridge:
    """One SUMO simulation at a time in this process.

    ``client``: ``libsumo`` (in-process, the default) or ``traci`` (SUMO as its own program, over a socket,
    about 35 times slower a step); both offer the same calls. ``program``: the SUMO program TraCI starts,
    ``sumo`` or ``sumo-gui`` (to watch a run live; ``gui_delay_ms`` between steps).
    """

    _started_once = False  # libsumo can be started once per process; later runs use load()

    def __init__(self, client: str = "libsumo", program: str = "sumo", gui_delay_ms: float = 0.0) -> None:
        if client not in CLIENTS or program not in PROGRAMS:
            raise ValueError(f"client in {CLIENTS} and program in {PROGRAMS}, got {client!r}, {program!r}")
        if client == "libsumo" and program != "sumo":
            raise ValueError("libsumo runs SUMO in-process without its GUI: use client='traci' for sumo-gui")
        self.client, self.program, self.gui_delay_ms = client, program, gui_delay_ms
        self._s = libsumo if client == "libsumo" else _traci()
        # libsumo: its simulation step itself, the SWIG function that ``simulation.step`` wraps in a Python
        # function (``simulationStep`` also walks TraCI's step listeners, of which cosim has none); TraCI: the
        # command that asks the SUMO process for a step. Either with the argument 0.0: one step.
        self._step = libsumo._libsumo.simulation_step if client == "libsumo" else self._s.simulationStep
        self._cpp = libsumo_cpp if client == "libsumo" else None  # None: every call through the Python module
        self._version = ""
        self.running = False
        self.sensing_range_m = 40.0
        self.static: list[StaticObstacle] = []
        self._dims: dict[str, tuple[float, float, str, float]] = {}
        self._ego_sent: tuple[float, float] | None = None  # (speed [m/s], accel [m/s^2]) of the last place_ego
        self._ego_speed_sumo: float | None = None  # TraCI: the ego's speed after the last step, from the subscription
        # while SUMO's lane changer is held (_hold_lane_changes): each lane's own change permissions, (lane id,
        # classes allowed to change left, to the right), to restore; None once restored (or not held)
        self._held_lanes: list[tuple[str, tuple[str, ...], tuple[str, ...]]] | None = None

    # --- lifecycle ---------------------------------------------------------------------------------

    def start(self, net_file: str, dt_s: float, seed: int, files: RunFiles, extra: tuple[str, ...] = ()) -> None:
        """Load a network into SUMO with this project's options; SUMO's own time starts at 0.

        ``files.ssm``: SUMO's own SSM device on the ego (TTC, DRAC, PET against the vehicles within
        50 m, per step), for comparing with cosim's measures; its logic is lane-based (FACTS.md).
        """
        if self.running:
            self.close()
        options = {
            "--net-file": net_file,
            "--step-length": repr(dt_s),
            "--begin": "0",
            "--seed": str(seed),
            "--no-step-log": "true",
            "--duration-log.disable": "true",
            "--no-warnings": "true",  # SUMO's lane-based collision warnings for the ego are noise here
            "--log": files.log,
            # no collision checks in SUMO: cosim finds contacts from the footprints, and SUMO's lane-based
            # checks of the remote-controlled ego report overlaps that are not there (and cost step time);
            # the default action (teleport) would also remove the vehicles that collide
            "--collision.action": "none",
            "--default.speeddev": "0",
            "--time-to-teleport": "-1",  # a vehicle standing still (the ego, stopped) is never removed
        }
        if files.fcd:  # about two thirds of SUMO's step with one road user: optional
            options["--fcd-output"] = files.fcd
            # the attributes cosim reads back; SUMO's default set costs 2.3 us more a step
            options["--fcd-output.attributes"] = "x,y,angle,speed,acceleration"
        if files.routes:
            options["--route-files"] = files.routes
        if files.ssm:
            options.update(SSM_OPTIONS)
            options["--device.ssm.file"] = files.ssm
        args = [*(x for kv in options.items() for x in kv), *extra]
        try:
            self._launch(args)
            self._version = self._s.getVersion()[1]
        except SUMO_ERRORS as e:
            why = str(e)
            if self.client == "traci" and why == "Could not connect.":  # traci's words when SUMO ended first
                why = f"{self.program} ended before it took the TraCI connection (its message on stderr says why)"
            raise SumoError(f"SUMO could not load {net_file}: {why}") from None
        self.running = True
        self.static = []
        self._dims: dict[str, tuple[float, float, str, float]] = {}
        self._ego_sent = None
        self._hold_lane_changes()

    def _hold_lane_changes(self) -> None:
        """The change permissions of every lane that has a neighbour to none, in both directions (the module
        docstring says why); the network's own are kept for :meth:`_release_lane_changes`. A lane of a
        one-lane edge is left alone: nothing changes lanes there, and a city network has many (its hold
        would cost four calls each). Not with SUMO's sublane model, whose changer also moves vehicles
        sideways within their lanes (held, a cone run's bicyclist rode differently)."""
        self._held_lanes = None
        if float(self._s.simulation.getOption("lateral-resolution")) > 0:
            return
        edge, lane = self._s.edge, self._s.lane
        held = []
        for eid in edge.getIDList():  # internal edges too
            n = edge.getLaneNumber(eid)
            if n < 2:
                continue
            for lid in [f"{eid}_{i}" for i in range(n)]:  # SUMO's lane ids: <edge id>_<lane index>
                own = tuple(lane.getChangePermissions(lid, LEFT)), tuple(lane.getChangePermissions(lid, RIGHT))
                held.append((lid, *own))
                lane.setChangePermissions(lid, [], LEFT)
                lane.setChangePermissions(lid, [], RIGHT)
        self._held_lanes = held

    def _release_lane_changes(self) -> None:
        """The network's own change permissions back on every lane (before a scripted lane change)."""
        if self._held_lanes is None:
            return
        lane = self._s.lane
        for lid, left, right in self._held_lanes:
            lane.setChangePermissions(lid, list(left), LEFT)
            lane.setChangePermissions(lid, list(right), RIGHT)
        self._held_lanes = None

    def _launch(self, args: list[str]) -> None:
        """libsumo: start once per process, then load; TraCI: a SUMO program per run."""
        if self.client == "traci":
            gui = ["--start", "--quit-on-end", "--delay", repr(self.gui_delay_ms)] if self.program == "sumo-gui" else []
            # traci prints each retry of its connection to the starting SUMO ("Retrying in 1 seconds") to
            # standard output, where bench's JSON goes; a connection that fails raises all the same. A port
            # of our choosing: without one, traci starts SUMO again on another port each time SUMO ends
            # before it connects, 60 times (sumo-gui without a usable display: a minute, 60 error lines)
            from sumolib.miscutils import getFreeSocketPort

            with contextlib.redirect_stdout(io.StringIO()):
                self._s.start([sumo_binary(self.program), *args, *gui], port=getFreeSocketPort())
        elif SumoBridge._started_once:
            libsumo.load(args)
        else:
            libsumo.start(["sumo", *args])
            SumoBridge._started_once = True

    def close(self) -> None:
        """End the run; SUMO writes and closes its output files."""
        if self.running:
            if self.client == "traci":
                self._s.close()
            else:
                libsumo.simulation.close()
            self.running = False

    # --- scene set-up ------------------------------------------------------------------------------

    def add_ego(
        self, route: list[str], lane: int, depart_pos_m: float, length_m: float, width_m: float, speed_mps: float
    ) -> None:
        """The ego as a SUMO vehicle on ``route``, inserted at the first step at ``speed_mps`` [m/s].

        SUMO refuses a departure faster than the lane's speed limit times the type's speed factor; the
        factor is raised to allow ``speed_mps`` (the ego's speed is the model's, never SUMO's choice).
        """
        _call("the ego's route", self._s.route.add, "ego_route", route)
        _call("the ego's type", self._s.vehicletype.copy, "DEFAULT_VEHTYPE", "cosim_ego")
        vt = self._s.vehicletype
        vt.setLength("cosim_ego", length_m)
        vt.setWidth("cosim_ego", width_m)
        vt.setColor("cosim_ego", (220, 30, 30, 255))
        limit = _call("the ego's lane", self._s.lane.getMaxSpeed, f"{route[0]}_{lane}")
        vt.setSpeedFactor("cosim_ego", max(1.0, 1.01 * speed_mps / limit))
        _call(
            "the ego",
            self._s.vehicle.add,
            EGO,
            "ego_route",
            typeID="cosim_ego",
            depart="0",
            departLane=str(lane),
            departPos=repr(depart_pos_m),
            departSpeed=repr(speed_mps),
        )
        self._s.vehicle.setSpeedMode(EGO, 0)
        self._s.vehicle.setLaneChangeMode(EGO, 0)

    def add_obstacle(self, obstacle_id: str, shape: list[tuple[float, float]]) -> None:
        """A static obstacle: a filled SUMO polygon of type ``cosim.obstacle`` (visible in sumo-gui)."""
        _call(
            f"obstacle {obstacle_id}",
            self._s.polygon.add,
            obstacle_id,
            shape,
            (255, 140, 0, 255),
            True,
            OBSTACLE_POLYGON_TYPE,
            5,
        )

    def read_static(self) -> None:
        """Every polygon of type ``cosim.obstacle``: the scenario's obstacles (no additional files are loaded)."""
        self.static = []
        for pid in self._s.polygon.getIDList():
            if self._s.polygon.getType(pid) != OBSTACLE_POLYGON_TYPE:
                continue
            shape = tuple(self._s.polygon.getShape(pid))
            pts = shape[:-1] if len(shape) > 1 and shape[0] == shape[-1] else shape
            cx = sum(p[0] for p in pts) / len(pts)
            cy = sum(p[1] for p in pts) / len(pts)
            rad = max(hypot(p[0] - cx, p[1] - cy) for p in pts)
            act = Actor(pid, "static", cx, cy, 0.0, 2 * rad, 2 * rad, 0.0, 0.0, 0.0, 0.0, 0.0, rad)
            self.static.append(StaticObstacle(act, shape))

    # --- replay: vehicles placed where a record says ------------------------------------------------

    def place_recorded(self, vid: str, xf: float, yf: float, angle_deg: float, size: tuple[float, float, str]) -> None:
        """Put vehicle ``vid`` (length, width [m], vClass) with its front bumper at (xf, yf) [m] and SUMO angle
        ``angle_deg``; added on its first call. Takes effect at the next step."""
        v = self._s.vehicle
        if vid not in self._replayed:
            length, width, vclass = size
            vt = f"replay_{vid}"
            _call(f"the type of {vid}", self._s.vehicletype.copy, "DEFAULT_VEHTYPE", vt)
            self._s.vehicletype.setVehicleClass(vt, vclass)
            self._s.vehicletype.setLength(vt, length)
            self._s.vehicletype.setWidth(vt, width)
            _call(f"the vehicle {vid}", v.add, vid, "replay_route", typeID=vt, depart="now", departSpeed="0")
            v.setSpeedMode(vid, 0)
            v.setLaneChangeMode(vid, 0)
            self._replayed.add(vid)
        v.moveToXY(vid, "", 0, xf, yf, angle_deg, 2)  # exactly there, any lane, no route to keep

    def start_replay(self, net_file: str, dt_s: float, log_file: str) -> None:
        """SUMO with the network only, for :meth:`place_recorded`; a route over one edge for every vehicle."""
        self.start(net_file, dt_s, 0, RunFiles(None, log_file, None))
        self._replayed: set[str] = set()
        edge = next(e for e in self._s.edge.getIDList() if not e.startswith(":"))
        self._s.route.add("replay_route", [edge])

    def remove_recorded(self, vid: str) -> None:
        if vid in self._replayed:
            self._s.vehicle.remove(vid)
            self._replayed.discard(vid)

    def front_positions(self) -> dict[str, tuple[float, float]]:
        """Front bumper [m] of every vehicle in SUMO now."""
        return {vid: self._s.vehicle.getPosition(vid) for vid in self._s.vehicle.getIDList()}

    def follow(self, vid: str) -> None:
        """In sumo-gui, keep the view on ``vid``."""
        if self.program == "sumo-gui":
            self._s.gui.trackVehicle("View #0", vid)

    # --- per tick ----------------------------------------------------------------------------------

    def insert(self, xf: float, yf: float, yaw_rad: float, speed_mps: float) -> None:
        """Place the ego, run SUMO's first step (which inserts the vehicles), read the static obstacles."""
        self._ego_sent = None  # not in SUMO yet: nothing to check
        self.place_ego(xf, yf, yaw_rad, speed_mps, 0.0)
        self.step()
        if EGO not in self._s.vehicle.getIDList():
            raise SumoError("SUMO did not insert the ego vehicle")
        if self.client == "traci":
            self._s.vehicle.subscribeContext(EGO, tc.CMD_GET_VEHICLE_VARIABLE, self.sensing_range_m, _VARS)
        self.read_static()

    def place_ego(self, xf: float, yf: float, yaw_rad: float, speed_mps: float, accel_mps2: float) -> None:
        """Move the ego's front bumper to (xf, yf) [m] with yaw ``yaw_rad`` and speed ``speed_mps`` [m/s],
        reached with ``accel_mps2`` [m/s^2] over the step; takes effect at the next step.

        SUMO's outputs (FCD, SSM) and the other vehicles then see this speed, and SUMO's
        acceleration, the speed's change over the step, is ``accel_mps2``. First the state SUMO reached
        in its last step is checked against the previous call, and restored if SUMO kept a stale speed.
        """
        sent = self._ego_sent
        if sent is not None:
            now = self._ego_speed_sumo if self._ego_speed_sumo is not None else self._ego_speed()
            if abs(now - sent[0]) > 1e-9:
                self._s.vehicle.setPreviousSpeed(EGO, *sent)
        self._ego_speed_sumo = None  # TraCI: read again by actors() after the next step
        angle = sumo_angle(yaw_rad)
        cpp = self._cpp
        if cpp is not None:
            try:
                cpp.place(EGO, xf, yf, angle, speed_mps)
                self._ego_sent = (speed_mps, accel_mps2)
                return
            except RuntimeError:  # SUMO refused: the Python module's call below raises its own exception
                pass
        v = self._s.vehicle
        v.moveToXY(EGO, "", 0, xf, yf, angle, 3)
        v.setSpeed(EGO, speed_mps)
        self._ego_sent = (speed_mps, accel_mps2)

    def _ego_speed(self) -> float:
        """The ego's speed as SUMO has it now [m/s]."""
        if self._cpp is not None:
            try:
                return self._cpp.speed(EGO)
            except RuntimeError:  # as in place_ego
                pass
        return self._s.vehicle.getSpeed(EGO)

    def step(self) -> None:
        self._step(0.0)

    def sumo_version(self) -> str:
        """SUMO's own version string, e.g. "SUMO 1.28.0" (of the last run: TraCI asks a running SUMO)."""
        return self._version

    def time_s(self) -> float:
        return self._s.simulation.getTime()

    def actors(self) -> list[Actor]:
        """SUMO road users within the sensing range of the ego, in id order, then every static obstacle.

        In range: front bumper within ``sensing_range_m`` of the ego's front bumper, the test SUMO's
        context subscription makes (and its order, by id).
        """
        out = self._subscribed_actors() if self.client == "traci" else self._read_actors()
        out.extend(o.actor for o in self.static)
        return out

    def _read_actors(self) -> list[Actor]:
        """libsumo: the road users in range, read with getters."""
        if self._cpp is not None:
            try:
                return self._cpp.road_users(EGO, self.sensing_range_m, Actor, self._dims, self._read_dims)
            except RuntimeError:  # as in place_ego
                pass
        v = self._s.vehicle
        position, angle, speed, accel, actor = v.getPosition, v.getAngle, v.getSpeed, v.getAcceleration, self._actor
        ex, ey = position(EGO)
        reach = self.sensing_range_m
        out = []
        for vid in sorted(v.getIDList()):
            if vid == EGO:
                continue
            xf, yf = position(vid)
            dx, dy = xf - ex, yf - ey
            if sqrt(dx * dx + dy * dy) > reach:
                continue
            out.append(actor(vid, xf, yf, angle(vid), speed(vid), accel(vid)))
        return out

    def _subscribed_actors(self) -> list[Actor]:
        """TraCI: the road users of the context subscription around the ego (SUMO's range test)."""
        out = []
        for vid, r in self._s.vehicle.getContextSubscriptionResults(EGO).items():
            if vid == EGO:  # the subscription holds the ego too: its speed as SUMO has it now
                self._ego_speed_sumo = r[_SPD]
                continue
            out.append(self._actor(vid, *r[_POS], r[_ANG], r[_SPD], r[_ACC]))
        return out

    # fmt: off
    @cython.locals(xf=cython.double, yf=cython.double, angle_deg=cython.double, speed_mps=cython.double,
                   accel_mps2=cython.double, ln=cython.double, yaw=cython.double, c=cython.double, s=cython.double,
                   back=cython.double)
    # fmt: on
    def _actor(self, vid: str, xf: float, yf: float, angle_deg: float, speed_mps: float, accel_mps2: float) -> Actor:
        """Road user ``vid`` with its front bumper at (xf, yf) [m], SUMO angle, speed and acceleration.

        On C doubles where compiled (the same operations in the same order as plain Python); where
        ``cosim.libsumo_cpp`` is built, its ``road_users`` makes the same in C++ (tests/test_libsumo_cpp.py
        compares whole runs both ways)."""
        d = self._dims.get(vid)
        if d is None:
            d = self._read_dims(vid)
        ln, wd, vcl, rad = d
        # frames.yaw_from_sumo and frames.center_from_front_axis written out (two calls a road user a tick)
        yaw = (90.0 - angle_deg) * RAD_PER_DEG
        c, s = cos(yaw), sin(yaw)
        back = -0.5 * ln  # front bumper to footprint centre, along the heading [m]
        return new_tuple(Actor, (vid, vcl, xf + back * c, yf + back * s, yaw, ln, wd, speed_mps, speed_mps * c,
                                 speed_mps * s, accel_mps2 * c, accel_mps2 * s, rad))  # fmt: skip

    def _read_dims(self, vid: str) -> tuple[float, float, str, float]:
        """Road user ``vid``'s length [m], width [m], vClass and footprint circumradius [m], read from SUMO and
        kept: they do not change, so they are read once per road user."""
        v = self._s.vehicle
        length, width = v.getLength(vid), v.getWidth(vid)
        d = self._dims[vid] = (length, width, v.getVehicleClass(vid), 0.5 * hypot(length, width))
        return d

    def present(self) -> set[str]:
        """Ids of the road users in the simulation now."""
        return set(self._s.vehicle.getIDList())

    def centre(self, vid: str) -> tuple[float, float]:
        """Footprint centre [m] of road user ``vid``, sensed or not (for script triggers)."""
        yaw = frames.yaw_from_sumo(self._s.vehicle.getAngle(vid))
        return frames.center_from_front(*self._s.vehicle.getPosition(vid), yaw, self._s.vehicle.getLength(vid))

    def command(
        self,
        vid: str,
        speed_mode: int | None = None,
        speed_mps: float | None = None,
        lane: int | None = None,
        lane_change_duration_s: float = 2.0,
        route: tuple[str, ...] | None = None,
    ) -> None:
        """A scripted manoeuvre of road user ``vid``; lane changes ignore the others ("without looking")."""
        v = self._s.vehicle
        if speed_mode is not None:
            _call(f"speed mode {speed_mode} for {vid}", v.setSpeedMode, vid, speed_mode)
        if route:
            _call(f"the route {list(route)} for {vid}", v.setRoute, vid, self._from_here(vid, route))
        if lane is not None:
            self._release_lane_changes()
            _call(f"lane-change mode 0 for {vid}", v.setLaneChangeMode, vid, 0)
            _call(f"a change to lane {lane} for {vid}", v.changeLane, vid, lane, lane_change_duration_s)
        if speed_mps is not None:
            if speed_mps > 0.0:  # faster than it rode: its type's maxSpeed (its own speed_mps) and its lane's
                self._allow_speed(vid, speed_mps)  # limit times its speed factor would cap it, silently
            _call(f"speed {speed_mps} for {vid}", v.setSpeed, vid, speed_mps)

    def _from_here(self, vid: str, route: tuple[str, ...]) -> list[str]:
        """A script's new route for road user ``vid`` as SUMO takes it, from the edge the actor is on: the
        route's first edge lies on the actor's route (the loader checks), and the actor may not have reached
        it yet (its route up to there comes first) or be on the new route already (its edges passed go)."""
        v = self._s.vehicle
        now, k = list(v.getRoute(vid)), v.getRouteIndex(vid)
        here = now[k] if 0 <= k < len(now) else None
        if here in route:
            return list(route[route.index(here) :])
        ahead = now[k:] if here is not None else []
        if route[0] in ahead:
            return ahead[: ahead.index(route[0])] + list(route)
        raise SumoError(f"SUMO refused the route {list(route)} for {vid}: it is on edge {here}, past the route's "
                        "first edge (fire the step earlier)")  # fmt: skip

    def _allow_speed(self, vid: str, speed_mps: float) -> None:
        """Raise road user ``vid``'s maximum speed, and its speed factor where its lane's limit or its class's
        desired maximum (a bicycle's 20 km/h) times the factor is below ``speed_mps`` [m/s]: SUMO caps a
        set speed at both (a departure faster than them gets the same, ``scene.actor_routes``)."""
        v = self._s.vehicle
        if speed_mps > v.getMaxSpeed(vid):
            _call(f"the maximum speed {speed_mps} for {vid}", v.setMaxSpeed, vid, speed_mps)
        allowed = v.getAllowedSpeed(vid)  # min(lane limit, desired maximum) times the speed factor
        if speed_mps > allowed > 0.0:
            factor = 1.01 * v.getSpeedFactor(vid) * speed_mps / allowed
            _call(f"a speed factor for {speed_mps} m/s for {vid}", v.setSpeedFactor, vid, factor)
