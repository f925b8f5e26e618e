"""The twin Alamarin-Jet AJ245 waterjets of the USV (paper Section 2.2, Tables 1-2, Eqs 9-13).

Signal chain per jet (paper Fig 4):

    Joy_u --Table 2--> rpm command --Eq 10 (2nd order, biproper)--> n_rpm --+
                                                                           +-- Table 1 + Eq 9 --> F(n, u)
    Joy_r --Table 2--> nozzle command --0.25 s dead time--Eq 12 (1st order, gain -1)--> P_nozzle
    F, P_nozzle --Eq 11 (efficiency, |P|), Eq 13--> tau_u, tau_r

Sign convention (the one place it is fixed): Eq 12's gain of -1 is kept literally, so a
positive (starboard) yaw command Joy_r > 0 drives the nozzle position P_nozzle negative, as
the AJ245's position feedback reads. The nozzle angle is the jet's deflection,
alpha = -25 deg * P / 10000 (PAPER_NOTES: "alpha = 25 deg * P / 10000", with the sign so that)
a negative P deflects the jet to starboard; by Eq 13, tau_r = l_pivot sin(alpha) F eta > 0:
the boat yaws to starboard (positive r). `NOZZLE_SIGN` below and a test pin this down.

Units: rpm and the nozzle position (-10000..10000) are the device's units and carry their names;
forces in N, speeds in m/s, angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError

KNOT = 1852.0 / 3600.0  # m/s

#: Eq 12's static gain: positive Joy_r -> negative P_nozzle (kept literal, see module docstring).
NOZZLE_SIGN = -1.0
#: Nozzle angle per unit nozzle position [rad]: alpha = NOZZLE_ANGLE_PER_P * P. Negative:
#: P < 0 (a starboard command) deflects the jet to starboard, which yaws the boat to starboard.
NOZZLE_ANGLE_PER_P = -math.radians(25.0) / 10000.0

# Table 2 (paper): 1-D lookup tables from the field data.
TABLE2_JOY_U = (400.0, 500.0, 600.0, 700.0, 800.0, 900.0, 1000.0)
TABLE2_RPM = (690.0, 920.0, 1110.0, 1300.0, 1480.0, 1650.0, 1820.0)
TABLE2_JOY_R = (0.0, 50.0, 150.0, 200.0, 250.0, 300.0, 400.0)
TABLE2_P_NOZZLE = (0.0, 1175.0, 3500.0, 4665.0, 5830.0, 7000.0, 9325.0)
# Table 1 (paper): one AJ245 at 1800 rpm, nozzle neutral, bucket up: (surge speed [kt], thrust [N]).
TABLE1_KT_N = ((2.0, 2000.0), (4.0, 1850.0), (6.0, 1700.0))

JOY_U_RANGE = (0.0, 1000.0)
JOY_R_RANGE = (-1000.0, 1000.0)
P_NOZZLE_MAX = 10000.0


@dataclass(frozen=True)
class WaterjetParams:
    """Parameters of one AJ245 waterjet unit (both jets share them).

    rpm dynamics Eq 10: n(s)/f(s) = (b2 s^2 + b1 s + b0) / (s^2 + a1 s + a0);
    nozzle Eq 12: P(s)/f(s) = NOZZLE_SIGN exp(-delay s) / (tau s + 1);
    thrust Table 1 + Eq 9: F(n, u) = (F0 - F1 u) (n / n_ref)^2 [N], u the surge speed through water;
    efficiency Eq 11: eta = a exp(b |P|).
    """

    rpm_num: tuple[float, float, float] = (0.317, 2.793, 1.828)
    rpm_den: tuple[float, float] = (3.499, 1.828)
    nozzle_tau_s: float = 0.1
    nozzle_delay_s: float = 0.25
    thrust_n_ref_rpm: float = 1800.0
    table1_kt_n: tuple[tuple[float, float], ...] = TABLE1_KT_N
    eff_a: float = 1.0
    eff_b: float = -9.163e-5
    joy_u_table: tuple[float, ...] = TABLE2_JOY_U
    rpm_table: tuple[float, ...] = TABLE2_RPM
    joy_r_table: tuple[float, ...] = TABLE2_JOY_R
    nozzle_table: tuple[float, ...] = TABLE2_P_NOZZLE
    #: Reversing bucket (beyond the paper, whose Table 1 is for "bucket in the full up position"):
    #: Joy_u -> net thrust fraction of the jet, piecewise linear and clamped. The paper's default is
    #: the bucket always up (fraction 1). `with_bucket` lowers it over Joy_u 0..400, below Table 2's
    #: range, where the engine stays at Table 2's idle rpm.
    bucket_joy_u_table: tuple[float, ...] = (0.0, 400.0)
    bucket_thrust_table: tuple[float, ...] = (1.0, 1.0)
    _fit: tuple[float, float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("nozzle_tau_s", "thrust_n_ref_rpm"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"waterjet.{name} must be > 0, got {v}")
        if not (math.isfinite(self.nozzle_delay_s) and self.nozzle_delay_s >= 0):
            raise ConfigError(f"waterjet.nozzle_delay_s must be >= 0, got {self.nozzle_delay_s}")
        a1, a0 = self.rpm_den
        if not (a1 > 0 and a0 > 0):
            raise ConfigError(f"waterjet.rpm_den must be a stable denominator (a1 > 0, a0 > 0), got {self.rpm_den}")
        for xs, ys, nx, ny in ((self.joy_u_table, self.rpm_table, "joy_u_table", "rpm_table"),
                               (self.joy_r_table, self.nozzle_table, "joy_r_table", "nozzle_table")):
            if len(xs) != len(ys) or len(xs) < 2:
                raise ConfigError(f"waterjet.{nx} and waterjet.{ny} must have the same length >= 2")
            if any(b <= a for a, b in zip(xs, xs[1:])):
                raise ConfigError(f"waterjet.{nx} must be strictly increasing, got {xs}")
        bj, bk = self.bucket_joy_u_table, self.bucket_thrust_table
        if len(bj) != len(bk) or len(bj) < 2 or any(b <= a for a, b in zip(bj, bj[1:])):
            raise ConfigError("waterjet.bucket_joy_u_table must be strictly increasing with one "
                              f"waterjet.bucket_thrust_table entry each, got {bj} and {bk}")
        if any(not (-1.0 <= k <= 1.0) for k in bk) or any(b < a for a, b in zip(bk, bk[1:])):
            raise ConfigError(f"waterjet.bucket_thrust_table must be non-decreasing in [-1, 1], got {bk}")
        if not (-2.0 / P_NOZZLE_MAX <= self.eff_b <= 0):
            raise ConfigError(f"waterjet.eff_b must be in [-2e-4, 0] (efficiency falls with |P|, to no less "
                              f"than exp(-2) at the end stop), got {self.eff_b}")
        if not (0 < self.eff_a <= 1):
            raise ConfigError(f"waterjet.eff_a must be in (0, 1], got {self.eff_a}")
        # Table 1 is exactly linear in speed: least squares F_nref(u) = F0 - F1 u.
        u = np.array([kt * KNOT for kt, _ in self.table1_kt_n])
        f = np.array([n for _, n in self.table1_kt_n])
        slope, intercept = np.polyfit(u, f, 1)
        object.__setattr__(self, "_fit", (float(intercept), float(-slope)))

    @classmethod
    def paper(cls) -> "WaterjetParams":
        """The AJ245 as identified in the paper (Eqs 10-12, Tables 1-2)."""
        return cls()

    def with_bucket(self, reverse: float = 0.5) -> "WaterjetParams":
        """The AJ245 with its reversing bucket worked over Joy_u 0..400 (an assumption beyond the paper).

        Joy_u 400 -> bucket up (Table 1's thrust at the idle rpm of Table 2), Joy_u 0 -> bucket down,
        net thrust -reverse x the gross jet thrust (waterjet astern thrust is typically 40-60 % of
        ahead thrust); zero net thrust at Joy_u = 400 reverse / (1 + reverse). The nozzle's side force
        is kept whatever the bucket does, so at the neutral bucket the boat turns on the spot, as
        waterjet boats do in harbour (a simplification of the bucket's split flow). DP needs it:
        the paper's hull has no sway dynamics, so the only way to stand still in a current is to face it,
        and a wind from abaft that heading must be held off with astern thrust.
        """
        if not (math.isfinite(reverse) and 0.0 < reverse <= 1.0):
            raise ConfigError(f"waterjet bucket reverse fraction must be in (0, 1], got {reverse}")
        return replace(self, bucket_joy_u_table=(0.0, float(self.joy_u_table[0])),
                       bucket_thrust_table=(-reverse, 1.0))

    def bucket_thrust_fraction(self, joy_u: ArrayLike) -> NDArray:
        """Net thrust fraction of the reversing bucket for Joy_u (1 = bucket up, < 0 = astern)."""
        return np.interp(joy_u, self.bucket_joy_u_table, self.bucket_thrust_table)

    @property
    def thrust_f0_n(self) -> float:
        """F0 [N] of F_nref(u) = F0 - F1 u fitted to Table 1 (2150 N for the paper)."""
        return self._fit[0]

    @property
    def thrust_f1_ns_per_m(self) -> float:
        """F1 [N s/m] of F_nref(u) = F0 - F1 u fitted to Table 1 (145.788 for the paper)."""
        return self._fit[1]

    @property
    def rpm_state_space(self) -> tuple[NDArray, NDArray, NDArray, float]:
        """Eq 10 in controllable canonical form (A, B, C, D): x' = A x + B f, n = C x + D f."""
        b2, b1, b0 = self.rpm_num
        a1, a0 = self.rpm_den
        A = np.array([[0.0, 1.0], [-a0, -a1]])
        B = np.array([0.0, 1.0])
        C = np.array([b0 - b2 * a0, b1 - b2 * a1])
        return A, B, C, b2

    # --- Table 2 lookups (piecewise linear, clamped outside the table) ----------------------
    def rpm_command(self, joy_u: ArrayLike) -> NDArray:
        """Table 2: Joy_u -> engine rpm command f(Joy_u), clamped to the table's ends."""
        return np.interp(joy_u, self.joy_u_table, self.rpm_table)

    def nozzle_command(self, joy_r: ArrayLike) -> NDArray:
        """Table 2: Joy_r -> nozzle position command f(Joy_r), odd-symmetric for port (Joy_r < 0)."""
        j = np.asarray(joy_r, dtype=float)
        return np.sign(j) * np.interp(np.abs(j), self.joy_r_table, self.nozzle_table)

    def joy_u_for_rpm(self, rpm: ArrayLike) -> NDArray:
        """Inverse of Table 2's rpm table (for controllers): rpm -> Joy_u, clamped."""
        return np.interp(rpm, self.rpm_table, self.joy_u_table)

    def joy_r_for_nozzle(self, p_cmd: ArrayLike) -> NDArray:
        """Inverse of Table 2's nozzle table: |nozzle command| -> Joy_r with the command's sign."""
        p = np.asarray(p_cmd, dtype=float)
        return np.sign(p) * np.interp(np.abs(p), self.nozzle_table, self.joy_r_table)

    def as_array(self) -> NDArray:
        """Packed parameters for the numba kernels (layout documented in usv._f)."""
        A, B, C, D = self.rpm_state_space
        a1, a0 = self.rpm_den
        return np.array([a1, a0, C[0], C[1], D, 1.0 / self.nozzle_tau_s, NOZZLE_SIGN,
                         self.thrust_f0_n, self.thrust_f1_ns_per_m, 1.0 / self.thrust_n_ref_rpm**2,
                         self.eff_a, self.eff_b, NOZZLE_ANGLE_PER_P])


# --- Eqs 9, 11, 13 as functions usable on scalars or arrays, from Python and from numba -----
@njit(cache=True)
def thrust_force(n_rpm, u, f0, f1, n_ref):
    """Table 1 + Eq 9 (affinity law): F(n, u) = max(F0 - F1 u, 0) (n / n_ref)^2 [N] for one jet."""
    return np.maximum(f0 - f1 * u, 0.0) * (n_rpm / n_ref) ** 2


@njit(cache=True)
def nozzle_efficiency(p_nozzle, a, b):
    """Eq 11 with |P| (PAPER_NOTES): eta = a exp(b |P_nozzle|); 0.40 at the end stop."""
    return a * np.exp(b * np.abs(p_nozzle))


@njit(cache=True)
def jet_forces(f_port, f_stbd, p_port, p_stbd, a, b, angle_per_p, l_pivot):
    """Eq 13 per jet: tau_u = sum F_i eta_i, tau_r = l_pivot sum sin(alpha_i) F_i eta_i [N, N m]."""
    tp = f_port * nozzle_efficiency(p_port, a, b)
    ts = f_stbd * nozzle_efficiency(p_stbd, a, b)
    tau_u = tp + ts
    tau_r = l_pivot * (np.sin(angle_per_p * p_port) * tp + np.sin(angle_per_p * p_stbd) * ts)
    return tau_u, tau_r


def validate_joystick(joy_u: ArrayLike, joy_r: ArrayLike) -> None:
    """Raise ConfigError if a joystick command is NaN or outside the device range."""
    ju, jr = np.asarray(joy_u, dtype=float), np.asarray(joy_r, dtype=float)
    if not (np.all(np.isfinite(ju)) and np.all(np.isfinite(jr))):
        raise ConfigError("joystick commands must be finite numbers")
    if np.any(ju < JOY_U_RANGE[0]) or np.any(ju > JOY_U_RANGE[1]):
        raise ConfigError(f"joy_u must be within {JOY_U_RANGE}, got {ju.min()}..{ju.max()}")
    if np.any(jr < JOY_R_RANGE[0]) or np.any(jr > JOY_R_RANGE[1]):
        raise ConfigError(f"joy_r must be within {JOY_R_RANGE}, got {jr.min()}..{jr.max()}")
