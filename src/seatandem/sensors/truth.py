"""The true state a navigation-sensor simulator samples (issue 5).

`VehicleTruth` is deliberately small so that any simulator (the 3-DOF USV model, the 6-DOF
AUV model, the kinematic generator of `sim/nav_scenario.py`) can fill it:

- ``t`` [s] the time of the sample;
- ``north, east, down`` [m]: the vehicle's reference point in the mission's local NED frame
  (`geodesy.LocalNed`); ``down`` is the depth for an underwater vehicle, 0 for a surface one;
- ``roll, pitch, yaw`` [rad]: zyx Euler angles body FRD -> NED (Fossen 2011, Eq 2.18), yaw true;
- ``u, v, w`` [m/s]: velocity OVER GROUND in body FRD (what a GNSS sees);
- ``r`` [rad/s]: yaw rate (and ``p, q`` roll and pitch rates).

The USBL simulator needs both vehicles at once: give it a `PairTruth(usv, auv)`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, slots=True)
class VehicleTruth:
    """True pose and velocity of one vehicle at time ``t`` (module docstring for the frames)."""

    t: float
    north: float
    east: float
    down: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    u: float = 0.0
    v: float = 0.0
    w: float = 0.0
    p: float = 0.0
    q: float = 0.0
    r: float = 0.0

    @property
    def position(self) -> NDArray[np.float64]:
        """(north, east, down) [m]."""
        return np.array([self.north, self.east, self.down])

    @property
    def ground_velocity_ne(self) -> tuple[float, float]:
        """Horizontal velocity over ground (north, east) [m/s] (planar rotation by yaw)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (c * self.u - s * self.v, s * self.u + c * self.v)


@dataclass(frozen=True, slots=True)
class PairTruth:
    """Both vehicles at the same time: what the SeaTrac pair (X150 on the USV, X110 on the AUV) sees."""

    usv: VehicleTruth
    auv: VehicleTruth
