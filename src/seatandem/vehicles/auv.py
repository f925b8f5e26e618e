"""The paper's AUV as a 6-DOF BlueROV2 (standard frame: six T200s, four vectored at 45 deg).

The paper gives no AUV model (Section 2.4); this is Fossen's 6-DOF model (Fossen 2011,
"Handbook of Marine Craft Hydrodynamics and Motion Control", Sec 7.5, 6-DOF models for ROVs and
AUVs, with Property 10.1 (Sec 10.3) for a constant irrotational current) with the BlueROV2 parameters of PAPER_NOTES.md
(C.-J. Wu 2018; von Benzon et al. 2022):

    M nu_r' + C(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau = B f(pwm)
    eta' = J(eta) nu_r + [V_c; 0]

- eta = (north, east, down, phi, theta, psi) [m, rad], NED and zyx Euler angles (paper Eq 14);
  nu_r = (u, v, w, p, q, r) - (R^T V_c; 0): body FRD velocities relative to the water.
  Euler angles are singular at theta = +-90 deg; a BlueROV2 never pitches near that (the
  restoring moment of the CB above the CG keeps |theta| small), so we keep them.
- Body origin at the centre of gravity (r_g = 0): M = M_RB + M_A = diag(m - X_udot, m - Y_vdot,
  m - Z_wdot, I_x - K_pdot, I_y - M_qdot, I_z - N_rdot).
- C = C_RB + C_A, both skew-symmetric: C_RB = [[m S(nu2), 0], [0, -S(I nu2)]] (the
  linear-velocity-independent form, Fossen 2011 Sec 3.3, which makes Property 10.1 exact) and
  C_A = [[0, -S(A11 nu1)], [-S(A11 nu1), -S(A22 nu2)]] (Sec 6.3, diagonal M_A); it contains
  the Munk moment.
- D(nu_r) = -diag(X_u, ..., N_r) - diag(X_|u|u |u|, ..., N_|r|r |r|): every derivative <= 0
  (Fossen's sign; a zero-input run never gains kinetic energy, tested).
- g(eta) (Fossen 2011 Sec 4.1, submerged vehicle) with weight W = m g at the CG and buoyancy B at r_b, B scaled by the
  submerged fraction within `height_m` of the surface (a free surface: the vehicle floats awash
  instead of rising into the air); the real BlueROV2 is
  trimmed slightly positive (it surfaces when the thrusters stop). Our estimates (the cited
  papers give no CG/CB for the standard frame): B - W = +2 N (about 0.2 kgf), the CG 6 cm
  below the frame centre (ballast and battery at the bottom) and the CB 2 cm above it (foam
  on top), i.e. BG = 8 cm. Why: the thrust positions of PAPER_NOTES are from the frame centre;
  with the CG there, forward thrust 8.5 cm below the CG plus the Munk moment of the added
  masses, (m_33 - m_11) u w, pitch the model over above ~0.4 m/s, which a BlueROV2 does not
  do. With these values the passive pitch at the default survey speed (0.44 m/s) is ~1 deg.
- Thrusters: six T200s (`thrusters.T200Params`) at the PAPER_NOTES positions and directions
  (measured from the frame centre, moved to the CG here); tau = B f with B the 6 x 6
  allocation matrix (columns [d_i; r_i x d_i]); rank 5: pitch is not actuated (the vertical
  thrusters sit at x = 0).
- Inputs arrive as ArduSub's RC channels in MANUAL mode (`ardusub_mix`), exactly as the paper's
  autopilot sends /rc_channel3 (heave), /rc_channel4 (yaw), /rc_channel5 (surge).

State x (nx = 12): north, east, down [m], phi, theta, psi [rad], u, v, w [m/s] and p, q, r
[rad/s] relative to the water. Input u (nu = 9) of the public f: six thruster PWMs [us] and the
current (north, east, down) [m/s].

`auv_dynamics(t, x, u, params)` is the public f(t, x, u, p) on one state or a batch (B, 12);
`Auv` is the stateful simulator (ArduSub mixing, T200 curve and a fused numba RK4 step over a
structure-of-arrays batch, tested against `integrate.rk4_step` on `auv_dynamics`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError
from .environment import Current
from .thrusters import T200Params, _thrust

NX = 12
NU = 9
N_THRUSTERS = 6
IX_N, IX_E, IX_D, IX_PHI, IX_THETA, IX_PSI, IX_U, IX_V, IX_W, IX_P, IX_Q, IX_R = range(12)
STATE_NAMES = ("north", "east", "down", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
GRAVITY = 9.81  # m/s^2

_S2 = math.sqrt(0.5)
#: Thruster positions, body FRD [m] from the frame centre (PAPER_NOTES "AUV"; von Benzon et al. 2022):
#: T1 front-right, T2 front-left, T3 rear-right, T4 rear-left (horizontal, 45 deg), T5 right
#: and T6 left vertical; numbering and signs as ArduSub's "vectored" frame (AP_Motors6DOF).
THRUSTER_POSITIONS = ((0.156, 0.111, 0.085), (0.156, -0.111, 0.085), (-0.156, 0.111, 0.085),
                      (-0.156, -0.111, 0.085), (0.0, 0.109, -0.077), (0.0, -0.109, -0.077))
#: Unit thrust direction for PWM > 1500 (body FRD).
THRUSTER_DIRECTIONS = ((-_S2, _S2, 0.0), (-_S2, -_S2, 0.0), (_S2, _S2, 0.0), (_S2, -_S2, 0.0),
                       (0.0, 0.0, 1.0), (0.0, 0.0, 1.0))

#: ArduSub SUB_FRAME_VECTORED motor factors (AP_Motors6DOF::setup_motors), per thruster:
#: (yaw, throttle, forward, lateral); the roll factors (+1, -1 on T5, T6) multiply the roll
#: channel, which the paper's autopilot leaves at neutral.
ARDUSUB_FACTORS = np.array([[1.0, 0.0, -1.0, 1.0], [-1.0, 0.0, -1.0, -1.0], [-1.0, 0.0, 1.0, 1.0],
                            [1.0, 0.0, 1.0, -1.0], [0.0, -1.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0]])
#: AP_Motors6DOF forward/vertical decoupling: which thrusters are "rear" for each travel direction.
ARDUSUB_FV_DIRECTION = np.array([-1.0, -1.0, 1.0, 1.0, 0.0, 0.0])
RC_NEUTRAL_US = 1500.0
RC_HALF_RANGE_US = 400.0

_JIT = dict(cache=True, fastmath=True, error_model="numpy")
_HYDRO = ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot",
          "X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r",
          "X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr")


@dataclass(frozen=True)
class AuvParams:
    """BlueROV2 (standard, six thrusters) in Fossen's sign convention (derivatives <= 0).

    Rigid body, added mass, linear and quadratic damping: C.-J. Wu, "6-DoF Modelling and Control
    of a Remotely Operated Vehicle", Flinders University 2018 (values in PAPER_NOTES.md). Units:
    kg, kg m^2, N s/m, N s^2/m^2 (rotational: N m s/rad, N m s^2/rad^2).
    """

    m: float = 11.5
    I_x: float = 0.16
    I_y: float = 0.16
    I_z: float = 0.16
    X_udot: float = -5.5
    Y_vdot: float = -12.7
    Z_wdot: float = -14.57
    K_pdot: float = -0.12
    M_qdot: float = -0.12
    N_rdot: float = -0.12
    X_u: float = -4.03
    Y_v: float = -6.22
    Z_w: float = -5.18
    K_p: float = -0.07
    M_q: float = -0.07
    N_r: float = -0.07
    X_uu: float = -18.18
    Y_vv: float = -21.66
    Z_ww: float = -36.99
    K_pp: float = -1.55
    M_qq: float = -1.55
    N_rr: float = -1.55
    net_buoyancy_n: float = 2.0  # B - W [N]; > 0: the vehicle floats up with the thrusters off
    r_g_frame: tuple[float, float, float] = (0.0, 0.0, 0.06)  # CG, FRD from the frame centre [m]
    r_b_frame: tuple[float, float, float] = (0.0, 0.0, -0.02)  # CB, FRD from the frame centre [m]
    length_m: float = 0.457
    height_m: float = 0.254  # BlueROV2 frame height: the free-surface band of the buoyancy [m]
    thruster_positions: tuple = THRUSTER_POSITIONS
    thruster_directions: tuple = THRUSTER_DIRECTIONS
    t200: T200Params = field(default_factory=T200Params.at_12v)

    def __post_init__(self) -> None:
        for k in ("m", "I_x", "I_y", "I_z", "length_m", "height_m"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"auv.{k} must be > 0, got {v}")
        for k in _HYDRO:
            v = getattr(self, k)
            if not (math.isfinite(v) and v <= 0):
                raise ConfigError(f"auv.{k} must be <= 0 in Fossen's sign convention (added mass and "
                                  f"damping of a physical, dissipative vehicle), got {v}")
        if not math.isfinite(self.net_buoyancy_n) or self.weight_n + self.net_buoyancy_n <= 0:
            raise ConfigError(f"auv.net_buoyancy_n must be finite and leave B > 0, got {self.net_buoyancy_n}")
        for k in ("r_g_frame", "r_b_frame"):
            r = np.asarray(getattr(self, k), dtype=float)
            if r.shape != (3,) or not np.all(np.isfinite(r)):
                raise ConfigError(f"auv.{k} must be 3 finite numbers (FRD, m), got {getattr(self, k)}")
        pos = np.asarray(self.thruster_positions, dtype=float)
        dirs = np.asarray(self.thruster_directions, dtype=float)
        if pos.shape != (N_THRUSTERS, 3) or dirs.shape != (N_THRUSTERS, 3):
            raise ConfigError(f"auv thruster positions and directions must be {N_THRUSTERS} x 3, got "
                              f"{pos.shape} and {dirs.shape}")
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(dirs))):
            raise ConfigError("auv thruster positions and directions must be finite")
        norms = np.linalg.norm(dirs, axis=1)
        if np.any(np.abs(norms - 1.0) > 1e-9):
            raise ConfigError(f"auv thruster directions must be unit vectors, got norms {norms.tolist()}")

    @classmethod
    def bluerov2(cls) -> "AuvParams":
        """The paper's vehicle: a standard BlueROV2 (Wu 2018), slightly positively buoyant."""
        return cls()

    def neutral(self) -> "AuvParams":
        """The same vehicle with neutral buoyancy and the CB at the CG (no restoring forces)."""
        return replace(self, net_buoyancy_n=0.0, r_b_frame=self.r_g_frame)

    def with_(self, **changes) -> "AuvParams":
        return replace(self, **changes)

    # ------------------------------------------------------------------ derived
    @property
    def weight_n(self) -> float:
        """W = m g [N]."""
        return self.m * GRAVITY

    @property
    def buoyancy_n(self) -> float:
        """B = W + net buoyancy [N]."""
        return self.weight_n + self.net_buoyancy_n

    @property
    def r_b(self) -> NDArray[np.float64]:
        """Centre of buoyancy from the CG (the body origin), FRD [m]."""
        return np.asarray(self.r_b_frame, dtype=float) - np.asarray(self.r_g_frame, dtype=float)

    @property
    def thruster_positions_cg(self) -> NDArray[np.float64]:
        """Thruster positions from the CG (the body origin), FRD [m], (6, 3)."""
        return np.asarray(self.thruster_positions, dtype=float) - np.asarray(self.r_g_frame, dtype=float)

    @property
    def mass_matrix(self) -> NDArray[np.float64]:
        """M = M_RB + M_A (6 x 6, diagonal since r_g = 0)."""
        return np.diag([self.m - self.X_udot, self.m - self.Y_vdot, self.m - self.Z_wdot,
                        self.I_x - self.K_pdot, self.I_y - self.M_qdot, self.I_z - self.N_rdot])

    @property
    def allocation_matrix(self) -> NDArray[np.float64]:
        """B (6 x 6): tau = B f, column i = [d_i; r_i x d_i] (thrust f_i [N] along d_i at r_i)."""
        pos = self.thruster_positions_cg
        dirs = np.asarray(self.thruster_directions, dtype=float)
        return np.vstack([dirs.T, np.cross(pos, dirs).T])

    def as_array(self) -> NDArray[np.float64]:
        """Packed parameters for the kernels (layout in `_f`)."""
        mm = np.diag(self.mass_matrix)
        lin = [self.X_u, self.Y_v, self.Z_w, self.K_p, self.M_q, self.N_r]
        quad = [self.X_uu, self.Y_vv, self.Z_ww, self.K_pp, self.M_qq, self.N_rr]
        added = [-self.X_udot, -self.Y_vdot, -self.Z_wdot, -self.K_pdot, -self.M_qdot, -self.N_rdot]
        head = np.concatenate([1.0 / mm, [self.m, self.I_x, self.I_y, self.I_z], added, lin, quad,
                               [self.weight_n, self.buoyancy_n], self.r_b])
        return np.concatenate([head, self.allocation_matrix.reshape(-1), self.t200.as_array(), [self.height_m]])


# Offsets into AuvParams.as_array().
_P_ALLOC = 33
_P_T200 = _P_ALLOC + 36
_P_HEIGHT = _P_T200 + 7


# ------------------------------------------------------------------------------- kernels
@njit(inline="always", **_JIT)
def _f(x, tau, vc, p, out):
    """out = x' for one vehicle: x (12,), tau (6,) [N, N m], vc (3,) current NED [m/s].

    p = AuvParams.as_array(): 1/M_ii (6), m, I_x, I_y, I_z, added masses -X_udot.. (6),
    linear damping (6), quadratic damping (6), W, B, r_b (3), B (36, row-major), T200 (7).
    """
    phi, th, psi = x[3], x[4], x[5]
    u, v, w, pr, q, r = x[6], x[7], x[8], x[9], x[10], x[11]
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(th), math.sin(th)
    cp, sp = math.cos(psi), math.sin(psi)
    # eta' = J(eta) nu_r + V_c (Fossen 2011 Eqs 2.18, 2.41)
    out[0] = cp * ct * u + (-sp * cf + cp * st * sf) * v + (sp * sf + cp * cf * st) * w + vc[0]
    out[1] = sp * ct * u + (cp * cf + sf * st * sp) * v + (-cp * sf + st * sp * cf) * w + vc[1]
    out[2] = -st * u + ct * sf * v + ct * cf * w + vc[2]
    tt = st / ct
    out[3] = pr + (q * sf + r * cf) * tt
    out[4] = q * cf - r * sf
    out[5] = (q * sf + r * cf) / ct
    m, ix, iy, iz = p[6], p[7], p[8], p[9]
    ax, ay, az, ak, am, an = p[10], p[11], p[12], p[13], p[14], p[15]
    W, B = p[28], p[29]
    xb, yb, zb = p[30], p[31], p[32]
    # free surface: the displaced volume falls linearly over the hull's height as the vehicle
    # emerges (CG depth d from +h/2 to -h/2), so a positively buoyant vehicle floats awash
    h = p[_P_HEIGHT]
    sub = (x[2] + 0.5 * h) / h
    if sub < 1.0:
        B = B * max(sub, 0.0)
    wb = W - B
    # C_RB(nu) nu + C_A(nu) nu (Fossen 2011 Secs 3.3, 6.3)
    c0 = m * (q * w - r * v) + q * az * w - r * ay * v
    c1 = m * (r * u - pr * w) + r * ax * u - pr * az * w
    c2 = m * (pr * v - q * u) + pr * ay * v - q * ax * u
    c3 = (iz - iy) * q * r + (az - ay) * v * w + (an - am) * q * r
    c4 = (ix - iz) * r * pr + (ax - az) * u * w + (ak - an) * pr * r
    c5 = (iy - ix) * pr * q + (ay - ax) * u * v + (am - ak) * pr * q
    # g(eta) (Fossen 2011 Sec 4.1, r_g = 0)
    g0 = wb * st
    g1 = -wb * ct * sf
    g2 = -wb * ct * cf
    g3 = (yb * ct * cf - zb * ct * sf) * B
    g4 = (-zb * st - xb * ct * cf) * B
    g5 = (xb * ct * sf + yb * st) * B
    out[6] = (tau[0] - c0 + (p[16] + p[22] * abs(u)) * u - g0) * p[0]
    out[7] = (tau[1] - c1 + (p[17] + p[23] * abs(v)) * v - g1) * p[1]
    out[8] = (tau[2] - c2 + (p[18] + p[24] * abs(w)) * w - g2) * p[2]
    out[9] = (tau[3] - c3 + (p[19] + p[25] * abs(pr)) * pr - g3) * p[3]
    out[10] = (tau[4] - c4 + (p[20] + p[26] * abs(q)) * q - g4) * p[4]
    out[11] = (tau[5] - c5 + (p[21] + p[27] * abs(r)) * r - g5) * p[5]


@njit(inline="always", **_JIT)
def _tau(pwm, p, tau):
    """tau = B f(pwm): T200 curve per thruster, then the allocation matrix."""
    t = p[_P_T200:_P_T200 + 7]
    f0 = _thrust(pwm[0], t)
    f1 = _thrust(pwm[1], t)
    f2 = _thrust(pwm[2], t)
    f3 = _thrust(pwm[3], t)
    f4 = _thrust(pwm[4], t)
    f5 = _thrust(pwm[5], t)
    for j in range(6):
        b = _P_ALLOC + 6 * j
        tau[j] = p[b] * f0 + p[b + 1] * f1 + p[b + 2] * f2 + p[b + 3] * f3 + p[b + 4] * f4 + p[b + 5] * f5


@njit(inline="always", **_JIT)
def _mix(ch3, ch4, ch5, ch6, fv, out):
    """ArduSub MANUAL mode -> six thruster PWMs [us] (AP_Motors6DOF, SUB_FRAME_VECTORED).

    Each RC channel is normalised to [-1, 1] (RC_Channel::norm_input, 1100..1500..1900); motor
    i gets clamp(yaw y_i + throttle t_i + forward f_i + lateral l_i, -1, 1) with the frame's
    factors, the "rear" thrusters' forward share limited to 1 - FV_CPLNG_K |throttle|
    (output_armed_stabilizing_vectored), and 1500 + 400 * output us (calc_thrust_to_pwm).
    """
    thr = min(max((ch3 - RC_NEUTRAL_US) / RC_HALF_RANGE_US, -1.0), 1.0)
    yaw = min(max((ch4 - RC_NEUTRAL_US) / RC_HALF_RANGE_US, -1.0), 1.0)
    fwd = min(max((ch5 - RC_NEUTRAL_US) / RC_HALF_RANGE_US, -1.0), 1.0)
    lat = min(max((ch6 - RC_NEUTRAL_US) / RC_HALF_RANGE_US, -1.0), 1.0)
    lim = max(1.0 - fv * abs(thr), 0.0)
    for i in range(6):
        f = fwd
        d = ARDUSUB_FV_DIRECTION[i]
        if f != 0.0 and d != 0.0 and (f < 0.0) == (d < 0.0):
            f = min(max(f, -lim), lim)
        o = (yaw * ARDUSUB_FACTORS[i, 0] + thr * ARDUSUB_FACTORS[i, 1] + f * ARDUSUB_FACTORS[i, 2]
             + lat * ARDUSUB_FACTORS[i, 3])
        out[i] = RC_NEUTRAL_US + RC_HALF_RANGE_US * min(max(o, -1.0), 1.0)


@njit(inline="always", **_JIT)
def _rk4_one(X, i, tau, vc, p, dt, x, k1, k2, k3, k4, xs):
    """One classical RK4 step of vehicle i (column of X (12, B)) in place, tau and vc held."""
    for j in range(12):
        x[j] = X[j, i]
    _f(x, tau, vc, p, k1)
    h = 0.5 * dt
    for j in range(12):
        xs[j] = x[j] + h * k1[j]
    _f(xs, tau, vc, p, k2)
    for j in range(12):
        xs[j] = x[j] + h * k2[j]
    _f(xs, tau, vc, p, k3)
    for j in range(12):
        xs[j] = x[j] + dt * k3[j]
    _f(xs, tau, vc, p, k4)
    w = dt / 6.0
    for j in range(12):
        X[j, i] = x[j] + w * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@njit(**_JIT)
def _deriv_soa(X, PWM, VC, p, out):
    """out[:, i] = f(X[:, i], PWM[:, i], VC[:, i]) for every vehicle (X (12, B), PWM (6, B), VC (3, B))."""
    x = np.empty(12)
    k = np.empty(12)
    tau = np.empty(6)
    pw = np.empty(6)
    vc = np.empty(3)
    for i in range(X.shape[1]):
        for j in range(12):
            x[j] = X[j, i]
        for j in range(6):
            pw[j] = PWM[j, i]
        for j in range(3):
            vc[j] = VC[j, i]
        _tau(pw, p, tau)
        _f(x, tau, vc, p, k)
        for j in range(12):
            out[j, i] = k[j]


@njit(**_JIT)
def _step_pwm_soa(X, PWM, VC, p, dt):
    """One RK4 step of every vehicle in place with thruster PWMs PWM (6, B) held over the step."""
    x, k1, k2, k3, k4, xs = np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12)
    tau, pw, vc = np.empty(6), np.empty(6), np.empty(3)
    for i in range(X.shape[1]):
        for j in range(6):
            pw[j] = PWM[j, i]
        for j in range(3):
            vc[j] = VC[j, i]
        _tau(pw, p, tau)
        _rk4_one(X, i, tau, vc, p, dt, x, k1, k2, k3, k4, xs)


@njit(**_JIT)
def _step_rc_soa(X, RC, VC, PWM, p, dt, fv):
    """ArduSub mixing of RC (4, B) = (ch3, ch4, ch5, ch6) [us] into PWM (6, B), then one RK4 step."""
    x, k1, k2, k3, k4, xs = np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12)
    tau, pw, vc = np.empty(6), np.empty(6), np.empty(3)
    for i in range(X.shape[1]):
        _mix(RC[0, i], RC[1, i], RC[2, i], RC[3, i], fv, pw)
        for j in range(6):
            PWM[j, i] = pw[j]
        for j in range(3):
            vc[j] = VC[j, i]
        _tau(pw, p, tau)
        _rk4_one(X, i, tau, vc, p, dt, x, k1, k2, k3, k4, xs)


@njit(**_JIT)
def _mix_many(RC, fv, out):
    pw = np.empty(6)
    for i in range(RC.shape[1]):
        _mix(RC[0, i], RC[1, i], RC[2, i], RC[3, i], fv, pw)
        for j in range(6):
            out[j, i] = pw[j]


# ------------------------------------------------------------------------------- public API
def _params_array(params: AuvParams | NDArray) -> NDArray:
    return params.as_array() if isinstance(params, AuvParams) else np.asarray(params, dtype=float)


def auv_dynamics(t: float, x: ArrayLike, u: ArrayLike, params: AuvParams | NDArray) -> NDArray:
    """Public f(t, x, u, params) -> x' for one state (12,) or a batch (B, 12).

    u (9,) or (B, 9): six thruster PWMs [us] (T200 curve, allocation matrix) and the current
    (north, east, down) [m/s]. See the module docstring for the equations.
    """
    p = _params_array(params)
    xa = np.asarray(x, dtype=float)
    ua = np.asarray(u, dtype=float)
    single = xa.ndim == 1
    x2 = np.atleast_2d(xa)
    if x2.shape[-1] != NX or ua.shape[-1] != NU:
        raise ConfigError(f"auv_dynamics needs x (..., {NX}) and u (..., {NU}), got {xa.shape} and {ua.shape}")
    X = np.ascontiguousarray(x2.T)
    U = np.ascontiguousarray(np.broadcast_to(np.atleast_2d(ua), (x2.shape[0], NU)).T)
    out = np.empty_like(X)
    _deriv_soa(X, np.ascontiguousarray(U[:6]), np.ascontiguousarray(U[6:]), p, out)
    return out[:, 0] if single else out.T.copy()


def thruster_forces(pwm_us: ArrayLike, params: AuvParams | None = None) -> NDArray:
    """T200 thrust [N] of each thruster for PWMs [us], shape (..., 6) -> (..., 6)."""
    return (params or AuvParams.bluerov2()).t200.thrust(pwm_us)


def generalized_forces(pwm_us: ArrayLike, params: AuvParams | None = None) -> NDArray:
    """tau = B f(pwm) [N, N m] in the body frame FRD, (..., 6) PWMs -> (..., 6)."""
    params = params or AuvParams.bluerov2()
    return thruster_forces(pwm_us, params) @ params.allocation_matrix.T


def ardusub_mix(ch3_us: ArrayLike, ch4_us: ArrayLike, ch5_us: ArrayLike, ch6_us: ArrayLike = RC_NEUTRAL_US,
                fv_coupling: float = 1.0) -> NDArray:
    """ArduSub MANUAL-mode mixing of RC channels [us] into six thruster PWMs [us], (..., 6).

    ch3 throttle (> 1500 ascends), ch4 yaw (> 1500 turns to starboard), ch5 forward, ch6
    lateral (> 1500 to starboard); fv_coupling is ArduSub's MOT_FV_CPLNG_K (default 1.0).
    Numbering and factors of SUB_FRAME_VECTORED (ArduPilot libraries/AP_Motors/AP_Motors6DOF.cpp).
    """
    chans = np.broadcast_arrays(*(np.asarray(c, dtype=float) for c in (ch3_us, ch4_us, ch5_us, ch6_us)))
    shape = chans[0].shape
    RC = np.ascontiguousarray(np.stack([c.reshape(-1) for c in chans]))
    out = np.empty((6, RC.shape[1]))
    _mix_many(RC, float(fv_coupling), out)
    return out.T.reshape(shape + (6,))


def hover_ch3_us(params: AuvParams) -> float:
    """The ch3 PWM [us] at which the two vertical thrusters cancel the net buoyancy (B - W) when level.

    T5 and T6 push along +z (down) for PWM > 1500 and ArduSub gives them the throttle factor -1,
    so ch3 = 1500 - (pwm(F) - 1500) with F = (B - W) / 2 per thruster.
    """
    pwm = params.t200.pwm_for_thrust(0.5 * params.net_buoyancy_n)
    return RC_NEUTRAL_US - (pwm - RC_NEUTRAL_US)


def kinetic_energy(x: ArrayLike, params: AuvParams) -> NDArray | float:
    """T = 1/2 nu_r^T M nu_r [J] (the storage function of the zero-input decay test)."""
    nu = np.asarray(x, dtype=float)[..., 6:12]
    e = 0.5 * np.sum(nu * nu * np.diag(params.mass_matrix), axis=-1)
    return float(e) if np.ndim(e) == 0 else e


class Auv:
    """Stateful AUV simulator: one vehicle or a batch, fixed step dt, driven through ArduSub RC.

    ``step_rc(ch3, ch4, ch5, ch6)`` mixes the channels as ArduSub MANUAL mode does, applies the
    T200 curve and the allocation, and takes one fused RK4 step; ``step_pwm(pwm6)`` bypasses
    the mixing. The current is constant (`Current`, NED).
    """

    def __init__(self, params: AuvParams | None = None, dt: float = 0.05, batch: int | None = None,
                 current: Current | None = None, fv_coupling: float = 1.0) -> None:
        self.params = params or AuvParams.bluerov2()
        if not (math.isfinite(dt) and dt > 0):
            raise ConfigError(f"dt must be > 0, got {dt}")
        if not (math.isfinite(fv_coupling) and 0 <= fv_coupling <= 1.5):
            raise ConfigError(f"fv_coupling (ArduSub MOT_FV_CPLNG_K) must be in [0, 1.5], got {fv_coupling}")
        self.dt = float(dt)
        self.fv_coupling = float(fv_coupling)
        self.single = batch is None
        self.batch = 1 if batch is None else int(batch)
        if self.batch < 1:
            raise ConfigError(f"batch must be >= 1, got {batch}")
        self._p = self.params.as_array()
        self._X = np.zeros((NX, self.batch))
        self.x = self._X.T  # (B, 12) view
        self._RC = np.full((4, self.batch), RC_NEUTRAL_US)
        self._PWM = np.full((6, self.batch), RC_NEUTRAL_US)
        self._VC = np.zeros((3, self.batch))
        self.t = 0.0
        self.set_current(current or Current())

    def set_current(self, current: Current) -> None:
        self.current = current
        self._VC[:] = np.asarray(current.ned, dtype=float)[:, None]

    def reset(self, north: ArrayLike = 0.0, east: ArrayLike = 0.0, down: ArrayLike = 0.0,
              phi: ArrayLike = 0.0, theta: ArrayLike = 0.0, psi: ArrayLike = 0.0,
              nu_r: ArrayLike | None = None) -> None:
        """Start at a pose (NED [m], zyx Euler [rad]) with velocities nu_r (default at rest in the water)."""
        self.t = 0.0
        self.x[:] = 0.0
        self.x[:, IX_N], self.x[:, IX_E], self.x[:, IX_D] = north, east, down
        self.x[:, IX_PHI], self.x[:, IX_THETA], self.x[:, IX_PSI] = phi, theta, psi
        if nu_r is not None:
            self.x[:, IX_U:] = nu_r
        self._RC[:] = RC_NEUTRAL_US
        self._PWM[:] = RC_NEUTRAL_US

    def step_rc(self, ch3_us: ArrayLike, ch4_us: ArrayLike, ch5_us: ArrayLike,
                ch6_us: ArrayLike = RC_NEUTRAL_US) -> NDArray:
        """Advance one dt with RC channel PWMs [us] (scalars or (B,)); returns the state."""
        self._RC[0], self._RC[1], self._RC[2], self._RC[3] = ch3_us, ch4_us, ch5_us, ch6_us
        _step_rc_soa(self._X, self._RC, self._VC, self._PWM, self._p, self.dt, self.fv_coupling)
        self.t += self.dt
        return self.state

    def step_command(self, cmd) -> NDArray:
        """Advance one dt with a `messages.RcCommand` (channel PWMs [us])."""
        return self.step_rc(cmd.ch3_pwm_us, cmd.ch4_pwm_us, cmd.ch5_pwm_us, cmd.ch6_pwm_us)

    def step_pwm(self, pwm_us: ArrayLike) -> NDArray:
        """Advance one dt with six thruster PWMs [us], (6,) or (B, 6)."""
        self._PWM[:] = np.broadcast_to(np.asarray(pwm_us, dtype=float), (self.batch, 6)).T
        _step_pwm_soa(self._X, self._PWM, self._VC, self._p, self.dt)
        self.t += self.dt
        return self.state

    @property
    def state(self) -> NDArray:
        return self.x[0] if self.single else self.x

    @property
    def thruster_pwm(self) -> NDArray:
        """Thruster PWMs [us] of the last step, (6,) or (B, 6)."""
        out = self._PWM.T
        return out[0].copy() if self.single else out.copy()

    @property
    def velocity_ned(self) -> NDArray:
        """Velocity over ground (north, east, down) [m/s] = R(Theta) nu_r,1 + V_c, (3,) or (B, 3)."""
        out = np.empty((3, self.batch))
        _velocity_soa(self._X, self._VC, out)
        return out[:, 0] if self.single else out.T.copy()


@njit(**_JIT)
def _velocity_soa(X, VC, out):
    """out[:, i] = R(phi, theta, psi) (u, v, w) + V_c for every vehicle (Fossen 2011 Eq 2.18)."""
    for i in range(X.shape[1]):
        cf, sf = math.cos(X[3, i]), math.sin(X[3, i])
        ct, st = math.cos(X[4, i]), math.sin(X[4, i])
        cp, sp = math.cos(X[5, i]), math.sin(X[5, i])
        u, v, w = X[6, i], X[7, i], X[8, i]
        out[0, i] = cp * ct * u + (-sp * cf + cp * st * sf) * v + (sp * sf + cp * cf * st) * w + VC[0, i]
        out[1, i] = sp * ct * u + (cp * cf + sf * st * sp) * v + (-cp * sf + st * sp * cf) * w + VC[1, i]
        out[2, i] = -st * u + ct * sf * v + ct * cf * w + VC[2, i]
