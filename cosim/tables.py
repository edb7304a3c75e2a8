"""The output tables, one typed definition each: the tick loop records these rows, the CSV columns and
every reader (metrics, report, bench) derive from them.

- :class:`TickRow`: ``timeseries.csv``, one row per tick; the footprint centre (``ego_cx_m``,
  ``ego_cy_m``) is derived after the run (:data:`TIMESERIES_DERIVED`).
- :class:`ActorRow`: ``actors.csv``, one row per tick per road user or static obstacle; the centre
  distance and footprint gap are derived after the run (:data:`ACTORS_DERIVED`).
- :class:`SummaryRow`: ``summary.csv``, one row per run.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import NamedTuple


class TickRow(NamedTuple):
    """One tick of a run: the ego's state at ``t_s`` and what the controller did with it."""

    t_s: float  # tick label k dt [s]
    ego_x_m: float  # CG [m]
    ego_y_m: float
    ego_psi_rad: float  # yaw
    ego_beta_rad: float  # side-slip angle
    ego_r_radps: float  # yaw rate
    ego_v_mps: float  # speed
    steer_rad: float  # front steer applied this tick (after the actuation delay)
    slack: float  # tracking slack of the QP (NaN on a last-resort tick: no QP solution)
    lateral_error_m: float  # signed offset from the reference path, left positive
    goal_distance_m: float  # distance of the CG to the goal point (the path's end unless a goal is set)
    # "solved", "relaxed", "relaxed_retry", or on a last-resort tick the failed relaxed solve's status
    # ("nonfinite": it solved to non-finite values), or "nonfinite_data" (non-finite QP data, no solve)
    qp_status: str
    fallback: bool  # the last-resort steer and braking ran
    solve_us: float  # PIQP setup + solve wall time [us], all solves of the tick
    controller_us: float  # tracking + barrier terms + QP assembly + PIQP [us]
    step_us: float  # the whole tick [us]
    sumo_step_us: float  # SUMO's step alone (SumoBridge.step) [us]
    accel_mps2: float  # longitudinal acceleration applied (0 for the constant-speed plant)
    lat_accel_mps2: float  # v theta' of the design model (linear tyres) at the applied inputs
    relaxed: bool  # the hard QP's solution was not applied: the relaxed QP's, or the last resort's (fallback)
    kinematic: bool  # the plant integrated the kinematic single-track model this tick
    yield_to: str  # the road user the ego waits for at a turn this tick (cosim.passing yield rule), else ""


TIMESERIES_DERIVED = ("ego_cx_m", "ego_cy_m")  # footprint centre [m], from the CG and the yaw
# lane use of the ego's footprint (cosim.lanes), derived after the run: more than 0.01 m^2 of it in an
# oncoming car lane, a bike lane, a sidewalk, a junction; outside all pavement; outside the drivable road
LANE_USE_COLUMNS = ("oncoming", "bike_lane", "sidewalk", "junction", "off_pavement", "offroad")
# each axle's slip angle [rad] and friction use |Fy| / (mu Fz) [-] under the plant's tyre model, at the
# tick's state and applied steer (cosim.tyres), derived after the run
# the plant's axles per tick, and the lateral acceleration its tyres give (cosim.metrics.axle_columns)
AXLE_COLUMNS = ("front_slip_rad", "rear_slip_rad", "front_friction_use", "rear_friction_use", "tyre_lat_accel_mps2")
TIMESERIES_COLUMNS = (
    *TickRow._fields[:3], *TIMESERIES_DERIVED, *TickRow._fields[3:], *AXLE_COLUMNS, *LANE_USE_COLUMNS
)  # fmt: skip


class ActorRow(NamedTuple):
    """One road user (or static obstacle) at one tick, as SUMO has it (true, not as sensed)."""

    t_s: float
    actor: str  # SUMO id
    kind: str  # SUMO vClass, or "static"
    x_m: float  # footprint centre [m]
    y_m: float
    heading_rad: float  # yaw
    length_m: float
    width_m: float
    speed_mps: float
    vx_mps: float
    vy_mps: float
    # barrier_shape = "circle": the radius of its circle about the ego's CG, and h = |p_ego - p_actor|^2 -
    # radius^2 [m^2] at the true positions; "discs": the disc pairs' radius and the smallest h over the
    # pairs (in m with disc_barrier = "distance")
    barrier_radius_m: float
    h: float


ACTORS_DERIVED = ("center_distance_m", "gap_m")  # ego to actor: centres, footprints (0 on overlap) [m]
# time to collision [s] at constant velocities, footprint-based (cosim.ssm): 0 on overlap, empty when
# they do not meet within the horizon (10 s)
ACTORS_COLUMNS = (*ActorRow._fields[:9], *ACTORS_DERIVED, *ActorRow._fields[9:], "ttc_s")


@dataclass(frozen=True)
class SummaryRow:
    """One run. A run that could not run has ``status = "error: ..."`` and every metric empty."""

    scenario: str
    controller: str
    collided: bool | str  # any footprint overlap ("" for a failed run)
    min_center_distance_m: float
    min_gap_m: float
    t_min_s: float  # when the minimum gap occurred
    closest_actor: str
    max_lateral_error_m: float
    rms_lateral_error_m: float
    final_lateral_error_m: float
    final_goal_distance_m: float
    qp_failed_ticks: int  # ticks whose hard QP was not solved: relaxed_ticks + fallback_ticks
    relaxed_ticks: int  # ticks that applied the relaxed QP's solution
    relaxed_standing_ticks: int  # ... of them with the ego standing (below metrics.STANDING_MPS): it cannot back away
    fallback_ticks: int  # ticks that applied the last resort (PIQP failed on the relaxed QP and its retry too)
    qp_status_counts: str  # every QP status of the run with its tick count, e.g. "solved=1013 relaxed=87"
    min_h_solved: float  # smallest h at a tick whose hard QP was solved (road users entered unsafe left out)
    min_speed_mps: float
    standing_s: float  # time the ego stood (speed below metrics.STANDING_MPS) [s]
    final_standing_s: float  # how long it had stood when the run ended, 0 if it was moving [s]
    max_lat_accel_mps2: float  # of the design model (linear tyres) at the applied inputs: what its friction rows bound
    max_tyre_lat_accel_mps2: float  # of the plant: its tyres' lateral force over its mass (at most about mu g, Fiala)
    max_abs_steer_rad: float
    max_steer_rate_radps: float
    max_decel_mps2: float
    max_front_friction_use: float  # largest |Fy| / (mu Fz) of the front axle (above 1: beyond the road's grip)
    max_rear_friction_use: float
    offroad_ticks: int  # ticks with more than 0.01 m^2 of the footprint off the drivable road (car lanes, junctions)
    oncoming_ticks: int  # ... in a car lane that runs against the reference path
    bike_lane_ticks: int  # ... in a bike lane
    sidewalk_ticks: int  # ... on a sidewalk
    off_pavement_ticks: int  # ... beyond every lane and junction
    yield_ticks: int  # ticks the ego waited at a turn for a road user (timeseries yield_to, cosim.passing)
    median_solve_us: float
    median_controller_us: float
    ticks: int
    end_reason: str  # duration | goal | end_of_path
    ego_length_m: float
    ego_width_m: float
    status: str  # "ok", "error: <one line>", "timeout: ...", "worker died: ..." or "interrupted"
    # surrogate safety measures (cosim.ssm); empty where undefined (no meeting, no conflict, no contact)
    min_ttc_s: float  # smallest time to collision over every road user and tick
    pet_s: float  # smallest post-encroachment time at the conflict area of the two paths
    t_first_contact_s: float  # first tick with a footprint overlap
    impact_speed_mps: float  # relative speed at first contact
    # ticks at which a road user sensed with h < 0 from its first sensed tick on has not yet reached h >= 0
    entered_unsafe_ticks: int
    # crash-script steps whose trigger never held (their manoeuvre did not happen: the crash was not staged)
    unfired_script_steps: int

    @classmethod
    def failed(cls, scenario: str, controller: str, error: str) -> SummaryRow:
        """The row of a run that could not run: every metric empty, the error in ``status``."""
        nan = dict.fromkeys(SUMMARY_COLUMNS, math.nan)
        nan.update(scenario=scenario, controller=controller, collided="", closest_actor="", end_reason="")
        return cls(**{**nan, "status": f"error: {error}"})

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


SUMMARY_COLUMNS = tuple(f.name for f in dataclasses.fields(SummaryRow))
TIMING_COLUMNS = ("median_solve_us", "median_controller_us")  # differ between runs of the same input
SUMMARY_INT_COLUMNS = tuple(f.name for f in dataclasses.fields(SummaryRow) if f.type == "int")  # counts


def for_display(df):
    """A copy of summary rows ``df`` (a DataFrame) for printed and Markdown tables: the integer columns as
    integers where a failed or interrupted run left them empty (reading makes such a column float)."""
    out = df.copy()
    for c in SUMMARY_INT_COLUMNS:
        if c in out.columns and out[c].dtype.kind == "f" and (out[c].dropna() % 1 == 0).all():
            out[c] = ["" if math.isnan(v) else int(v) for v in out[c]]
    return out
