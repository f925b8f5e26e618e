"""AUV position filter: USBL fixes + depth + AHRS heading + a thruster-driven motion model (issue 5).

Beyond the paper. The paper's AUV has no DVL and navigates on the raw USBL positions, which it
names as its main limitation (Sections 1 and 5). This extended Kalman filter (Simon, "Optimal
State Estimation", 2006, Sec 13.2, continuous-discrete EKF) fuses:

- USBL positions from `navigation.usbl_nav.UsblNavigator` (an `Odometry` stamped when the AUV
  was there, position covariance in ``covariance[:2, :2]``), applied at that MEASUREMENT time,
  not at the arrival time: the filter keeps a short history of its posteriors, inputs and the
  fast measurements it applied, and on a late fix restores the state just before the
  measurement time, predicts to it, updates, and re-propagates through the stored inputs and
  measurements to now. This is the exact "recalculation" treatment of a delayed measurement
  (Gopalakrishnan, Kaisare & Narasimhan, "Incorporating delayed and infrequent measurements in
  Extended Kalman Filter based nonlinear state estimation", J. Process Control 21(1), 2011,
  Sec 3.1; Larsen, Andersen, Ravn & Poulsen, "Incorporation of time delayed measurements in a
  discrete-time Kalman filter", IEEE CDC 1998, use it as their optimal reference).
- depth from the pressure sensor and heading from the AHRS (`Attitude`), applied at the filter
  step following their arrival (the heading moved forward by the AHRS yaw rate times its age).
- the RC commands (`RcCommand`, ArduSub channels 5 forward and 6 lateral; PAPER_NOTES "AUV")
  through an expected-speed map (below). There is no DVL: speed comes from the thrusters only.
  The yaw channel 4 is not used: the AHRS yaw rate drives the heading, which is better than any
  map of the yaw PWM.

The history covers ``history_s`` (10 s): a fix delivered later than that after its measurement
is ``too_old`` and dropped (re-propagation cost grows with the delay, not with the history).

State x = [n, e, d, psi, u, v, c_n, c_e, k]: NED position [m], heading [rad], surge and sway
speed through the water [m/s], the water current in NED [m/s] (estimated: the paper's field test
had a river current; PAPER_NOTES "Field-test conditions") and a scale k on the speed map (the
map is a guess; k is separable from the current once the AUV has turned). Motion model (Fossen
2011, Sec 10.3, kinematics with an irrotational current, plus a first-order speed response):

    n' = u cos psi - v sin psi + c_n      psi' = r_ahrs                c_n' = w, c_e' = w
    e' = u sin psi + v cos psi + c_e      u' = (k U(ch5) - u) / T_u    d'   = w,  k' = w
                                          v' = (k V(ch6) - v) / T_v

discretised per step dt: Euler for n, e, d, psi; exact exponential for u, v; F = df/dx (Euler),
Q = diag(q) dt with the process-noise densities ``q_*`` (white noise on every state: the model
is crude and the filter must know it).

Expected-speed map (our model, stated so it can be checked): a T200 thruster's force beyond its
+-36 us dead band grows roughly linearly with the PWM offset to full force at +-400 us (Blue
Robotics T200 performance data, 12 V), and a BlueROV2's drag is mostly quadratic (Wu 2018:
X_|u|u = -18.18 vs X_u = -4.03), so the steady speed goes with the square root of the force:
U = u_max sgn(x) sqrt((|x| - 36) / 364), x = pwm - 1500 us, clipped to [0, 1] inside the root
(``u_max_fwd_mps`` 1.0 forward, ``u_max_rev_mps`` 0.8 astern (29 N vs 36 N reverse thrust),
``v_max_mps`` 0.6 lateral). T_u = T_v = 1 s is (m - X_udot) / (X_u + 2 X_|u|u |u|) of Wu's
coefficients near 0.5 m/s (17 / 22 s, rounded up). The map is only a prior: u and the current
absorb its error, which the USBL makes observable as the heading changes.

Innovation gate: a USBL fix whose squared Mahalanobis distance nu^T S^-1 nu exceeds
chi2_2(``gate_prob``) (13.8 at 0.999) is rejected as an outlier (Bar-Shalom, Li & Kirubarajan,
"Estimation with Applications to Tracking and Navigation", 2001, Sec 5.4.2). Heading and depth
are gated the same way with one degree of freedom.

Lock-out recovery: ``relock_after`` (4) consecutive gated-out fixes that form a consistent track
mean the filter has lost the AUV (not multipath); their covariance is inflated and the newest is
fused (``stats['relocks']``; `AuvPositionFilter._maybe_relock`).

Rejected inputs are counted in ``stats`` and never fused: non-finite values or covariances,
covariances that are not positive definite, fixes not later than the previous fix
(``out_of_order``), older than the history (``too_old``) or far in the future (``future``),
and AHRS/depth/command messages whose stamps go backwards.

Outputs `Odometry` at each `step(t)` (the controller's rate, ``rate_hz`` 10 Hz): position,
heading, surge/sway speed, yaw rate, with the 6x6 covariance over (n, e, d, roll, pitch, yaw)
(roll/pitch from the AHRS with ``tilt_var``).

Speed: the numerical core is a handful of numba kernels over preallocated arrays (no allocation
per update). The plain-Python kernels stay available as ``_predict.py_func`` etc. and a test
checks them against a textbook NumPy implementation.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import ConfigError
from ..frames import ssa
from ..messages import Attitude, Depth, Odometry, RcCommand

__all__ = ["AuvFilterParams", "AuvPositionFilter", "speed_from_pwm", "NX"]

NX = 9
IN, IE, ID, IPSI, IU, IV, ICN, ICE, IK = range(NX)
_CHI2_2 = {0.99: 9.2103, 0.995: 10.5966, 0.999: 13.8155, 0.9999: 18.4207}


def _chi2_2dof(p: float) -> float:
    """Quantile of chi-square with 2 degrees of freedom: -2 ln(1 - p) (exact for 2 dof)."""
    return -2.0 * math.log1p(-p)


def _chi2_1dof(p: float) -> float:
    """Quantile of chi-square with 1 degree of freedom: (sqrt(2) erfinv(p))^2, by bisection on erf."""
    lo, hi = 0.0, 40.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if math.erf(math.sqrt(mid / 2.0)) < p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def speed_from_pwm(pwm_us: float, v_max_fwd: float, v_max_rev: float, deadband_us: float = 36.0,
                   full_us: float = 400.0) -> float:
    """Expected steady speed [m/s] for an RC channel PWM [us] (module docstring, the square-root map)."""
    x = float(pwm_us) - 1500.0
    a = abs(x)
    if not math.isfinite(x) or a <= deadband_us:
        return 0.0
    frac = min((a - deadband_us) / (full_us - deadband_us), 1.0)
    return (v_max_fwd if x > 0 else -v_max_rev) * math.sqrt(frac)


@dataclass(frozen=True)
class AuvFilterParams:
    """Filter parameters (module docstring). Process-noise densities q_* in (unit)^2 / s."""

    rate_hz: float = 10.0
    u_max_fwd_mps: float = 1.0
    u_max_rev_mps: float = 0.8
    v_max_mps: float = 0.6
    pwm_deadband_us: float = 36.0
    t_u_s: float = 1.0
    t_v_s: float = 1.0
    q_pos: float = 1e-4
    q_depth: float = 0.01
    q_psi: float = 1e-4
    q_u: float = 2e-3
    q_v: float = 2e-3
    q_current: float = 2e-5
    q_scale: float = 1e-6
    heading_std_deg: float = 1.5
    depth_std_m: float = 0.03
    tilt_std_deg: float = 0.5
    gate_prob: float = 0.999
    history_s: float = 10.0
    future_tol_s: float = 1.0
    init_current_std_mps: float = 0.1
    init_speed_std_mps: float = 0.1
    init_scale_std: float = 0.15
    init_consistency_m: float = 3.0
    relock_after: int = 4
    frame_id: str = "ned"

    def __post_init__(self) -> None:
        pos = ("rate_hz", "u_max_fwd_mps", "u_max_rev_mps", "v_max_mps", "t_u_s", "t_v_s", "heading_std_deg",
               "depth_std_m", "history_s", "future_tol_s", "init_current_std_mps", "init_speed_std_mps",
               "init_consistency_m", "tilt_std_deg", "init_scale_std")
        nonneg = ("pwm_deadband_us", "q_pos", "q_depth", "q_psi", "q_u", "q_v", "q_current", "q_scale")
        for k in pos:
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"filter.{k} must be > 0, got {v}")
        for k in nonneg:
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"filter.{k} must be >= 0, got {v}")
        if not 0.5 < self.gate_prob < 1.0:
            raise ConfigError(f"filter.gate_prob must be within (0.5, 1), got {self.gate_prob}")
        if self.pwm_deadband_us >= 400:
            raise ConfigError(f"filter.pwm_deadband_us must be < 400, got {self.pwm_deadband_us}")
        if not (isinstance(self.relock_after, int) and self.relock_after >= 2):
            raise ConfigError(f"filter.relock_after must be an integer >= 2, got {self.relock_after}")
        if self.history_s * self.rate_hz > 2000:
            raise ConfigError(f"filter.history_s * rate_hz must be <= 2000 steps, got {self.history_s * self.rate_hz}")

    @classmethod
    def bluerov2(cls, **kw) -> "AuvFilterParams":
        """Defaults for the paper's BlueROV2-class AUV (module docstring)."""
        return cls(**kw)

    @property
    def gate_chi2(self) -> float:
        return _chi2_2dof(self.gate_prob)

    @property
    def q(self) -> np.ndarray:
        return np.array([self.q_pos, self.q_pos, self.q_depth, self.q_psi, self.q_u, self.q_v,
                         self.q_current, self.q_current, self.q_scale])


# ------------------------------------------------------------------------------- numerical core
def _predict(x, P, dt, uc, vc, r, tu, tv, q, F, T):
    """Propagate x, P by dt [s] with inputs (U, V, r) in place. F, T: (NX, NX) work arrays."""
    psi, u, v, ks = x[3], x[4], x[5], x[8]
    c, s = math.cos(psi), math.sin(psi)
    au, av = math.exp(-dt / tu), math.exp(-dt / tv)
    x[0] += (u * c - v * s + x[6]) * dt
    x[1] += (u * s + v * c + x[7]) * dt
    x[3] += r * dt
    x[3] = (x[3] + math.pi) % (2.0 * math.pi) - math.pi
    x[4] = ks * uc + (u - ks * uc) * au
    x[5] = ks * vc + (v - ks * vc) * av
    for i in range(NX):
        for j in range(NX):
            F[i, j] = 0.0
        F[i, i] = 1.0
    F[0, 3] = (-u * s - v * c) * dt
    F[0, 4] = c * dt
    F[0, 5] = -s * dt
    F[0, 6] = dt
    F[1, 3] = (u * c - v * s) * dt
    F[1, 4] = s * dt
    F[1, 5] = c * dt
    F[1, 7] = dt
    F[4, 4] = au
    F[5, 5] = av
    F[4, 8] = uc * (1.0 - au)
    F[5, 8] = vc * (1.0 - av)
    # T = F P ; P = T F^T + Q dt
    for i in range(NX):
        for j in range(NX):
            acc = 0.0
            for k in range(NX):
                acc += F[i, k] * P[k, j]
            T[i, j] = acc
    for i in range(NX):
        for j in range(i, NX):
            acc = 0.0
            for k in range(NX):
                acc += T[i, k] * F[j, k]
            P[i, j] = acc
            P[j, i] = acc
    for i in range(NX):
        P[i, i] += q[i] * dt


def _update_scalar(x, P, i, z, var, angle, gate, K):
    """Update state i with measurement z (variance var). Returns d^2, or -d^2 if gated out."""
    nu = z - x[i]
    if angle:
        nu = (nu + math.pi) % (2.0 * math.pi) - math.pi
    s = P[i, i] + var
    d2 = nu * nu / s
    if d2 > gate:
        return -d2
    for k in range(NX):
        K[k] = P[k, i] / s
    for k in range(NX):
        x[k] += K[k] * nu
    # P -= K H P = K (s K)^T, since P[i, :] = s K^T (P symmetric)
    for a in range(NX):
        for b in range(a, NX):
            P[a, b] -= K[a] * K[b] * s
            P[b, a] = P[a, b]
    if angle:
        x[i] = (x[i] + math.pi) % (2.0 * math.pi) - math.pi
    return d2


def _update_pos(x, P, zn, ze, r00, r01, r11, gate, K, T):
    """Update (n, e) with a position fix of covariance [[r00, r01], [r01, r11]]. d^2, or -d^2 if gated."""
    nu0, nu1 = zn - x[0], ze - x[1]
    s00, s01, s11 = P[0, 0] + r00, P[0, 1] + r01, P[1, 1] + r11
    det = s00 * s11 - s01 * s01
    if not det > 0.0:
        return -1e300
    i00, i01, i11 = s11 / det, -s01 / det, s00 / det
    d2 = nu0 * (i00 * nu0 + i01 * nu1) + nu1 * (i01 * nu0 + i11 * nu1)
    if d2 > gate:
        return -d2
    # K = P[:, :2] S^-1 (8x2), stored in K (first 8) and T[:, 0] (second column)
    for k in range(NX):
        p0, p1 = P[k, 0], P[k, 1]
        K[k] = p0 * i00 + p1 * i01
        T[k, 0] = p0 * i01 + p1 * i11
    for k in range(NX):
        x[k] += K[k] * nu0 + T[k, 0] * nu1
    # P -= K H P = K P[0, :] + K2 P[1, :]; compute the upper triangle from the old rows, then mirror
    for b in range(NX):
        T[b, 1] = P[0, b]
        T[b, 2] = P[1, b]
    for a in range(NX):
        for b in range(a, NX):
            P[a, b] -= K[a] * T[b, 1] + T[a, 0] * T[b, 2]
            P[b, a] = P[a, b]
    x[3] = (x[3] + math.pi) % (2.0 * math.pi) - math.pi
    return d2


def _apply_meas(x, P, z, gates, K):
    """Apply the stored fast measurements z = [psi, var_psi, d, var_d] (NaN: none). Returns a bit mask of rejects."""
    rej = 0
    if z[1] == z[1]:
        if _update_scalar(x, P, 3, z[0], z[1], True, gates[0], K) < 0:
            rej |= 1
    if z[3] == z[3]:
        if _update_scalar(x, P, 2, z[2], z[3], False, gates[0], K) < 0:
            rej |= 2
    return rej


def _delayed_fix(ht, hx, hP, hin, hz, H, newest, count, tm, zn, ze, r00, r01, r11, prm, q, x, P, F, T, K, xs, Ps):
    """Apply a position fix at time tm inside the history ring and re-propagate to the newest slot.

    Ring: slot k holds (t_k, posterior x_k, P_k, inputs used from t_k on, fast measurements
    applied at t_k). x, P (out): the new newest posterior. prm = [tu, tv, gate2, gate1].
    Returns d^2 (accepted), -d^2 (gated out; the history is left unchanged) or -1e300 (too old).
    """
    # find j: the newest slot with t_j <= tm
    j = -1
    for back in range(count):
        idx = (newest - back) % H
        if ht[idx] <= tm:
            j = idx
            break
    if j < 0:
        return -1e300
    for a in range(NX):
        xs[a] = hx[j, a]
        for b in range(NX):
            Ps[a, b] = hP[j, a, b]
    dt0 = tm - ht[j]
    if dt0 > 0:
        _predict(xs, Ps, dt0, hin[j, 0], hin[j, 1], hin[j, 2], prm[0], prm[1], q, F, T)
    d2 = _update_pos(xs, Ps, zn, ze, r00, r01, r11, prm[2], K, T)
    if d2 < 0:
        return d2
    k = j
    while k != newest:
        kn = (k + 1) % H
        dt = ht[kn] - (tm if k == j else ht[k])
        if dt > 0:
            _predict(xs, Ps, dt, hin[k, 0], hin[k, 1], hin[k, 2], prm[0], prm[1], q, F, T)
        _apply_meas(xs, Ps, hz[kn], prm[3:], K)
        for a in range(NX):
            hx[kn, a] = xs[a]
            for b in range(NX):
                hP[kn, a, b] = Ps[a, b]
        k = kn
    if j == newest:  # the fix is after the newest slot's time: the newest posterior now sits at tm
        # keep slot times exact: re-predict the fixed state back onto nothing; store it at tm
        ht[newest] = tm
        for a in range(NX):
            hx[newest, a] = xs[a]
            for b in range(NX):
                hP[newest, a, b] = Ps[a, b]
    for a in range(NX):
        x[a] = xs[a]
        for b in range(NX):
            P[a, b] = Ps[a, b]
    return d2


_jit = njit(cache=True, fastmath=False, nogil=True)
_predict = _jit(_predict)
_update_scalar = _jit(_update_scalar)
_update_pos = _jit(_update_pos)
_apply_meas = _jit(_apply_meas)
_delayed_fix = _jit(_delayed_fix)


# ------------------------------------------------------------------------------- the filter
class AuvPositionFilter:
    """The AUV position filter (module docstring).

    Feed ``on_command(RcCommand)``, ``on_attitude(Attitude)``, ``on_depth(Depth)``,
    ``on_usbl(Odometry)`` (from `UsblNavigator`) as they arrive, call ``step(t)`` at the
    controller's rate; ``step`` returns the estimate as `Odometry` (None until the first USBL
    fixes have initialised the position).
    """

    def __init__(self, params: AuvFilterParams | None = None) -> None:
        p = self.params = params or AuvFilterParams()
        self.H = int(math.ceil(p.history_s * p.rate_hz)) + 4
        H = self.H
        self.ht = np.full(H, -np.inf)
        self.hx = np.zeros((H, NX))
        self.hP = np.zeros((H, NX, NX))
        self.hin = np.zeros((H, 3))
        self.hz = np.full((H, 4), np.nan)
        self.newest = 0
        self.count = 0
        self.x = np.zeros(NX)
        self.P = np.eye(NX)
        self._q = p.q
        self._gate1 = _chi2_1dof(p.gate_prob)
        self._prm = np.array([p.t_u_s, p.t_v_s, p.gate_chi2, self._gate1])
        self._F = np.zeros((NX, NX))
        self._T = np.zeros((NX, NX))
        self._K = np.zeros(NX)
        self._xs = np.zeros(NX)
        self._Ps = np.zeros((NX, NX))
        self._zbuf = np.full(4, np.nan)
        self._cov0 = np.full((6, 6), np.nan)
        self._cov0[3, 3] = self._cov0[4, 4] = math.radians(p.tilt_std_deg) ** 2
        self.t = -math.inf
        self.initialized = False
        self._cand: tuple[float, float, float] | None = None
        self._pending_fixes: list[tuple[float, float, float, float, float, float]] = []
        self._cmd = (0.0, 0.0)
        self._cmd_stamp = -math.inf
        self._att: Attitude | None = None
        self._att_new = False
        self._depth: Depth | None = None
        self._depth_new = False
        self._last_fix_t = -math.inf
        self._rejected_run: list[tuple] = []
        self.stats: Counter[str] = Counter()
        self.last_d2 = math.nan

    # ---------------------------------------------------------------- inputs
    def on_command(self, msg: RcCommand) -> None:
        p = self.params
        if not (math.isfinite(msg.stamp) and math.isfinite(msg.ch5_pwm_us) and math.isfinite(msg.ch6_pwm_us)):
            self.stats["command_invalid"] += 1
            return
        if msg.stamp < self._cmd_stamp:
            self.stats["command_out_of_order"] += 1
            return
        self._cmd_stamp = msg.stamp
        self._cmd = (speed_from_pwm(msg.ch5_pwm_us, p.u_max_fwd_mps, p.u_max_rev_mps, p.pwm_deadband_us),
                     speed_from_pwm(msg.ch6_pwm_us, p.v_max_mps, p.v_max_mps, p.pwm_deadband_us))

    def on_attitude(self, msg: Attitude) -> None:
        if not (math.isfinite(msg.stamp) and math.isfinite(msg.yaw)):
            self.stats["attitude_invalid"] += 1
            return
        if self._att is not None and msg.stamp < self._att.stamp:
            self.stats["attitude_out_of_order"] += 1
            return
        self._att, self._att_new = msg, True

    def on_depth(self, msg: Depth) -> None:
        if not (math.isfinite(msg.stamp) and math.isfinite(msg.depth_m) and msg.depth_m >= -1.0):
            self.stats["depth_invalid"] += 1
            return
        if self._depth is not None and msg.stamp < self._depth.stamp:
            self.stats["depth_out_of_order"] += 1
            return
        self._depth, self._depth_new = msg, True

    def on_usbl(self, fix: Odometry) -> bool:
        """Take a USBL position (stamped at the AUV's epoch). True if it was fused (or queued to be)."""
        t_m = fix.stamp
        cov = fix.covariance
        try:
            r00, r01, r11 = float(cov[0, 0]), float(cov[0, 1]), float(cov[1, 1])
        except (IndexError, TypeError, ValueError):
            self.stats["usbl_invalid"] += 1
            return False
        if not all(math.isfinite(v) for v in (t_m, fix.north, fix.east, r00, r01, r11)):
            self.stats["usbl_invalid"] += 1
            return False
        if not (r00 > 0 and r11 > 0 and r00 * r11 - r01 * r01 > 0):
            self.stats["usbl_covariance"] += 1
            return False
        if t_m <= self._last_fix_t:
            self.stats["usbl_out_of_order"] += 1
            return False
        if self.initialized and t_m > self.t + self.params.future_tol_s:
            self.stats["usbl_future"] += 1
            return False
        if not self.initialized:
            self._last_fix_t = t_m
            self._try_init(t_m, fix)
            return self.initialized
        if t_m >= self.t:  # after the filter clock: apply inside the next step, at its time
            self._last_fix_t = t_m
            self._pending_fixes.append((t_m, fix.north, fix.east, r00, r01, r11))
            return True
        if t_m < self.ht[(self.newest - self.count + 1) % self.H]:
            self.stats["usbl_too_old"] += 1
            return False
        self._last_fix_t = t_m
        d2 = _delayed_fix(self.ht, self.hx, self.hP, self.hin, self.hz, self.H, self.newest, self.count, t_m,
                          fix.north, fix.east, r00, r01, r11, self._prm, self._q, self.x, self.P, self._F, self._T,
                          self._K, self._xs, self._Ps)
        return self._count_fix(d2, (t_m, fix.north, fix.east, r00, r01, r11))

    def _count_fix(self, d2: float, fix: tuple | None = None) -> bool:
        if d2 <= -1e299:
            self.stats["usbl_too_old"] += 1
            return False
        if d2 < 0:
            self.stats["outliers_rejected"] += 1
            self.last_d2 = -d2
            if fix is not None:
                self._rejected_run.append(fix)
                return self._maybe_relock()
            return False
        self.stats["fixes_used"] += 1
        self.last_d2 = d2
        self._rejected_run.clear()
        return True

    def _maybe_relock(self) -> bool:
        """Recover from a lock-out (the estimate has left the fixes and the gate rejects them all).

        ``relock_after`` consecutive gated-out fixes that agree with each other (successive ones
        within ``init_consistency_m`` + u_max dt) are a track the filter has lost, not multipath
        (2 % outliers: four in a row 1.6e-7, and reflections do not line up). The covariance of
        the position (by the squared innovation plus R), speeds and current (by their initial
        variances) is then inflated through the whole history and the newest of those fixes is
        fused. Returns True if it was fused."""
        p = self.params
        run = self._rejected_run
        if len(run) < p.relock_after:
            return False
        last = run[-p.relock_after:]
        for a, b in zip(last[:-1], last[1:]):
            if math.hypot(b[1] - a[1], b[2] - a[2]) > p.init_consistency_m + p.u_max_fwd_mps * (b[0] - a[0]):
                del run[: len(run) - p.relock_after + 1]
                return False
        t_m, zn, ze, r00, r01, r11 = run[-1]
        run.clear()
        infl = (zn - self.x[IN]) ** 2 + (ze - self.x[IE]) ** 2 + r00 + r11
        sv, sc = p.init_speed_std_mps ** 2, p.init_current_std_mps ** 2
        for P in (self.hP, self.P[None]):
            P[:, IN, IN] += infl
            P[:, IE, IE] += infl
            P[:, IU, IU] += sv
            P[:, IV, IV] += sv
            P[:, ICN, ICN] += sc
            P[:, ICE, ICE] += sc
        self.stats["relocks"] += 1
        d2 = _delayed_fix(self.ht, self.hx, self.hP, self.hin, self.hz, self.H, self.newest, self.count, t_m, zn, ze,
                          r00, r01, r11, self._prm, self._q, self.x, self.P, self._F, self._T, self._K, self._xs,
                          self._Ps)
        if d2 >= 0:
            self.stats["fixes_used"] += 1
            self.stats["outliers_rejected"] -= 1  # it was not an outlier after all
            return True
        self.stats["relock_failed"] += 1
        return False

    def _try_init(self, t_m: float, fix: Odometry) -> None:
        """Initialise on two consecutive fixes that agree (a first outlier must not seed the filter)."""
        p = self.params
        if self._cand is not None:
            tc, nc, ec = self._cand
            tol = p.init_consistency_m + p.u_max_fwd_mps * (t_m - tc)
            if math.hypot(fix.north - nc, fix.east - ec) <= tol:
                self._initialize(t_m, fix)
                return
            self.stats["init_discarded"] += 1
        self._cand = (t_m, fix.north, fix.east)

    def _initialize(self, t_m: float, fix: Odometry) -> None:
        p = self.params
        x = np.zeros(NX)
        P = np.zeros((NX, NX))
        x[IN], x[IE] = fix.north, fix.east
        P[:2, :2] = fix.covariance[:2, :2]
        x[ID] = self._depth.depth_m if self._depth is not None else (fix.down if math.isfinite(fix.down) else 0.0)
        P[ID, ID] = p.depth_std_m ** 2 if self._depth is not None else 1.0
        x[IPSI] = self._att.yaw if self._att is not None else 0.0
        P[IPSI, IPSI] = math.radians(p.heading_std_deg) ** 2 if self._att is not None else math.pi ** 2
        x[IU], x[IV] = self._cmd
        P[IU, IU] = P[IV, IV] = p.init_speed_std_mps ** 2
        P[ICN, ICN] = P[ICE, ICE] = p.init_current_std_mps ** 2
        x[IK] = 1.0
        P[IK, IK] = p.init_scale_std ** 2
        self.x[:], self.P[:] = x, P
        self.t = t_m
        self.initialized = True
        self.stats["fixes_used"] += 1
        self._store(t_m, np.full(4, np.nan))

    def _store(self, t: float, z: np.ndarray, carry: bool = False) -> None:
        """A new newest slot at t. ``carry``: an intermediate slot (a fix between two steps) keeps the
        previous slot's inputs (zero-order hold between the controller's ticks)."""
        prev = self.newest
        self.newest = (self.newest + 1) % self.H
        k = self.newest
        self.ht[k] = t
        self.hx[k] = self.x
        self.hP[k] = self.P
        if carry and self.count:
            self.hin[k] = self.hin[prev]
        else:
            self.hin[k, 0], self.hin[k, 1] = self._cmd
            att = self._att
            self.hin[k, 2] = att.r if (att is not None and math.isfinite(att.r)) else 0.0
        self.hz[k] = z
        self.count = min(self.count + 1, self.H)

    # ---------------------------------------------------------------- the step
    def step(self, t: float) -> Odometry | None:
        """Advance the filter to time t [s] (the controller's tick) and return the estimate."""
        if not self.initialized:
            return None
        if not math.isfinite(t) or t < self.t:
            self.stats["step_out_of_order"] += 1
            return self.odometry()
        p = self.params
        # fixes that fell between the last step and now, in time order, at their own times
        if self._pending_fixes:
            self._pending_fixes.sort()
            for (t_m, zn, ze, r00, r01, r11) in self._pending_fixes:
                if t_m > t:
                    break
                self._advance(t_m, np.full(4, np.nan), carry=True)
                d2 = _delayed_fix(self.ht, self.hx, self.hP, self.hin, self.hz, self.H, self.newest, self.count,
                                  t_m, zn, ze, r00, r01, r11, self._prm, self._q, self.x, self.P, self._F,
                                  self._T, self._K, self._xs, self._Ps)
                self._count_fix(d2, (t_m, zn, ze, r00, r01, r11))
            self._pending_fixes = [f for f in self._pending_fixes if f[0] > t]
        z = self._zbuf
        z[:] = np.nan
        att = self._att
        if self._att_new and att is not None:
            r = att.r if math.isfinite(att.r) else 0.0
            z[0] = att.yaw + r * (t - att.stamp)
            z[1] = math.radians(p.heading_std_deg) ** 2
            self._att_new = False
        if self._depth_new and self._depth is not None:
            z[2] = self._depth.depth_m
            z[3] = p.depth_std_m ** 2
            self._depth_new = False
        self._advance(t, z)
        return self.odometry()

    def _advance(self, t: float, z: np.ndarray, carry: bool = False) -> None:
        dt = t - self.t
        k = self.newest
        if dt > 0:
            _predict(self.x, self.P, dt, self.hin[k, 0], self.hin[k, 1], self.hin[k, 2], self._prm[0], self._prm[1],
                     self._q, self._F, self._T)
        rej = _apply_meas(self.x, self.P, z, self._prm[3:], self._K)
        if rej & 1:
            self.stats["heading_rejected"] += 1
        if rej & 2:
            self.stats["depth_rejected"] += 1
        self.t = t
        if dt > 0 or self.count == 0:
            self._store(t, z.copy(), carry)
        else:  # same time as the newest slot: refresh it (and remember what was applied there)
            self.hx[k], self.hP[k] = self.x, self.P
            for a in (0, 2):
                if z[a + 1] == z[a + 1]:
                    self.hz[k, a], self.hz[k, a + 1] = z[a], z[a + 1]
            if not carry:
                self.hin[k, 0], self.hin[k, 1] = self._cmd

    # ---------------------------------------------------------------- outputs
    @property
    def current_ne(self) -> tuple[float, float]:
        return float(self.x[ICN]), float(self.x[ICE])

    @property
    def horizontal_std_m(self) -> float:
        """sqrt(trace of the horizontal position covariance) [m]."""
        return math.sqrt(max(self.P[0, 0] + self.P[1, 1], 0.0))

    _DST = np.ix_([0, 1, 2, 5], [0, 1, 2, 5])  # Odometry covariance rows/cols (n, e, d, yaw)
    _SRC = np.ix_([IN, IE, ID, IPSI], [IN, IE, ID, IPSI])

    def odometry(self) -> Odometry:
        x, p = self.x, self.params
        cov = self._cov0.copy()
        cov[self._DST] = self.P[self._SRC]
        att = self._att
        return Odometry(stamp=self.t, frame_id=p.frame_id, north=float(x[IN]), east=float(x[IE]), down=float(x[ID]),
                        roll=float(att.roll) if att is not None else 0.0,
                        pitch=float(att.pitch) if att is not None else 0.0,
                        yaw=float(ssa(float(x[IPSI]))), u=float(x[IU]), v=float(x[IV]), w=math.nan,
                        r=float(att.r) if att is not None and math.isfinite(att.r) else math.nan, covariance=cov)
