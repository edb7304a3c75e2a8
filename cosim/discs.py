"""Footprint-tight barriers: each footprint covered by discs along its axis, one HOCBF per disc pair.

The circle of the paper's eq. (20)-(23) about the ego's CG, of radius ego circumradius + road-user
circumradius + margin, is 3.9 m for a bicyclist and 5.7 m for a car: wider than a lane. Here a
rectangle of length ``L`` and width ``W`` is cut into ``n`` equal pieces along its axis; piece ``i``
(length ``L/n``) lies inside the disc of radius ``hypot(L/(2n), W/2)`` about its centre, so the ``n``
discs cover the rectangle. If every pair (ego disc ``i``, road-user disc ``j``) keeps
``|p_i - q_j| >= r_i + r_j + margin``, the discs are disjoint and so are the footprints.

Ego disc ``i`` sits ``l_i`` ahead of the CG on the body axis (yaw ``psi``, yaw rate ``r``):

    p   = (x, y) + l (cos psi, sin psi)
    p'  = v t + l r m,                    t = (cos theta, sin theta), m = (-sin psi, cos psi)
    p'' = a t + v theta' n + l r' m - l r^2 (cos psi, sin psi),   n = (-sin theta, cos theta)

with ``theta = beta + psi``, ``theta' = thf + thd delta + tha a`` (:class:`cosim.vehicle.Rates`) and
``r' = rf + rd delta`` (:class:`cosim.vehicle.YawRates`, eq. 4: ``A21 beta + A22 r + B2 delta``). A road-user disc
``q`` moves with the road user's velocity ``w`` and acceleration ``alpha`` (its yaw rate is not
sensed: the disc offset turns with it only through ``w``). With ``d = p - q`` and ``e = p' - w``:

    h   = d.d - R^2,     h' = 2 d.e,     h'' = 2 e.e + 2 d.(p'' - alpha)
    L_g L_f h (steer) = 2 d.(v thd n + l rd m),   (accel) = 2 d.(t + v tha n)

**Distance form** (``[gains] disc_barrier = "distance"``): ``h = |d| - R`` instead of ``|d|^2 - R^2``,
smooth wherever ``|d| > 0``. From the squared form's terms ``H = rho^2 - R^2`` (``rho = |d|``):

    h = rho - R,   h' = H' / (2 rho),   h'' = H'' / (2 rho) - H'^2 / (4 rho^3)

so ``L_f^2 h = L_f^2 H / (2 rho) - H'^2 / (4 rho^3)`` and ``L_g L_f h = L_g L_f H / (2 rho)``. With the same
class-K gains the condition binds where the distance beyond ``R`` falls below about ``2 c / p`` (closing
speed ``c``), not about ``4 c rho / p (rho + R)`` as in the squared form (16.4 m against 10.7 m at ``c`` = 8 m/s,
``p`` = 1.5 1/s, ``R`` = 2.04 m): later, and in metres, not square metres.

**Collision-cone form** (``[gains] disc_barrier = "cone"``, beyond the paper): a barrier on the relative
velocity rather than the distance. The pair cannot touch while ``e`` points outside the cone from ``q``'s
disc of radius ``R`` (or away from it):

    h = d.e + |e| S,   S = sqrt(d.d - R^2)
    h' = e.e + |e| d.e / S + g.e',   g = d + (S / |e|) e,   e' = p'' - alpha

``e'`` holds the inputs (``v thd n + l rd m`` per rad of steer, ``t + v tha n`` per m/s^2), so ``h`` is of
relative degree one: its condition is ``h' + k h >= 0`` (:func:`cosim.barriers.first_order`), ``k`` the
slower root of ``s^2 + a3 s + a4`` (1.5 1/s with the default gains). Far from the road user the cone is
narrow and a small steer leaves it, so the condition asks for a gentle early turn where the distance
forms ask for nothing and then for more than the steer can give; "early" within the pair horizon of
:class:`cosim.constraints.RoadUserDiscs` (a pair has a row from 1 s of closing plus 10 m beyond ``R``:
18 m at 8 m/s), which the cone shares with the other forms. ``|e|`` is taken as ``sqrt(e.e +
EPS_MPS^2)`` (smooth at ``e = 0``; it admits an approach slower than about ``EPS_MPS`` until ``S`` is 0,
where ``h = d.e`` forbids any approach) and ``S`` as at least ``S_MIN_M``.

In the kinematic model near standstill ``r`` follows the steer algebraically; there ``r'`` is taken
as 0 (the offset's share of ``p''``, ``l r'``, is small at walking pace; :func:`cosim.vehicle.yaw_rates`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from cosim.barriers import FirstOrder, Terms
from cosim.vehicle import Rates, State, YawRates

MAX_DISCS = 8  # per footprint; more only shrinks the radius towards W/2
EPS_MPS = 0.1  # collision-cone form: |e| smoothed at e = 0 [m/s]
S_MIN_M = 1e-3  # collision-cone form: the tangent length S kept above this [m] (the discs touch at 0)


@dataclass(frozen=True)
class DiscCover:
    """Discs along a footprint's axis: centres ``offsets_m`` [m] ahead of the reference point, one radius."""

    offsets_m: tuple[float, ...]
    radius_m: float

    def __post_init__(self) -> None:
        if not 1 <= len(self.offsets_m) <= MAX_DISCS:
            raise ValueError(f"a disc cover has 1 to {MAX_DISCS} discs, got {len(self.offsets_m)}")
        if not (math.isfinite(self.radius_m) and self.radius_m > 0):
            raise ValueError(f"radius_m must be positive and finite, got {self.radius_m}")


def disc_count(length_m: float, width_m: float) -> int:
    """Discs for a ``length_m`` x ``width_m`` footprint: pieces about as long as wide (``ceil(L/W)``)."""
    return max(1, min(MAX_DISCS, math.ceil(length_m / width_m - 1e-9)))


def cover(length_m: float, width_m: float, centre_ahead_m: float = 0.0, n: int | None = None) -> DiscCover:
    """The ``n``-disc cover (default :func:`disc_count`) of a footprint whose centre is ``centre_ahead_m``
    [m] ahead of the reference point (the CG for the ego, the footprint centre for a road user)."""
    if not (length_m > 0 and width_m > 0):
        raise ValueError(f"a footprint needs a positive length and width, got {length_m} x {width_m}")
    n = disc_count(length_m, width_m) if n is None else n
    half = 0.5 * length_m / n
    offsets = tuple(centre_ahead_m - 0.5 * length_m + (2 * i + 1) * half for i in range(n))
    return DiscCover(offsets, math.hypot(half, 0.5 * width_m))


class MovingPoint(NamedTuple):
    """A road-user disc centre: position [m], velocity [m/s], acceleration [m/s^2]."""

    x: float
    y: float
    vx: float
    vy: float
    ax: float
    ay: float


def actor_discs(centre: MovingPoint, heading_rad: float, cov: DiscCover) -> list[MovingPoint]:
    """The disc centres of a road user whose footprint centre is ``centre`` and yaw ``heading_rad``, each
    moving with the road user's velocity and acceleration."""
    ch, sh = math.cos(heading_rad), math.sin(heading_rad)
    return [centre._replace(x=centre.x + o * ch, y=centre.y + o * sh) for o in cov.offsets_m]


class EgoMotion(NamedTuple):
    """The ego at one tick as the disc barriers need it: state, speed [m/s], heading-rate and yaw
    acceleration terms of the design model, and whether acceleration is an input."""

    s: State
    v: float
    rt: Rates
    yr: YawRates
    accel_input: bool


def distance_form(t: Terms, radius_m: float) -> Terms:
    """The terms of ``h = |d| - radius_m`` [m] from those of ``H = |d|^2 - radius_m^2`` (:func:`disc_pair`)."""
    rho = math.sqrt(max(t.value + radius_m * radius_m, 1e-12))
    inv = 0.5 / rho
    return Terms(
        value=rho - radius_m,
        d1=t.d1 * inv,
        lf2=t.lf2 * inv - 2.0 * t.d1 * t.d1 * inv**3,
        lglf=t.lglf * inv,
        lga=t.lga * inv,
    )


class PairMotion(NamedTuple):
    """One disc pair at one tick: the ego's velocity heading ``theta`` and yaw ``psi`` (cosines and sines),
    ``d = p - q`` [m] and ``e = p' - w`` [m/s] (module docstring)."""

    ct: float
    st: float
    cp: float
    sp: float
    dx: float
    dy: float
    ex: float
    ey: float


def pair_motion(ego: EgoMotion, ahead_m: float, q: MovingPoint) -> PairMotion:
    """Where the ego disc ``ahead_m`` [m] ahead of the CG is and moves relative to the road-user disc ``q``."""
    s, v = ego.s, ego.v
    th = s.beta + s.psi
    ct, st = math.cos(th), math.sin(th)
    cp, sp = math.cos(s.psi), math.sin(s.psi)
    return PairMotion(
        ct, st, cp, sp,
        s.x + ahead_m * cp - q.x, s.y + ahead_m * sp - q.y,
        v * ct - ahead_m * s.r * sp - q.vx, v * st + ahead_m * s.r * cp - q.vy,
    )  # fmt: skip


def disc_pair(ego: EgoMotion, ahead_m: float, q: MovingPoint, radius_m: float) -> Terms:
    """``h = |p - q|^2 - radius^2`` for the ego disc ``ahead_m`` [m] ahead of the CG and the road-user
    disc ``q``; ``radius_m`` is the sum of both discs' radii and the margin. Terms as in :mod:`cosim.barriers`."""
    s, v, rt, yr, accel_input = ego
    ct, st, cp, sp, dx, dy, ex, ey = pair_motion(ego, ahead_m, q)
    d_n = -dx * st + dy * ct  # d . n (normal to the velocity)
    d_t = dx * ct + dy * st  # d . t
    d_m = -dx * sp + dy * cp  # d . m (normal to the body axis)
    d_b = dx * cp + dy * sp  # d . body axis
    drift = v * rt.thf * d_n + ahead_m * yr.rf * d_m - ahead_m * s.r * s.r * d_b - dx * q.ax - dy * q.ay
    return Terms(
        value=dx * dx + dy * dy - radius_m * radius_m,
        d1=2.0 * (dx * ex + dy * ey),
        lf2=2.0 * (ex * ex + ey * ey) + 2.0 * drift,
        lglf=2.0 * (v * rt.thd * d_n + ahead_m * yr.rd * d_m),
        lga=(2.0 * d_t if accel_input else 0.0) + 2.0 * v * rt.tha * d_n,
    )


def disc_pair_cone(ego: EgoMotion, ahead_m: float, q: MovingPoint, radius_m: float) -> FirstOrder:
    """The collision-cone barrier ``h = d.e + |e| S`` of the ego disc ``ahead_m`` [m] ahead of the CG and the
    road-user disc ``q`` (module docstring); ``radius_m`` is the pair's radius [m]."""
    s, v, rt, yr, accel_input = ego
    ct, st, cp, sp, dx, dy, ex, ey = pair_motion(ego, ahead_m, q)
    e_norm = math.sqrt(ex * ex + ey * ey + EPS_MPS * EPS_MPS)
    tangent2 = dx * dx + dy * dy - radius_m * radius_m
    tangent = math.sqrt(max(tangent2, S_MIN_M * S_MIN_M))
    d_e = dx * ex + dy * ey
    k = tangent / e_norm
    gx, gy = dx + k * ex, dy + k * ey  # dh/de
    # e' = a t + v theta' n + l r' m - l r^2 b - alpha, t = (ct, st), n = (-st, ct), m = (-sp, cp), b = (cp, sp)
    drift_x = -v * rt.thf * st - ahead_m * yr.rf * sp - ahead_m * s.r * s.r * cp - q.ax
    drift_y = v * rt.thf * ct + ahead_m * yr.rf * cp - ahead_m * s.r * s.r * sp - q.ay
    steer_x, steer_y = -v * rt.thd * st - ahead_m * yr.rd * sp, v * rt.thd * ct + ahead_m * yr.rd * cp
    accel_x, accel_y = -v * rt.tha * st, v * rt.tha * ct
    if accel_input:
        accel_x, accel_y = accel_x + ct, accel_y + st
    tangent_rate = d_e / tangent if tangent2 > S_MIN_M * S_MIN_M else 0.0  # S' = d.e / S
    return FirstOrder(
        value=d_e + e_norm * tangent,
        lf=ex * ex + ey * ey + e_norm * tangent_rate + gx * drift_x + gy * drift_y,
        lg_steer=gx * steer_x + gy * steer_y,
        lg_accel=gx * accel_x + gy * accel_y,
    )
