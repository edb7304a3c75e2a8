"""Frame conversions, one implementation each: reference points on a vehicle, and SUMO's angles.

cosim works with mathematical yaw (0 = east, counter-clockwise, radians) and with the centre of gravity
(the single-track model) or the footprint centre (everyone else). SUMO places and reports a vehicle
by its FRONT BUMPER centre and uses navigational angles (0 = north, clockwise, degrees). Points on one
vehicle differ by a distance along its heading:

    front bumper = CG + cg_to_front (cos yaw, sin yaw)
    footprint centre = front bumper - length / 2 (cos yaw, sin yaw)
"""

from __future__ import annotations

from math import pi
from typing import TYPE_CHECKING

from cython.cimports.libc.math import atan2, cos, sin  # libm's, called from C where compiled (setup.py)

if TYPE_CHECKING:
    from cosim.config import VehicleParams

# the factors math.radians and math.degrees multiply by (the same doubles): a product, not a Python call
RAD_PER_DEG = pi / 180.0
DEG_PER_RAD = 180.0 / pi


def along(x: float, y: float, yaw_rad: float, distance_m: float) -> tuple[float, float]:
    """The point ``distance_m`` ahead of (x, y) [m] along heading ``yaw_rad`` (behind when negative)."""
    return x + distance_m * cos(yaw_rad), y + distance_m * sin(yaw_rad)


def center_from_front(xf: float, yf: float, yaw_rad: float, length_m: float) -> tuple[float, float]:
    """Footprint centre [m] of a vehicle of ``length_m`` whose front bumper is at (xf, yf)."""
    return center_from_front_axis(xf, yf, cos(yaw_rad), sin(yaw_rad), length_m)


def center_from_front_axis(
    xf: float, yf: float, cos_yaw: float, sin_yaw: float, length_m: float
) -> tuple[float, float]:
    """:func:`center_from_front` with the heading given by its cosine and sine (the bridge has them for
    every road user every tick: computed once)."""
    d = -0.5 * length_m
    return xf + d * cos_yaw, yf + d * sin_yaw


def front_from_cg(p: VehicleParams, x: float, y: float, yaw_rad: float) -> tuple[float, float]:
    """Front-bumper centre [m] of the ego whose CG is at (x, y)."""
    d = p.cg_to_front_m  # written out, not through along(): every tick
    return x + d * cos(yaw_rad), y + d * sin(yaw_rad)


def cg_from_front(p: VehicleParams, xf: float, yf: float, yaw_rad: float) -> tuple[float, float]:
    """CG [m] of the ego whose front bumper is at (xf, yf)."""
    return along(xf, yf, yaw_rad, -p.cg_to_front_m)


def center_from_cg(p: VehicleParams, x: float, y: float, yaw_rad: float) -> tuple[float, float]:
    """Footprint centre [m] of the ego whose CG is at (x, y)."""
    return along(x, y, yaw_rad, p.cg_to_center_m)


def yaw_from_sumo(angle_deg: float) -> float:
    """Yaw [rad] of SUMO's navigational angle [deg]: ``radians(90 - angle)``, not wrapped (any branch of 2 pi)."""
    return (90.0 - angle_deg) * RAD_PER_DEG


def sumo_angle(yaw_rad: float) -> float:
    """SUMO's navigational angle [deg] (0 = north, clockwise, in [0, 360)) of a yaw [rad]."""
    return (90.0 - yaw_rad * DEG_PER_RAD) % 360.0


def wrap_angle(a_rad: float) -> float:
    """An angle [rad] wrapped into (-pi, pi]."""
    return atan2(sin(a_rad), cos(a_rad))
