"""HOCLF and HOCBF terms for the single-track model (pure functions, no SUMO).

Every function returns ``Terms(value, d1, lf2, lglf, lga)`` of a relative-degree-two function ``phi`` of
the state of :mod:`cosim.vehicle` (eq. 4), so that along the dynamics

    phi'' = lf2 + lglf * delta,        phi' = d1  (delta does not enter phi').

With ``theta = beta + psi`` the heading of the velocity, ``theta' = A11 beta + (A12 + 1) r + B1 delta``.

Goal point, paper eq. (15)-(18): ``V = |p - g|^2``.
Circular obstacle, paper eq. (20)-(23), extended to a moving obstacle at ``o(t)`` with velocity ``w`` and
acceleration ``alpha`` (the paper freezes the obstacle; its eq. 17 also lacks a factor ``r`` that its
twin eq. 22 has). With ``d = p - o`` and ``e = v (cos theta, sin theta) - w``:

    h = d.d - R^2,   h' = 2 d.e,   h'' = 2 e.e + 2 d.e',
    e' = v theta' (-sin theta, cos theta) - alpha,
    L_g L_f h = 2 v B1 (-d_x sin theta + d_y cos theta).

The goal point is the obstacle case with ``w = alpha = 0`` and ``R = 0``.

With speed as a state and acceleration ``a`` as a second input (controller ``hoclf-hocbf-brake``),
``theta' = thf + thd delta + tha a`` (:class:`cosim.vehicle.Rates`) and each function also returns
``lga``, the coefficient of ``a`` in ``phi''``; the ``*_rates`` functions take that general form.

Cross-track error (beyond the paper): ``V = e_y^2`` with the signed lateral offset ``e_y`` from a reference
path of heading ``psi_p`` and curvature ``kappa`` at the projection point (Frenet frame, kappa locally
constant). With ``chi = theta - psi_p``:

    e_y' = v sin chi,   psi_p' = kappa v cos chi / (1 - kappa e_y),
    e_y'' = v cos chi (theta' - psi_p'),
    V' = 2 e_y e_y',    V'' = 2 e_y'^2 + 2 e_y e_y''.

The constraint rows built from these terms (eq. 19 and 24) are

    HOCLF:  lf2 + lglf delta + a1 d1 + a2 value <= slack
    HOCBF:  lf2 + lglf delta + a3 d1 + a4 value >= 0
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import cython
from cython.cimports.libc.math import cos, sin, sqrt  # libm's, called from C where compiled (setup.py)

from cosim.tuples import new_tuple
from cosim.vehicle import Coefficients, Rates, State

if TYPE_CHECKING:
    from cosim.reference import Projection


class Terms(NamedTuple):
    """Value and Lie derivatives of a relative-degree-two function of the ego state."""

    value: float  # phi
    d1: float  # L_f phi = phi'
    lf2: float  # L_f^2 phi
    lglf: float  # L_g L_f phi (coefficient of delta in phi'')
    lga: float = 0.0  # coefficient of the acceleration input in phi'' (0 at constant speed)


class FirstOrder(NamedTuple):
    """A barrier of relative degree one and its derivative ``h' = lf + lg_steer delta + lg_accel a``."""

    value: float  # h
    lf: float  # L_f h
    lg_steer: float  # L_g h per rad of steer
    lg_accel: float = 0.0  # L_g h per m/s^2 of acceleration (0 at constant speed)


def first_order(t: FirstOrder, rate: float, a4: float) -> Terms:
    """The QP row of a relative-degree-one barrier, ``h' + rate h >= 0``, as :class:`Terms` of the HOCBF
    row ``lf2 + lglf delta + lga a + a3 d1 + a4 value >= 0`` (eq. 24) that every barrier row is written
    in: ``value = h``, ``d1 = 0`` (so ``a3`` drops out), ``lf2 = L_f h + (rate - a4) h``. ``rate`` [1/s]:
    its class-K gain; ``a4``: the HOCBF gain the controller applies to ``value``."""
    return Terms(t.value, 0.0, t.lf + (rate - a4) * t.value, t.lg_steer, t.lg_accel)


def slower_root(a3: float, a4: float) -> float:
    """The slower root ``p`` of ``s^2 + a3 s + a4`` (the HOCBF gains ``a3 = p1 + p2``, ``a4 = p1 p2``) [1/s];
    the real part where the roots are complex."""
    disc = a3 * a3 - 4.0 * a4
    return 0.5 * (a3 - sqrt(disc)) if disc >= 0 else 0.5 * a3


class Circle(NamedTuple):
    """A barrier circle: centre [m], velocity [m/s], acceleration [m/s^2], radius [m]."""

    x: float
    y: float
    vx: float = 0.0
    vy: float = 0.0
    ax: float = 0.0
    ay: float = 0.0
    radius: float = 0.0


class Lateral(NamedTuple):
    """The lateral offset ``e_y`` from a path and its derivatives, ``e_y'' = drift + per_steer delta + per_accel a``."""

    e_y: float  # [m], left positive
    rate: float  # e_y' [m/s]
    drift: float  # [m/s^2]
    per_steer: float  # [m/s^2 per rad]
    per_accel: float  # [1 per m/s^2 of acceleration]


def paper_rates(s: State, c: Coefficients) -> Rates:
    """``theta'`` of eq. (4) at constant speed: ``A11 beta + (A12 + 1) r + B1 delta``."""
    return Rates(c.a11 * s.beta + (c.a12 + 1.0) * s.r, c.b1, 0.0)


def circle(s: State, c: Coefficients, v: float, o: Circle) -> Terms:
    """``h = |p - o|^2 - R^2`` for circle ``o``, eq. (20)-(23) with the moving-obstacle terms.

    With ``o``'s velocity and acceleration zero it is eq. (20)-(23) exactly. Constant speed (the paper's
    model); :func:`circle_rates` is the general form.
    """
    return circle_rates(s, v, paper_rates(s, c), False, o, o.radius)


def circle_rates(s: State, v: float, rt: Rates, accel_input: bool, o: Circle, radius: float) -> Terms:
    """The barrier of a circle of ``radius`` [m] about ``o``, for ``theta' = thf + thd delta + tha a`` and,
    when ``accel_input``, ``v' = a``. ``o``: anything with a position ``x, y`` [m], velocity ``vx, vy``
    [m/s] and acceleration ``ax, ay`` [m/s^2] (a :class:`Circle`, or a road user as sensed); its own
    ``radius`` is not read.

    ``h'' = 2 e.e + 2 d.(a t + v theta' n - alpha)`` with ``t = (cos theta, sin theta)``, ``n = (-sin, cos)``.
    """
    return circles_rates(s, v, rt, accel_input, (o,), (radius,))[0]


KINEMATICS = ("x", "y", "vx", "vy", "ax", "ay")  # what circles_rates reads of an obstacle
_KINEMATICS_AT = cython.declare(dict, {})  # per obstacle class met: where it holds them, or None


@cython.cfunc
def _kinematics_at(cls: type) -> tuple:
    """Where a NamedTuple class ``cls`` holds :data:`KINEMATICS` (a :class:`Circle`, a road user as sensed),
    or None for a class that is not such a NamedTuple."""
    if cls not in _KINEMATICS_AT:
        fields = getattr(cls, "_fields", ())
        ok = issubclass(cls, tuple) and all(f in fields for f in KINEMATICS)
        _KINEMATICS_AT[cls] = tuple(fields.index(f) for f in KINEMATICS) if ok else None
    return _KINEMATICS_AT[cls]


# fmt: off
@cython.locals(v=cython.double, th=cython.double, ct=cython.double, st=cython.double, vx=cython.double,
               vy=cython.double, lf2_turn=cython.double, lglf_per_cross=cython.double, lga_per_cross=cython.double,
               along_gain=cython.double, x=cython.double, y=cython.double, radius=cython.double, ox=cython.double,
               oy=cython.double, ovx=cython.double, ovy=cython.double, oax=cython.double, oay=cython.double,
               dx=cython.double, dy=cython.double, ex=cython.double, ey=cython.double, cross=cython.double,
               along=cython.double, at=tuple, ot=tuple, i_x=cython.Py_ssize_t, i_y=cython.Py_ssize_t,
               i_vx=cython.Py_ssize_t, i_vy=cython.Py_ssize_t, i_ax=cython.Py_ssize_t, i_ay=cython.Py_ssize_t,
               ego=tuple, rtt=tuple)
# fmt: on
def circles_rates(
    s: State, v: float, rt: Rates, accel_input: bool, obstacles: Sequence[Circle], radii: Sequence[float]
) -> list[Terms]:
    """:func:`circle_rates` of every circle ``obstacles[i]`` of radius ``radii[i]`` [m]; what depends on the
    ego alone (its velocity's heading, the heading-rate terms) is computed once for all of them."""
    ego, rtt = cython.cast(tuple, s), cython.cast(tuple, rt)  # by position: State (beta, r, x, y, psi), Rates
    th = ego[0] + ego[4]
    ct, st = cos(th), sin(th)
    vx, vy = v * ct, v * st  # the ego's velocity
    lf2_turn = v * rtt[0]  # d.n's coefficient in h''/2: the drift of the velocity's heading (thf)
    lglf_per_cross = 2.0 * v * rtt[1]  # thd
    lga_per_cross = 2.0 * v * rtt[2]  # tha
    along_gain = 2.0 if accel_input else 0.0  # v' = a: h'' gains 2 d.t a
    x, y = ego[2], ego[3]
    out = []
    cls, at = None, None
    for o, radius in zip(obstacles, radii, strict=True):
        if type(o) is not cls:  # where this class holds the kinematics (the list's first, most often all)
            cls = type(o)
            at = _kinematics_at(cls)
            if at is not None:
                i_x, i_y, i_vx, i_vy, i_ax, i_ay = at
        if at is None:  # not a NamedTuple with those fields: by name
            ox, oy, ovx, ovy, oax, oay = o.x, o.y, o.vx, o.vy, o.ax, o.ay
        else:  # by position (tuple's own indexing; a NamedTuple's field by name costs a Python-level lookup)
            ot = cython.cast(tuple, o)
            ox, oy, ovx, ovy, oax, oay = ot[i_x], ot[i_y], ot[i_vx], ot[i_vy], ot[i_ax], ot[i_ay]
        dx, dy = x - ox, y - oy
        ex, ey = vx - ovx, vy - ovy
        cross = -dx * st + dy * ct  # d . n
        along = dx * ct + dy * st  # d . t
        out.append(
            new_tuple(Terms, (
                dx * dx + dy * dy - radius * radius,  # value
                2.0 * (dx * ex + dy * ey),  # d1
                2.0 * (ex * ex + ey * ey) + 2.0 * (lf2_turn * cross - dx * oax - dy * oay),  # lf2
                lglf_per_cross * cross,  # lglf
                along_gain * along + lga_per_cross * cross,  # lga
            ))
        )  # fmt: skip
    return out


def goal_point(s: State, c: Coefficients, v: float, gx: float, gy: float) -> Terms:
    """HOCLF ``V = (x - xg)^2 + (y - yg)^2`` of eq. (15)-(18) for a fixed goal ``(gx, gy)`` [m]."""
    return circle(s, c, v, Circle(gx, gy))


# fmt: off
@cython.locals(v=cython.double, e_y=cython.double, kappa=cython.double, chi=cython.double, sc=cython.double,
               cc=cython.double, psi_path_rate=cython.double, st=tuple, pt=tuple, rtt=tuple, beta=cython.double,
               psi=cython.double, psi_path=cython.double, thf=cython.double, thd=cython.double,
               tha=cython.double)
# fmt: on
def lateral(s: State, v: float, rt: Rates, accel_input: bool, pr: Projection) -> Lateral:
    """Derivatives of the lateral offset ``pr.e_y_m`` [m] from a path (heading ``pr.psi_rad``, curvature
    ``pr.kappa_per_m``): ``e_y' = v sin chi``, ``e_y'' = a sin chi + v cos chi (theta' - psi_p')``, chi = theta - psi_p.
    """
    st, pt, rtt = cython.cast(tuple, s), cython.cast(tuple, pr), cython.cast(tuple, rt)  # by position:
    beta, psi, e_y, psi_path, kappa = st[0], st[4], pt[1], pt[2], pt[3]  # State, Projection
    thf, thd, tha = rtt[0], rtt[1], rtt[2]  # Rates
    chi = beta + psi - psi_path
    sc, cc = sin(chi), cos(chi)
    psi_path_rate = kappa * v * cc / (1.0 - kappa * e_y)
    return new_tuple(Lateral, (
        e_y,
        v * sc,
        v * cc * (thf - psi_path_rate),
        v * cc * thd,
        (sc if accel_input else 0.0) + v * cc * tha,
    ))


def cross_track(s: State, c: Coefficients, v: float, pr: Projection) -> Terms:
    """HOCLF ``V = e_y^2`` on the lateral error from a path (``pr``: the projection on it).

    ``kappa`` [1/m] positive turns left. Constant speed (the paper's model); :func:`cross_track_rates`
    is the general form.
    """
    return cross_track_rates(lateral(s, v, paper_rates(s, c), False, pr))


def cross_track_rates(lat: Lateral) -> Terms:
    """``V = e_y^2``: ``V' = 2 e e'``, ``V'' = 2 e'^2 + 2 e e''``."""
    e, de = lat.e_y, lat.rate
    return Terms(
        e * e, 2.0 * e * de, 2.0 * de * de + 2.0 * e * lat.drift, 2.0 * e * lat.per_steer, 2.0 * e * lat.per_accel
    )


def road_edges(lat: Lateral, left_m: float, right_m: float) -> tuple[Terms, Terms]:
    """Road-edge barriers ``h_l = left - e_y >= 0`` and ``h_r = e_y - right >= 0`` (offsets from the path [m]).

    ``left_m`` and ``right_m`` are where the ego's CG may go: the drivable edges less half its width
    and a margin. The edges are taken as locally parallel to the path.
    """
    e, de, ddf, ddd, dda = lat
    return new_tuple(Terms, (left_m - e, -de, -ddf, -ddd, -dda)), new_tuple(Terms, (e - right_m, de, ddf, ddd, dda))


# fmt: off
@cython.locals(lam=cython.double, e_y=cython.double, rate=cython.double, drift=cython.double,
               per_steer=cython.double, per_accel=cython.double, sig=cython.double)
# fmt: on
def sliding(lat: Lateral, lam: float) -> tuple[float, float, float, float, float]:
    """CLF ``V = sigma^2`` on the sliding variable ``sigma = e_y' + lam e_y`` (beyond the paper).

    ``sigma`` is relative degree one in the steer, so ``V' = 2 sigma (e_y'' + lam e_y')`` holds the input
    wherever ``sigma != 0``; on ``sigma = 0`` the error decays as ``exp(-lam t)``. Returns
    ``(V, L_f V, L_g V for delta, L_g V for a, sigma)``.
    """
    e_y, rate, drift, per_steer, per_accel = lat
    sig = rate + lam * e_y
    return (
        sig * sig,
        2.0 * sig * (drift + lam * rate),
        2.0 * sig * per_steer,
        2.0 * sig * per_accel,
        sig,
    )
