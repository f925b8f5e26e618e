"""Angles and frames: the one place where angles wrap and frames change.

Conventions (Fossen 2011, Ch. 2): world frame NED (x north, y east, z down); body frame FRD
(x forward, y starboard, z down); Euler angles zyx (roll phi, pitch theta, yaw psi), yaw from
true north, clockwise positive. Every function works on scalars or on arrays with any leading
(batch) dimensions; vectors are on the last axis.

Other frames enter only through the named converters below: ROS FLU (x forward, y left, z up,
REP-103) and ENU (x east, y north, z up).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

TWO_PI = 2.0 * math.pi


def ssa(angle: ArrayLike) -> NDArray[np.float64] | float:
    """Smallest signed angle: wrap `angle` [rad] to [-pi, pi).

    Fossen 2011, Eq 2.3 ("ssa"). Scalars in give a float out.
    """
    if np.isscalar(angle):
        a = (float(angle) + math.pi) % TWO_PI - math.pi
        return a
    a = np.asarray(angle, dtype=float)
    return (a + np.pi) % TWO_PI - np.pi


def rot2(psi: ArrayLike) -> NDArray[np.float64]:
    """2-D rotation body (x fwd, y stbd) -> NED (north, east) by heading psi [rad].

    [N, E]^T = R(psi) [x, y]^T with R = [[cos, -sin], [sin, cos]] (Fossen 2011, Eq 2.18
    restricted to yaw). Shape (..., 2, 2).
    """
    psi = np.asarray(psi, dtype=float)
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def rot_zyx(phi: ArrayLike, theta: ArrayLike, psi: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrix R_b^n(Theta) body FRD -> NED for zyx Euler angles (Fossen 2011, Eq 2.18).

    Shape (..., 3, 3).
    """
    phi, theta, psi = (np.asarray(a, dtype=float) for a in (phi, theta, psi))
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cpsi, spsi = np.cos(psi), np.sin(psi)
    r = np.empty(np.broadcast(phi, theta, psi).shape + (3, 3))
    r[..., 0, 0] = cpsi * cth
    r[..., 0, 1] = -spsi * cphi + cpsi * sth * sphi
    r[..., 0, 2] = spsi * sphi + cpsi * cphi * sth
    r[..., 1, 0] = spsi * cth
    r[..., 1, 1] = cpsi * cphi + sphi * sth * spsi
    r[..., 1, 2] = -cpsi * sphi + sth * spsi * cphi
    r[..., 2, 0] = -sth
    r[..., 2, 1] = cth * sphi
    r[..., 2, 2] = cth * cphi
    return r


def euler_rate_matrix(phi: ArrayLike, theta: ArrayLike) -> NDArray[np.float64]:
    """T_Theta: body rates [p, q, r] -> Euler rates (Fossen 2011, Eq 2.41). Singular at theta = +-90 deg."""
    phi, theta = np.asarray(phi, dtype=float), np.asarray(theta, dtype=float)
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, tth = np.cos(theta), np.tan(theta)
    t = np.zeros(np.broadcast(phi, theta).shape + (3, 3))
    t[..., 0, 0] = 1.0
    t[..., 0, 1] = sphi * tth
    t[..., 0, 2] = cphi * tth
    t[..., 1, 1] = cphi
    t[..., 1, 2] = -sphi
    t[..., 2, 1] = sphi / cth
    t[..., 2, 2] = cphi / cth
    return t


def body_to_ned_2d(xy_body: ArrayLike, psi: ArrayLike) -> NDArray[np.float64]:
    """Rotate planar body vectors (x fwd, y stbd) to (north, east) with heading psi [rad]."""
    v = np.asarray(xy_body, dtype=float)
    psi = np.asarray(psi, dtype=float)
    c, s = np.cos(psi), np.sin(psi)
    x, y = v[..., 0], v[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], -1)


def ned_to_body_2d(ne: ArrayLike, psi: ArrayLike) -> NDArray[np.float64]:
    """Inverse of `body_to_ned_2d`: (north, east) -> body (x fwd, y stbd)."""
    v = np.asarray(ne, dtype=float)
    psi = np.asarray(psi, dtype=float)
    c, s = np.cos(psi), np.sin(psi)
    n, e = v[..., 0], v[..., 1]
    return np.stack([c * n + s * e, -s * n + c * e], -1)


def flu_to_frd(v: ArrayLike) -> NDArray[np.float64]:
    """ROS body FLU (x fwd, y left, z up) -> FRD (x fwd, y stbd, z down): flip y and z.

    Its own inverse. Worked example: a point 1 m to the left in FLU, (0, 1, 0), is (0, -1, 0) in FRD.
    Works on 2-D (x, y) or 3-D (x, y, z) vectors on the last axis.
    """
    a = np.array(v, dtype=float, copy=True)
    a[..., 1] *= -1.0
    if a.shape[-1] >= 3:
        a[..., 2] *= -1.0
    return a


frd_to_flu = flu_to_frd


def enu_to_ned(v: ArrayLike) -> NDArray[np.float64]:
    """ENU (east, north, up) -> NED (north, east, down): swap x/y, negate z. Its own inverse."""
    a = np.asarray(v, dtype=float)
    out = np.empty_like(a)
    out[..., 0] = a[..., 1]
    out[..., 1] = a[..., 0]
    if a.shape[-1] >= 3:
        out[..., 2] = -a[..., 2]
    return out


ned_to_enu = enu_to_ned


def heading_ned_to_enu_yaw(psi: ArrayLike) -> NDArray[np.float64] | float:
    """NED heading (from north, clockwise) -> ENU/ROS yaw (from east, counter-clockwise): pi/2 - psi, wrapped."""
    return ssa(np.pi / 2 - np.asarray(psi, dtype=float)) if not np.isscalar(psi) else ssa(math.pi / 2 - psi)


enu_yaw_to_heading_ned = heading_ned_to_enu_yaw


def direction_to_vector(speed: float, toward_deg: float) -> NDArray[np.float64]:
    """A horizontal (north, east) velocity [m/s] from a speed and the compass direction it goes TOWARD [deg]."""
    a = math.radians(toward_deg)
    return np.array([speed * math.cos(a), speed * math.sin(a)])
