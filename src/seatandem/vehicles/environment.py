"""Environment: water current and wind, with the conventions fixed in one place.

- A current is given by its speed [m/s] and the direction it flows TOWARD (oceanographic
  convention, e.g. the river discharge "to the south" is 180 deg).
- A wind is given by its speed [m/s] and the direction it blows FROM (meteorological
  convention, e.g. "south-west wind" is 225 deg).

Both are constant and irrotational in NED, so Fossen's relative-velocity form is exact
(Fossen 2011, Sec 10.3): M nu_r' + D(nu_r) nu_r = tau, eta' = R(psi) nu_r + V_c.

Wind loads use Fossen's simple area-based model (Fossen 2021, Handbook of Marine Craft
Hydrodynamics and Motion Control, 2nd ed., Sec 10.1.1, Eqs 10.10-10.14):
    X_wind = 1/2 rho_a V_rw^2 C_X(gamma_rw) A_Fw,   C_X = -c_x cos(gamma_rw)
    N_wind = 1/2 rho_a V_rw^2 C_N(gamma_rw) A_Lw L, C_N =  c_n sin(2 gamma_rw)
with gamma_rw = -atan2(v_rw, u_rw) the wind's angle of attack. The velocity used is the true
wind in the body frame (u_rw = -u_w, v_rw = -v_w): the boat's own air drag is already inside
the hull damping identified from field data (Table 4), so adding the vessel's velocity would
count it twice. The sway force is not applied because the paper's model has no sway dynamics
(Section 2.2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError

RHO_AIR = 1.225  # kg/m^3 at 15 C
RHO_WATER_FRESH = 1000.0  # kg/m^3, a lake


@dataclass(frozen=True)
class Current:
    """A uniform current: speed [m/s] flowing TOWARD `toward_deg` (true, clockwise from north)."""

    speed_mps: float = 0.0
    toward_deg: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed_mps) and self.speed_mps >= 0):
            raise ConfigError(f"current.speed_mps must be >= 0, got {self.speed_mps}")
        if not math.isfinite(self.toward_deg):
            raise ConfigError(f"current.toward_deg must be finite, got {self.toward_deg}")

    @property
    def ned(self) -> NDArray[np.float64]:
        """Velocity (north, east, down) [m/s]."""
        a = math.radians(self.toward_deg)
        return np.array([self.speed_mps * math.cos(a), self.speed_mps * math.sin(a), 0.0])

    @classmethod
    def from_discharge(cls, discharge_m3s: float, width_m: float, depth_m: float, toward_deg: float) -> "Current":
        """Mean current of a river discharge through a cross-section: U = Q / (width * depth)."""
        if width_m <= 0 or depth_m <= 0:
            raise ConfigError("discharge cross-section width and depth must be > 0")
        return cls(discharge_m3s / (width_m * depth_m), toward_deg)


@dataclass(frozen=True)
class Wind:
    """A uniform wind: speed [m/s] blowing FROM `from_deg` (true, clockwise from north)."""

    speed_mps: float = 0.0
    from_deg: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed_mps) and self.speed_mps >= 0):
            raise ConfigError(f"wind.speed_mps must be >= 0, got {self.speed_mps}")
        if not math.isfinite(self.from_deg):
            raise ConfigError(f"wind.from_deg must be finite, got {self.from_deg}")

    @property
    def ned(self) -> NDArray[np.float64]:
        """Air velocity (north, east) [m/s]: the air moves toward from_deg + 180."""
        a = math.radians(self.from_deg)
        return np.array([-self.speed_mps * math.cos(a), -self.speed_mps * math.sin(a)])


@dataclass(frozen=True)
class WindageParams:
    """Above-water areas and coefficients for the wind model (Fossen 2021, Sec 10.1.1).

    Defaults for the paper's 8 m aluminium USV are estimates (no published data): frontal
    projected area 2.5 m^2, lateral 6.0 m^2; c_x = 0.7 and c_n = 0.1 are mid-range of
    Fossen's typical values (c_x 0.5-0.9, c_n 0.05-0.2).
    """

    area_front_m2: float = 2.5
    area_lateral_m2: float = 6.0
    length_m: float = 8.0
    c_x: float = 0.7
    c_n: float = 0.1

    def __post_init__(self) -> None:
        for k in ("area_front_m2", "area_lateral_m2", "length_m", "c_x", "c_n"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"windage.{k} must be >= 0, got {v}")

    @property
    def kx(self) -> float:
        """1/2 rho_a c_x A_Fw [N s^2/m^2]."""
        return 0.5 * RHO_AIR * self.c_x * self.area_front_m2

    @property
    def kn(self) -> float:
        """1/2 rho_a c_n A_Lw L [N s^2/m]."""
        return 0.5 * RHO_AIR * self.c_n * self.area_lateral_m2 * self.length_m
