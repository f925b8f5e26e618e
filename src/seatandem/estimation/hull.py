"""Hull coefficients of the paper's USV from a log (paper Section 2.3, Table 4, Fig 5).

Model (paper Eq 1 with C = 0, surge and yaw only, Fossen's sign, as `vehicles.usv`):

    (m - X_udot) u' = tau_u + X_u u + X_|u|u |u| u          tau_u = (F0 - F1 u)+ a(t)
    (I_z - N_rdot) r' = tau_r + N_r r + N_|r|r |r| r         tau_r = (F0 - F1 u)+ b(t)

with u the surge speed through the water. The thrust model is taken as known (`vehicles.waterjet`:
Table 2 lookups, Eq 10 rpm dynamics, Eq 12 nozzle dynamics with its 0.25 s dead time, Table 1 +
Eq 9 thrust, Eqs 11 and 13): a(t) = 2 (n/n_ref)^2 eta(P) and b(t) = l_pivot sin(alpha(P)) a(t)
are computed once from the joystick, exactly (ZOH discretisation of the linear waterjet chain,
`transfer.zoh_delay_matrices`), at the half-steps of the RK4 grid.

Estimation (what MATLAB/Simulink Parameter Estimation does for the paper, without MATLAB):

1. **Current.** The paper's model has no sway, so a v over ground is the current seen in body
   axes: v = -V_N sin(psi) + V_E cos(psi) is a linear regression for a constant current
   (skipped when v is identically zero, i.e. velocities already through the water).
2. **Equation error** initial guess: least squares of tau = M nu' - D(nu) on Savitzky-Golay
   smoothed and differentiated measurements (Ljung 1999, Sec 7.3, the linear-regression view).
3. **Output error**: `scipy.optimize.least_squares` (trust-region reflective) on the simulated
   velocities, surge first (it does not depend on yaw: no Coriolis in the paper's model), then yaw
   with the surge model fixed; the initial velocities are nuisance parameters. Bounds keep the
   physical signs: X_udot, N_rdot <= 0 (M >= m, I_z) and X_u, X_|u|u, N_r, N_|r|r <= 0.
   Several starts (the equation-error guess and random multiples of it, from the `rng` given).
4. **Uncertainty**: cov = s^2 (J^T J)^-1 from the Jacobian of the residuals (Ljung 1999, Sec 9.3),
   95 % intervals, correlations.

Identifiability (reported with every estimate, `HullFit.identifiability`):
- Only the sums m - X_udot and I_z - N_rdot appear in the equations: added mass and inertia are
  identifiable only together with m and I_z. X_udot and N_rdot are reported as m (Table 3) and
  I_z (Eq 5) minus the estimated sums; for the paper's boat N_rdot is 0.3 % of I_z - N_rdot, far inside
  the uncertainty of the sum: it cannot be told from zero.
- The equations are homogeneous in (tau, M, D): a thrust-scale error k (tau_true = k tau_model)
  scales every estimated hull coefficient by 1/k. The data cannot detect it; only a known thrust
  (Table 1, a bollard-pull test) fixes the scale.
- Wind: with `wind="none"` its yaw moment biases N_|r|r (10-30 % with the Section 4.3 wind of
  3.7 m/s). `wind="estimate"` (the default) adds the air velocity (north, east) as two
  unknowns in the yaw fit with the known windage of `WindageParams` (Fossen 2021 Sec 10.1.1); it
  is identifiable because the moment changes with the heading, but only up to its sense (the
  moment is even in the wind vector: "from 202.5 deg" and "from 22.5 deg" fit alike). The surge
  fit ignores wind (its force is about 1 % of the damping).
- X_u (linear) and X_|u|u (quadratic) are strongly correlated when the speed varies little
  relative to its mean; the correlation is reported and X_u's interval is wide.

The "SI" comparison of Fig 5 (the paper compares with the system-identification models of its
reference [10]): a first-order linear transfer function per axis with a dead time and an offset,
from the same Table 2 inputs to u and r, identified by `transfer.identify_tf`.

Sign mapping to the paper's Table 4 (the JSON keys X_u, X_udot, X_uu, N_r, N_rdot, N_rr are in
the paper's names and signs; PAPER_NOTES.md "Table 4 signs"): the paper prints X_u, X_udot, N_rdot
in Fossen's sign and X_|u|u, N_r, N_|r|r as magnitudes, so paper = PAPER_SIGN * Fossen with
PAPER_SIGN = +1 for X_u, X_udot, N_rdot and -1 for X_uu, N_r, N_rr.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from numpy.typing import NDArray
from scipy.optimize import least_squares
from scipy.signal import savgol_filter

from ..errors import EstimationError, InputError
from ..vehicles.usv import P_NOZZLE_END_STOP, UsvParams
from ..vehicles.waterjet import NOZZLE_ANGLE_PER_P, NOZZLE_SIGN
from ._threads import single_thread_blas
from .logs import UsvLog
from .transfer import (Z95, TfFit, _sim_states, correlation_from_cov, covariance_from_jacobian,
                       identify_tf, nrmse_fit, zoh_delay_matrices)

HULL_NAMES = ("X_u", "X_udot", "X_uu", "N_r", "N_rdot", "N_rr")
#: paper's Table 4 value = PAPER_SIGN[name] * Fossen-sign value (UsvParams).
PAPER_SIGN = {"X_u": 1.0, "X_udot": 1.0, "X_uu": -1.0, "N_r": -1.0, "N_rdot": 1.0, "N_rr": -1.0}
MAX_INTERNAL_STEP_S = 0.05
MIN_DURATION_S = 60.0
FILTER_CUTOFF_HZ = 1.0


def fossen_to_paper(name: str, value: float) -> float:
    """A coefficient in Fossen's sign (UsvParams) -> the paper's Table 4 sign."""
    return PAPER_SIGN[name] * value


def paper_to_fossen(name: str, value: float) -> float:
    """A coefficient in the paper's Table 4 sign -> Fossen's sign (UsvParams)."""
    return PAPER_SIGN[name] * value


# ------------------------------------------------------------------------------ thrust drive
@dataclass(frozen=True)
class Drive:
    """Known thrust factors at the start, middle and end of each internal RK4 step (M, 3).

    tau_u = (F0 - F1 u)+ a, tau_r = (F0 - F1 u)+ b; `k` internal steps of `h` per log interval.
    """

    a: NDArray
    b: NDArray
    h: float
    k: int
    f0: float
    f1: float


def _substeps(dt: float) -> int:
    return max(1, int(math.ceil(dt / MAX_INTERNAL_STEP_S - 1e-9)))


def waterjet_drive(log: UsvLog, params: UsvParams, thrust: str = "joystick") -> Drive:
    """Thrust factors from the joystick through the known waterjet chain (or from measured rpm/nozzle).

    thrust="joystick" (default): Table 2, Eq 10 and Eq 12 (exact ZOH discretisation with the dead
    time). thrust="measured": the log's n_rpm and p_nozzle, linearly interpolated (approximate: a
    sampled biproper rpm misses the jumps at the command instants).
    """
    wj = params.waterjet
    k = _substeps(log.dt)
    h = log.dt / k
    hh = 0.5 * h
    n_int = log.n - 1
    J = 2 * k * n_int
    if thrust == "joystick":
        idx = np.minimum(np.arange(J + 1) // (2 * k), n_int - 1)
        w_rpm = np.ascontiguousarray(np.asarray(wj.rpm_command(log.joy_u), dtype=float)[idx])
        w_noz = np.ascontiguousarray(np.asarray(wj.nozzle_command(log.joy_r), dtype=float)[idx])
        A, B, C, D = wj.rpm_state_space
        phi, g0, g1, d, f = zoh_delay_matrices(A, B, hh, 0.0)
        X, _ = _sim_states(phi, g0, g1, d, False, w_rpm, -np.linalg.solve(A, B) * w_rpm[0])
        base = X @ C
        right = np.maximum(base + D * w_rpm, 0.0)
        left = np.maximum(base + D * np.r_[w_rpm[0], w_rpm[:-1]], 0.0)
        An = np.array([[-1.0 / wj.nozzle_tau_s]])
        Bn = np.array([NOZZLE_SIGN / wj.nozzle_tau_s])
        phi, g0, g1, d, f = zoh_delay_matrices(An, Bn, hh, wj.nozzle_delay_s)
        Xn, _ = _sim_states(phi, g0, g1, d, False, w_noz, np.array([NOZZLE_SIGN * w_noz[0]]))
        P = Xn[:, 0]
        j0 = 2 * np.arange(k * n_int)
        n3 = np.column_stack([right[j0], right[j0 + 1], left[j0 + 2]])
        p3 = np.column_stack([P[j0], P[j0 + 1], P[j0 + 2]])
    elif thrust == "measured":
        for c in ("n_rpm", "p_nozzle"):
            if not np.all(np.isfinite(log.column(c))):
                raise InputError(f"{log.path}: thrust from measurements needs a finite {c} column")
        tt = log.t[0] + np.arange(J + 1) * hh
        nn = np.maximum(np.interp(tt, log.t, log.n_rpm), 0.0)
        pp = np.interp(tt, log.t, log.p_nozzle)
        j0 = 2 * np.arange(k * n_int)
        n3 = np.column_stack([nn[j0], nn[j0 + 1], nn[j0 + 2]])
        p3 = np.column_stack([pp[j0], pp[j0 + 1], pp[j0 + 2]])
    else:
        raise InputError(f"thrust must be 'joystick' or 'measured', got {thrust!r}")
    p3 = np.clip(p3, -P_NOZZLE_END_STOP, P_NOZZLE_END_STOP)
    eta = wj.eff_a * np.exp(wj.eff_b * np.abs(p3))  # Eq 11 with |P|
    a = 2.0 * (n3 / wj.thrust_n_ref_rpm) ** 2 * eta  # two jets, common command (Eq 13)
    b = params.l_pivot * np.sin(NOZZLE_ANGLE_PER_P * p3) * a
    return Drive(np.ascontiguousarray(a), np.ascontiguousarray(b), h, k, wj.thrust_f0_n, wj.thrust_f1_ns_per_m)


@njit(inline="always")
def _n_wind(kn, c, s, wn, we):
    """Wind yaw moment as `vehicles.usv` models it (Fossen 2021 Sec 10.1.1, the true wind in body
    axes; the hull's own air drag is inside Table 4): -2 k_n u_rw v_rw with u_rw = -(c w_N + s w_E),
    v_rw = s w_N - c w_E, (c, s) = (cos, sin) of the heading, (w_N, w_E) the air velocity (NED).
    Even in w: only the wind's axis, not its sense, can be identified from the yaw moment."""
    u_rw = -(c * wn + s * we)
    v_rw = s * wn - c * we
    return -2.0 * kn * u_rw * v_rw


@njit(cache=True)
def _sim_hull(a, b, f0, f1, m11, xu, xuu, m33, nr, nrr, u0, r0, h, k, nlog, yaw, cs, sn, kn, wn, we):
    """RK4 of the coupled surge/yaw ODEs (yaw optional), sampled every k steps -> (u, r) at the log rows.

    cs, sn (M, 3): cos/sin of the measured heading at each step's start, middle, end; kn the wind
    yaw coefficient (0: no wind), (dn, de) = current - wind air velocity (NED) [m/s].
    """
    u_out = np.empty(nlog)
    r_out = np.empty(nlog)
    u = u0
    r = r0
    u_out[0] = u
    r_out[0] = r
    hh = 0.5 * h
    wind = kn != 0.0
    for m in range(a.shape[0]):
        t1 = max(f0 - f1 * u, 0.0)
        k1 = (t1 * a[m, 0] + xu * u + xuu * abs(u) * u) / m11
        u2 = u + hh * k1
        t2 = max(f0 - f1 * u2, 0.0)
        k2 = (t2 * a[m, 1] + xu * u2 + xuu * abs(u2) * u2) / m11
        u3 = u + hh * k2
        t3 = max(f0 - f1 * u3, 0.0)
        k3 = (t3 * a[m, 1] + xu * u3 + xuu * abs(u3) * u3) / m11
        u4 = u + h * k3
        t4 = max(f0 - f1 * u4, 0.0)
        k4 = (t4 * a[m, 2] + xu * u4 + xuu * abs(u4) * u4) / m11
        if yaw:
            w1 = w2 = w3 = w4 = 0.0
            if wind:
                w1 = _n_wind(kn, cs[m, 0], sn[m, 0], wn, we)
                w2 = _n_wind(kn, cs[m, 1], sn[m, 1], wn, we)
                w3 = _n_wind(kn, cs[m, 1], sn[m, 1], wn, we)
                w4 = _n_wind(kn, cs[m, 2], sn[m, 2], wn, we)
            l1 = (t1 * b[m, 0] + w1 + nr * r + nrr * abs(r) * r) / m33
            r2 = r + hh * l1
            l2 = (t2 * b[m, 1] + w2 + nr * r2 + nrr * abs(r2) * r2) / m33
            r3 = r + hh * l2
            l3 = (t3 * b[m, 1] + w3 + nr * r3 + nrr * abs(r3) * r3) / m33
            r4 = r + h * l3
            l4 = (t4 * b[m, 2] + w4 + nr * r4 + nrr * abs(r4) * r4) / m33
            r = r + h / 6.0 * (l1 + 2.0 * l2 + 2.0 * l3 + l4)
        u = u + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if (m + 1) % k == 0:
            i = (m + 1) // k
            u_out[i] = u
            r_out[i] = r
    return u_out, r_out


def heading_stages(log: UsvLog, drive: Drive) -> tuple[NDArray, NDArray]:
    """cos/sin of the measured heading (unwrapped, linearly interpolated) at each RK4 step's start,
    middle and end, (M, 3) each."""
    psi = np.unwrap(log.yaw)
    hh = 0.5 * drive.h
    m = drive.a.shape[0]
    tt = log.t[0] + np.arange(2 * m + 1) * hh
    ps = np.interp(tt, log.t, psi)
    j0 = 2 * np.arange(m)
    p3 = np.column_stack([ps[j0], ps[j0 + 1], ps[j0 + 2]])
    return np.ascontiguousarray(np.cos(p3)), np.ascontiguousarray(np.sin(p3))


# ------------------------------------------------------------------------------ current
def estimate_current(log: UsvLog, mode: str | tuple[float, float] = "auto") -> tuple[float, float]:
    """Constant current (north, east) [m/s] from the sway over ground (module docstring, step 1).

    mode "auto": estimated when v is not identically zero, else (0, 0); "none": (0, 0);
    or a given (north, east) pair.
    """
    if isinstance(mode, tuple):
        return float(mode[0]), float(mode[1])
    if mode == "none":
        return 0.0, 0.0
    if mode != "auto":
        raise InputError(f"current must be 'auto', 'none' or a (north, east) pair, got {mode!r}")
    v = log.v
    if not np.any(np.abs(v) > 0.0):
        return 0.0, 0.0
    G = np.column_stack([-np.sin(log.yaw), np.cos(log.yaw)])
    if np.linalg.cond(G) > 1e6:
        raise EstimationError("the heading hardly varies: the current cannot be told from the hull "
                              "(give --current or a log with turns)")
    c, *_ = np.linalg.lstsq(G, v, rcond=None)
    return float(c[0]), float(c[1])


def current_in_surge(log: UsvLog, current: tuple[float, float]) -> NDArray:
    """The current's component along the hull's x axis: u_ground - u_water."""
    return current[0] * np.cos(log.yaw) + current[1] * np.sin(log.yaw)


# ------------------------------------------------------------------------------ excitation
def check_excitation(log: UsvLog, params: UsvParams) -> None:
    """EstimationError when the log cannot identify the surge or the yaw coefficients."""
    if log.duration_s < MIN_DURATION_S:
        raise EstimationError(f"the log is {log.duration_s:.1f} s long: estimation needs at least "
                              f"{MIN_DURATION_S:g} s of data with several joystick steps")
    wj = params.waterjet
    rpm = np.asarray(wj.rpm_command(log.joy_u), dtype=float)
    noz = np.asarray(wj.nozzle_command(log.joy_r), dtype=float)
    span_rpm = wj.rpm_table[-1] - wj.rpm_table[0]
    span_noz = wj.nozzle_table[-1]
    if np.ptp(rpm) < 0.05 * span_rpm or np.count_nonzero(np.diff(rpm)) < 2:
        raise EstimationError(
            f"no excitation in surge: the rpm command f(Joy_u) varies by {np.ptp(rpm):.0f} rpm "
            f"(joy_u {log.joy_u.min():g}..{log.joy_u.max():g}); the surge coefficients cannot be identified. "
            f"Log several steps of joy_u across 400..1000")
    if np.ptp(noz) < 0.05 * span_noz or np.count_nonzero(np.diff(noz)) < 2:
        raise EstimationError(
            f"no excitation in yaw: the nozzle command f(Joy_r) varies by {np.ptp(noz):.0f} "
            f"(joy_r {log.joy_r.min():g}..{log.joy_r.max():g}); the yaw coefficients cannot be identified. "
            f"Log several steps of joy_r, to both sides")
    for c in ("u", "r", "yaw", "v"):
        x = getattr(log, c)
        if not np.all(np.isfinite(x)):
            k = int(np.nonzero(~np.isfinite(x))[0][0])
            raise InputError(f"{log.path}: row {k + 1}, column {c}: not a finite number")


# ------------------------------------------------------------------------------ result
@dataclass(frozen=True)
class HullFit:
    """Estimated hull coefficients (Fossen's sign in `params`), uncertainty and fits."""

    params: UsvParams
    values: dict[str, float]  # Fossen sign: X_u, X_udot, X_uu, N_r, N_rdot, N_rr, M11, M33
    ci95: dict[str, float]  # half-widths of the 95 % intervals, same keys
    correlation_surge: NDArray  # (M11, X_u, X_uu, u0)
    correlation_yaw: NDArray  # (M33, N_r, N_rr, r0)
    fit_u_pct: float
    fit_r_pct: float
    fit_u_filtered_pct: float
    fit_r_filtered_pct: float
    si_surge: TfFit | None  # None when estimated with si=False
    si_yaw: TfFit | None
    current_ned_mps: tuple[float, float]
    u_hat: NDArray = field(repr=False)  # model, over ground if a current was estimated
    r_hat: NDArray = field(repr=False)
    initial_guess: dict[str, float] = field(default_factory=dict)
    start_costs: dict[str, list[float]] = field(default_factory=dict)
    at_bound: tuple[str, ...] = ()
    identifiability: tuple[str, ...] = ()
    thrust: str = "joystick"
    wind_air_ned_mps: tuple[float, float] | None = None  # estimated air velocity (north, east), if asked
    wind_ci95_mps: tuple[float, float] | None = None

    @property
    def si_fit_u_pct(self) -> float:
        return self.si_surge.fit_pct if self.si_surge is not None else float("nan")

    @property
    def si_fit_r_pct(self) -> float:
        return self.si_yaw.fit_pct if self.si_yaw is not None else float("nan")

    def paper_values(self) -> dict[str, float]:
        """The six Table 4 coefficients in the paper's names and signs."""
        return {k: fossen_to_paper(k, self.values[k]) for k in HULL_NAMES}

    def paper_ci95(self) -> dict[str, list[float]]:
        """95 % intervals [lo, hi] in the paper's signs."""
        out = {}
        for k in HULL_NAMES:
            v, hw = self.values[k], self.ci95[k]
            lo, hi = sorted((fossen_to_paper(k, v - hw), fossen_to_paper(k, v + hw)))
            out[k] = [lo, hi]
        return out

    def summary(self) -> dict:
        """JSON-ready: paper-sign coefficients, intervals, fits, identifiability."""
        pv = self.paper_values()
        out: dict = dict(pv)
        out.update({
            "fit_u_pct": self.fit_u_pct, "fit_r_pct": self.fit_r_pct,
            "fit_u_filtered_pct": self.fit_u_filtered_pct, "fit_r_filtered_pct": self.fit_r_filtered_pct,
            "fit_reference": "fit_*_pct: against the raw measurement (MATLAB compare); fit_*_filtered_pct: against "
                             f"the measurement low-passed at {FILTER_CUTOFF_HZ:g} Hz, zero phase (Fig 5's filtered curve)",
            "si_fit_u_pct": self.si_fit_u_pct, "si_fit_r_pct": self.si_fit_r_pct,
            "m_minus_X_udot": self.values["M11"], "I_z_minus_N_rdot": self.values["M33"],
            "ci95": self.paper_ci95() | {
                "m_minus_X_udot": [self.values["M11"] - self.ci95["M11"], self.values["M11"] + self.ci95["M11"]],
                "I_z_minus_N_rdot": [self.values["M33"] - self.ci95["M33"], self.values["M33"] + self.ci95["M33"]]},
            "sign_convention": "paper (Table 4): X_u, X_udot, N_rdot as Fossen; X_uu, N_r, N_rr = -Fossen",
            "fossen": {k: self.values[k] for k in HULL_NAMES},
            "m": self.params.m, "I_z": self.params.I_z,
            "correlation": {
                "surge": {"names": ["m_minus_X_udot", "X_u", "X_uu", "u0"], "matrix": self.correlation_surge.tolist()},
                "yaw": {"names": ["I_z_minus_N_rdot", "N_r", "N_rr", "r0", "wind_north", "wind_east"][
                    :self.correlation_yaw.shape[0]], "matrix": self.correlation_yaw.tolist()}},
            "current_ned_mps": list(self.current_ned_mps),
            "wind": None if self.wind_air_ned_mps is None else {
                "air_velocity_ned_mps": list(self.wind_air_ned_mps), "ci95_mps": list(self.wind_ci95_mps),
                "speed_mps": float(np.hypot(*self.wind_air_ned_mps)),
                "from_deg_mod_180": float(np.degrees(np.arctan2(-self.wind_air_ned_mps[1], -self.wind_air_ned_mps[0])) % 180.0)},
            "thrust": self.thrust,
            "at_bound": list(self.at_bound),
            "identifiability": list(self.identifiability),
            "equation_error_initial_guess": self.initial_guess,
            "start_costs": self.start_costs,
            "si_surge": self.si_surge.summary() if self.si_surge is not None else None,
            "si_yaw": self.si_yaw.summary() if self.si_yaw is not None else None,
        })
        return out


# ------------------------------------------------------------------------------ estimation
def _ee_guess(y: NDArray, dt: float, tau_fac: NDArray, f0: float, f1: float, u_for_thrust: NDArray,
              lower_mass: float) -> NDArray:
    """Equation error: tau = M y' - c1 y - c2 |y| y on smoothed data -> (M, c1, c2) (Fossen sign)."""
    win = max(5, int(round(2.0 / dt)) | 1)
    win = min(win, (y.size // 2) * 2 - 1)
    ys = savgol_filter(y, win, 2)
    yd = savgol_filter(y, win, 2, deriv=1, delta=dt)
    tau = np.maximum(f0 - f1 * u_for_thrust, 0.0) * tau_fac
    G = np.column_stack([yd, -ys, -np.abs(ys) * ys])
    sc = np.linalg.norm(G, axis=0)
    sc[sc == 0] = 1.0
    c, *_ = np.linalg.lstsq(G / sc, tau, rcond=None)
    c = c / sc
    M = max(float(c[0]), lower_mass * 1.05)
    d_scale = abs(float(tau.mean())) / max(float(np.mean(np.abs(ys) * np.abs(ys))), 1e-6)
    c1 = min(float(c[1]), -1e-3 * d_scale)
    c2 = min(float(c[2]), -1e-3 * d_scale)
    return np.array([M, c1, c2])


def _fit_axis(resid, theta_ee: NDArray, lower: NDArray, upper: NDArray, scale: NDArray,
              n_starts: int, rng: np.random.Generator) -> tuple[NDArray, NDArray, list[float], NDArray]:
    """Multi-start bounded output error; returns (theta, residuals, costs per start, Jacobian)."""
    starts = [theta_ee]
    for _ in range(max(0, n_starts - 1)):
        th = theta_ee.copy()
        th[:3] = th[:3] * np.exp(rng.uniform(-0.7, 0.7, 3))
        starts.append(th)
    best = None
    costs = []
    for th0 in starts:
        th0 = np.clip(th0, lower + 1e-9 * scale, upper - 1e-9 * scale)
        res = least_squares(resid, th0, bounds=(lower, upper), x_scale=scale, xtol=1e-10, ftol=1e-12,
                            max_nfev=200)
        cost = float(res.fun @ res.fun)
        costs.append(cost)
        if best is None or cost < best[0]:
            best = (cost, res)
    res = best[1]
    theta = res.x
    steps = 1e-5 * np.maximum(np.abs(theta), scale * 1e-3)
    J = np.empty((res.fun.size, theta.size))
    for i in range(theta.size):
        e = np.zeros_like(theta)
        e[i] = steps[i]
        lo_ok = theta[i] - steps[i] >= lower[i]
        hi_ok = theta[i] + steps[i] <= upper[i]
        fp = resid(theta + e) if hi_ok else resid(theta)
        fm = resid(theta - e) if lo_ok else resid(theta)
        J[:, i] = (fp - fm) / (steps[i] * (int(hi_ok) + int(lo_ok)))
    return theta, res.fun, costs, J


def estimate_hull(log: UsvLog, params: UsvParams | None = None, *, current: str | tuple[float, float] = "auto",
                  thrust: str = "joystick", n_starts: int = 4, rng: np.random.Generator | None = None,
                  si: bool = True, wind: str = "estimate") -> HullFit:
    """Estimate X_u, X_udot, X_|u|u, N_r, N_rdot, N_|r|r from a log (module docstring).

    `params` gives the known parts (m, I_z geometry, waterjets; default the paper's); the random
    extra starts draw from `rng` (default: a fixed seed 0, so results are reproducible).
    wind: "estimate" (default) fits a constant wind in yaw, "none" ignores wind (module docstring).
    """
    params = params or UsvParams.paper()
    rng = rng if rng is not None else np.random.default_rng(0)
    if wind not in ("none", "estimate"):
        raise InputError(f"wind must be 'none' or 'estimate', got {wind!r}")
    check_excitation(log, params)
    with single_thread_blas():
        return _estimate(log, params, current, thrust, n_starts, rng, si, wind)


def _estimate(log, params, current, thrust, n_starts, rng, si, wind) -> HullFit:
    drive = waterjet_drive(log, params, thrust)
    cs, sn = heading_stages(log, drive)
    cur = estimate_current(log, current)
    u_c = current_in_surge(log, cur)
    u_w = log.u - u_c  # measured surge through the water
    r_m = log.r
    n, dt = log.n, log.dt
    a_log = drive.a[::drive.k, 0]
    b_log = drive.b[::drive.k, 0]
    a_log = np.r_[a_log, drive.a[-1, 2]]
    b_log = np.r_[b_log, drive.b[-1, 2]]
    m, iz = params.m, params.I_z
    n0 = max(1, int(round(0.5 / dt)))

    # Surge: theta = (M11, X_u, X_uu, u0)
    ee_u = _ee_guess(u_w, dt, a_log, drive.f0, drive.f1, u_w, m)
    th_u0 = np.r_[ee_u, np.median(u_w[:n0])]

    def res_u(th: NDArray) -> NDArray:
        uh, _ = _sim_hull(drive.a, drive.b, drive.f0, drive.f1, th[0], th[1], th[2], 1.0, 0.0, 0.0,
                          th[3], 0.0, drive.h, drive.k, n, False, cs, sn, 0.0, 0.0, 0.0)
        return uh - u_w

    big = 1e7
    lo_u = np.array([m, -big, -big, -5.0])
    hi_u = np.array([100.0 * m, 0.0, 0.0, 20.0])
    sc_u = np.array([abs(ee_u[0]), max(abs(ee_u[2]), 10.0), max(abs(ee_u[2]), 10.0), 1.0])
    th_u, fu, cost_u, J_u = _fit_axis(res_u, th_u0, lo_u, hi_u, sc_u, n_starts, rng)
    cov_u = covariance_from_jacobian(J_u, fu)

    # Yaw, with the surge model fixed: theta = (M33, N_r, N_rr, r0)
    u_sim, _ = _sim_hull(drive.a, drive.b, drive.f0, drive.f1, th_u[0], th_u[1], th_u[2], 1.0, 0.0, 0.0,
                         th_u[3], 0.0, drive.h, drive.k, n, False, cs, sn, 0.0, 0.0, 0.0)
    ee_r = _ee_guess(r_m, dt, b_log, drive.f0, drive.f1, u_sim, iz)
    th_r0 = np.r_[ee_r, np.median(r_m[:n0])]

    kn = params.windage.kn if wind == "estimate" else 0.0

    def res_r(th: NDArray) -> NDArray:
        wn, we = (th[4], th[5]) if kn else (0.0, 0.0)
        _, rh = _sim_hull(drive.a, drive.b, drive.f0, drive.f1, th_u[0], th_u[1], th_u[2], th[0], th[1], th[2],
                          th_u[3], th[3], drive.h, drive.k, n, True, cs, sn, kn, wn, we)
        return rh - r_m

    lo_r = np.array([iz, -big, -big, -2.0])
    hi_r = np.array([100.0 * iz, 0.0, 0.0, 2.0])
    sc_r = np.array([abs(ee_r[0]), max(abs(ee_r[1]), 10.0), max(abs(ee_r[2]), 10.0), 0.01])
    if kn:  # the wind's air velocity (north, east) as two more unknowns, known windage (WindageParams)
        th_r0 = np.r_[th_r0, 1.0, 1.0]  # not 0: the moment is even in w, its gradient vanishes at 0
        lo_r = np.r_[lo_r, -30.0, -30.0]
        hi_r = np.r_[hi_r, 30.0, 30.0]
        sc_r = np.r_[sc_r, 1.0, 1.0]
    th_r, fr, cost_r, J_r = _fit_axis(res_r, th_r0, lo_r, hi_r, sc_r, n_starts, rng)
    cov_r = covariance_from_jacobian(J_r, fr)

    ci_u = Z95 * np.sqrt(np.clip(np.diag(cov_u), 0, None))
    ci_r = Z95 * np.sqrt(np.clip(np.diag(cov_r), 0, None))
    values = {"M11": th_u[0], "X_u": th_u[1], "X_uu": th_u[2], "X_udot": m - th_u[0],
              "M33": th_r[0], "N_r": th_r[1], "N_rr": th_r[2], "N_rdot": iz - th_r[0]}
    ci95 = {"M11": ci_u[0], "X_u": ci_u[1], "X_uu": ci_u[2], "X_udot": ci_u[0],
            "M33": ci_r[0], "N_r": ci_r[1], "N_rr": ci_r[2], "N_rdot": ci_r[0]}
    values = {k: float(v) for k, v in values.items()}
    ci95 = {k: float(v) for k, v in ci95.items()}
    at_bound = []
    for th, lo, hi, labels in ((th_u, lo_u, hi_u, ("X_udot", "X_u", "X_uu")),
                               (th_r, lo_r, hi_r, ("N_rdot", "N_r", "N_rr"))):
        for i, lab in enumerate(labels):  # a coefficient on its sign bound: its interval is one-sided
            near = lambda b: abs(th[i] - b) <= 1e-6 * max(abs(b), abs(th[i]), 1.0)  # noqa: E731
            if near(hi[i]) or near(lo[i]):
                at_bound.append(lab)
    est = params.with_(X_u=min(values["X_u"], 0.0), X_udot=min(values["X_udot"], 0.0), X_uu=min(values["X_uu"], 0.0),
                       N_r=min(values["N_r"], 0.0), N_rdot=min(values["N_rdot"], 0.0), N_rr=min(values["N_rr"], 0.0))
    u_hat = u_sim + u_c
    r_hat = fr + r_m
    corr_u = correlation_from_cov(cov_u)
    corr_r = correlation_from_cov(cov_r)
    ident = _identifiability(values, ci95, corr_u, corr_r, params)
    if si:
        rpm_cmd = np.asarray(params.waterjet.rpm_command(log.joy_u), dtype=float)
        noz_cmd = np.asarray(params.waterjet.nozzle_command(log.joy_r), dtype=float)
        si_u = identify_tf(rpm_cmd, log.u, dt, 1, 0, max_delay_s=1.0, offset=True, input_name="f(joy_u)",
                           output_name="u", input_map="table2")
        si_r = identify_tf(noz_cmd, log.r, dt, 1, 0, max_delay_s=1.0, offset=True, input_name="f(joy_r)",
                           output_name="r", input_map="table2")
    else:
        si_u = si_r = None
    return HullFit(params=est, values=values, ci95=ci95, correlation_surge=corr_u, correlation_yaw=corr_r,
                   fit_u_pct=nrmse_fit(log.u, u_hat), fit_r_pct=nrmse_fit(log.r, r_hat),
                   fit_u_filtered_pct=nrmse_fit(lowpass(log.u, dt), u_hat),
                   fit_r_filtered_pct=nrmse_fit(lowpass(log.r, dt), r_hat), si_surge=si_u,
                   si_yaw=si_r, current_ned_mps=cur, u_hat=u_hat, r_hat=r_hat,
                   initial_guess={"M11": float(ee_u[0]), "X_u": float(ee_u[1]), "X_uu": float(ee_u[2]),
                                  "M33": float(ee_r[0]), "N_r": float(ee_r[1]), "N_rr": float(ee_r[2])},
                   start_costs={"surge": cost_u, "yaw": cost_r}, at_bound=tuple(at_bound),
                   identifiability=tuple(ident), thrust=thrust,
                   wind_air_ned_mps=(float(th_r[4]), float(th_r[5])) if kn else None,
                   wind_ci95_mps=(float(ci_r[4]), float(ci_r[5])) if kn else None)


def _identifiability(values, ci95, corr_u, corr_r, params) -> list[str]:
    out = [
        f"m - X_udot = {values['M11']:.1f} +- {ci95['M11']:.1f} kg is identified; X_udot alone only given "
        f"m = {params.m:g} kg (Table 3): X_udot = {values['X_udot']:.1f} kg",
        f"I_z - N_rdot = {values['M33']:.1f} +- {ci95['M33']:.1f} kg m^2 is identified; N_rdot alone only given "
        f"I_z = {params.I_z:.1f} kg m^2 (Eq 5): N_rdot = {values['N_rdot']:.1f} +- {ci95['N_rdot']:.1f}"
        + (" (cannot be told from zero)" if abs(values["N_rdot"]) < ci95["N_rdot"] else ""),
        "a thrust-scale error k (true thrust = k x the Table 1/Eq 9 model) scales every hull coefficient "
        "by 1/k: the data cannot detect it, the thrust model fixes the scale",
    ]
    c = corr_u[1, 2]
    out.append(f"corr(X_u, X_uu) = {c:+.3f}" + (": strongly correlated, only their combination over the "
               "logged speed range is well determined; X_u's interval is wide" if abs(c) > 0.9 else ""))
    c = corr_r[1, 2]
    out.append(f"corr(N_r, N_rr) = {c:+.3f}" + (": strongly correlated" if abs(c) > 0.9 else ""))
    for k in ("X_u", "X_uu", "N_r", "N_rr"):
        v, hw = values[k], ci95[k]
        if hw > 0.5 * abs(v):
            out.append(f"{k} = {v:.4g} +- {hw:.3g}: poorly determined by these data (interval wider than half the value)")
    return out


# ------------------------------------------------------------------------------ prediction
def predict_velocities(params: UsvParams, log: UsvLog, *, current: str | tuple[float, float] = "auto",
                       thrust: str = "joystick") -> tuple[NDArray, NDArray]:
    """Simulate u (over ground if a current is known/estimated) and r from the log's joystick.

    The initial velocities are the median of the first 0.5 s of measurements.
    """
    drive = waterjet_drive(log, params, thrust)
    cur = estimate_current(log, current)
    u_c = current_in_surge(log, cur)
    n0 = max(1, int(round(0.5 / log.dt)))
    u0 = float(np.median((log.u - u_c)[:n0]))
    r0 = float(np.median(log.r[:n0]))
    cs, sn = heading_stages(log, drive)
    uh, rh = _sim_hull(drive.a, drive.b, drive.f0, drive.f1, params.mass_surge, params.X_u, params.X_uu,
                       params.inertia_yaw, params.N_r, params.N_rr, u0, r0, drive.h, drive.k, log.n, True,
                       cs, sn, 0.0, 0.0, 0.0)
    return uh + u_c, rh


def lowpass(y: NDArray, dt: float, cutoff_hz: float = None) -> NDArray:
    """Zero-phase 4th-order Butterworth low-pass (filtfilt): the "filtered" velocity of Fig 5.

    The default cutoff (FILTER_CUTOFF_HZ = 1 Hz) is well above the hull's bandwidth (surge time
    constant about 4 s, yaw about 3 s), so it removes sensor noise, not dynamics.
    """
    from scipy.signal import butter, sosfiltfilt

    fc = FILTER_CUTOFF_HZ if cutoff_hz is None else cutoff_hz
    nyq = 0.5 / dt
    if fc >= 0.95 * nyq:
        return np.asarray(y, dtype=float).copy()
    sos = butter(4, fc / nyq, output="sos")
    return sosfiltfilt(sos, np.asarray(y, dtype=float))


def validation_fit(params: UsvParams, log: UsvLog, **kw) -> dict[str, float]:
    """NRMSE fits [%] of the model's simulation against a log it was not fitted on.

    Keys fit_u_pct, fit_r_pct (raw measurement) and fit_u_filtered_pct, fit_r_filtered_pct
    (against `lowpass` of the measurement). With white speed noise sigma the raw fit cannot exceed
    about 100 (1 - sigma / std(u)): with 0.05 m/s on this boat's 0.45 m/s spread that is 89 %.
    """
    uh, rh = predict_velocities(params, log, **kw)
    return {"fit_u_pct": nrmse_fit(log.u, uh), "fit_r_pct": nrmse_fit(log.r, rh),
            "fit_u_filtered_pct": nrmse_fit(lowpass(log.u, log.dt), uh),
            "fit_r_filtered_pct": nrmse_fit(lowpass(log.r, log.dt), rh)}
