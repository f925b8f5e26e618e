"""The paper's USV: 3-DOF hull (Eq 1, Tables 3-4) driven by the twin AJ245 waterjets.

Hull (Fossen 2011, Eq 6.x; paper Eqs 1-8 with C = 0 and surge/yaw only), in the physically
consistent sign reading of Table 4 (PAPER_NOTES.md, "Table 4 signs"; Fossen's sign: every
hydrodynamic derivative <= 0):

    (m - X_udot) u_r' = tau_u + X_wind + X_u u_r + X_|u|u |u_r| u_r
    (I_z - N_rdot) r' = tau_r + N_wind + N_r r   + N_|r|r |r| r
    north' = cos(psi) u_r - sin(psi) v_r + V_c,N
    east'  = sin(psi) u_r + cos(psi) v_r + V_c,E
    psi'   = r

with u_r, v_r the velocities relative to the water (the paper has no sway dynamics: v_r = 0,
so the hull drifts with the current). Thrust is computed from the speed through the water.

State vector x (nx = 12): north, east, psi [m, m, rad], u_r, v_r, r [m/s, m/s, rad/s],
rpm filter states (port x1, x2, stbd x1, x2), nozzle positions (port, stbd).
Input vector (nu = 10): rpm commands (port, stbd) [rpm] after Table 2, nozzle commands
(port, stbd) after Table 2 and the 0.25 s dead time, current (north, east) [m/s], wind air
velocity (north, east) [m/s], reversing-bucket net thrust fractions (port, stbd) after the same
dead time (1 = bucket up, the paper's case; `WaterjetParams.with_bucket`). The bucket scales the
jet's surge thrust only: tau_u = k_p T_p + k_s T_s, tau_r unchanged (Eq 13 otherwise).

`usv_dynamics(t, x, u, params)` is the public f(t, x, u, p) on one state or a batch; `Usv` is
the stateful simulator (lookups, exact dead time, fused numba RK4 for speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError
from .environment import Current, WindageParams, Wind
from .waterjet import NOZZLE_ANGLE_PER_P, NOZZLE_SIGN, WaterjetParams, jet_forces, thrust_force

NX = 12
NU = 10
IX_N, IX_E, IX_PSI, IX_U, IX_V, IX_R = 0, 1, 2, 3, 4, 5
IX_RPM_P, IX_RPM_S = 6, 8
IX_NOZ_P, IX_NOZ_S = 10, 11
STATE_NAMES = ("north", "east", "psi", "u", "v", "r", "rpm_p_x1", "rpm_p_x2", "rpm_s_x1",
               "rpm_s_x2", "p_nozzle_port", "p_nozzle_stbd")


@dataclass(frozen=True)
class UsvParams:
    """USV hull parameters (paper Tables 3-4) in Fossen's sign convention (derivatives <= 0).

    Table 4 prints X_|u|u, N_r, N_|r|r positive; read with Eqs 7-8 that gives negative damping
    (a boat that accelerates by itself), so the consistent reading negates them (PAPER_NOTES).
    I_z is not an input: it is derived from Eqs 3-5 with the Table 3 geometry.
    """

    m: float = 3500.0
    m_pt: float = 1100.0
    m_hull: float = 2400.0
    l_usv: float = 8.0
    l_pivot: float = 2.40
    l_pt: float = 2.16
    kappa: float = 0.70
    c_g: float = 0.30
    i_cor: float = 0.6
    x_g: float = 0.0425
    X_u: float = -10.586
    X_udot: float = -3277.0
    X_uu: float = -315.45
    N_r: float = -3907.9
    N_rdot: float = -36.555
    N_rr: float = -3459.6
    waterjet: WaterjetParams = field(default_factory=WaterjetParams.paper)
    windage: WindageParams = field(default_factory=WindageParams)

    def __post_init__(self) -> None:
        for k in ("m", "m_pt", "m_hull", "l_usv", "l_pivot", "l_pt", "kappa", "i_cor"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"usv.{k} must be > 0, got {v}")
        if not 0 < self.c_g < 1:
            raise ConfigError(f"usv.c_g must be in (0, 1), got {self.c_g}")
        if self.l_pivot >= self.l_usv:
            raise ConfigError(f"usv.l_pivot ({self.l_pivot}) must be < usv.l_usv ({self.l_usv})")
        for k in ("X_u", "X_udot", "X_uu", "N_r", "N_rdot", "N_rr"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v <= 0):
                raise ConfigError(
                    f"usv.{k} must be <= 0 in Fossen's sign convention (a dissipative, physical hull), got {v}")

    @classmethod
    def paper(cls) -> "UsvParams":
        """The paper's USV (Tables 3-4, consistent sign reading) with the AJ245 waterjets."""
        return cls()

    # Eqs 3-5 -------------------------------------------------------------------------------
    @property
    def I_z_rear(self) -> float:
        """Eq 3: m_pt l_pt^2 + (m_hull c_g / 3) l_pivot^2 [kg m^2]."""
        return self.m_pt * self.l_pt**2 + (self.m_hull * self.c_g / 3.0) * self.l_pivot**2

    @property
    def I_z_front(self) -> float:
        """Eq 4: (m_hull / 3) (1 - c_g) kappa (l_USV - l_pivot)^2 [kg m^2]."""
        return self.m_hull / 3.0 * (1.0 - self.c_g) * self.kappa * (self.l_usv - self.l_pivot) ** 2

    @property
    def I_z(self) -> float:
        """Eq 5: (I_z,rear + I_z,front) I_cor [kg m^2] (11284.608 for the paper)."""
        return (self.I_z_rear + self.I_z_front) * self.i_cor

    @property
    def mass_surge(self) -> float:
        """M_11 = m - X_udot [kg]."""
        return self.m - self.X_udot

    @property
    def inertia_yaw(self) -> float:
        """M_33 = I_z - N_rdot [kg m^2]."""
        return self.I_z - self.N_rdot

    def surge_damping(self, u: ArrayLike) -> NDArray:
        """Dissipative surge force d_u(u) = -(X_u + X_|u|u |u|) u [N] (>= 0 for u >= 0)."""
        u = np.asarray(u, dtype=float)
        return -(self.X_u + self.X_uu * np.abs(u)) * u

    def yaw_damping(self, r: ArrayLike) -> NDArray:
        """Dissipative yaw moment d_r(r) = -(N_r + N_|r|r |r|) r [N m]."""
        r = np.asarray(r, dtype=float)
        return -(self.N_r + self.N_rr * np.abs(r)) * r

    def as_array(self) -> NDArray:
        """Packed parameters for the numba kernels (layout in `_f`): hull (8), windage (2), waterjet (13)."""
        hull = [1.0 / self.mass_surge, 1.0 / self.inertia_yaw, self.X_u, self.X_uu, self.N_r, self.N_rr,
                self.l_pivot, 0.0]
        return np.concatenate([np.array(hull + [self.windage.kx, self.windage.kn]),
                               self.waterjet.as_array()])

    def with_(self, **changes) -> "UsvParams":
        return replace(self, **changes)


# ------------------------------------------------------------------------------- kernels
# The kernels work on a structure-of-arrays layout X (12, B), U (8, B) and on scalars, so the
# same scalar model `_f` serves the public f(t, x, u, p), the fused RK4 and any batch size.
# Elementary functions of bounded arguments are evaluated by series that are exact to double
# precision on their domain (tested against libm): they are what makes 10 000 boats step at
# more than 5 million boat-steps per second on one core.
_JIT = dict(cache=True, fastmath=True, error_model="numpy")
P_NOZZLE_END_STOP = 10000.0


@njit(inline="always", **_JIT)
def _sin_small(a):
    """sin(a) for |a| <= 0.45 (the nozzle angle) by its Taylor series to a^13 (error < 4e-19)."""
    a2 = a * a
    return a * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0 * (1.0 - a2 / 72.0 * (
        1.0 - a2 / 110.0 * (1.0 - a2 / 156.0))))))


@njit(inline="always", **_JIT)
def _sincos_tiny(d):
    """(cos d, sin d) for |d| < 0.02 (a heading increment in one RK4 stage), Taylor series to d^7
    (errors < 1e-18)."""
    d2 = d * d
    return (1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0)),
            d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0))))


@njit(inline="always", **_JIT)
def _exp_neg(x):
    """exp(x) for -2 <= x <= 0: (Taylor series of exp(x/16) to degree 10)^16 (relative error < 2e-15)."""
    y = x * 0.0625
    e = 1.0 + y * (1.0 + y / 2.0 * (1.0 + y / 3.0 * (1.0 + y / 4.0 * (1.0 + y / 5.0 * (1.0 + y / 6.0 * (
        1.0 + y / 7.0 * (1.0 + y / 8.0 * (1.0 + y / 9.0 * (1.0 + y / 10.0)))))))))
    e = e * e
    e = e * e
    e = e * e
    return e * e


@njit(inline="always", **_JIT)
def _rotate(c, s, d):
    """(cos, sin) of psi + d from those of psi; series for the small RK4 stage increments."""
    if abs(d) < 0.02:
        cd, sd = _sincos_tiny(d)
    else:
        cd, sd = math.cos(d), math.sin(d)
    return c * cd - s * sd, s * cd + c * sd


@njit(inline="always", **_JIT)
def _f(x0, x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11, u0, u1, u2, u3, u4, u5, u6, u7, u8, u9, p, c, s):
    """The model x' = f(x, u) for one boat (layouts in the module docstring), c, s = cos, sin psi.

    p = UsvParams.as_array(): 1/(m - X_udot), 1/(I_z - N_rdot), X_u, X_|u|u, N_r, N_|r|r,
    l_pivot, -, k_x, k_n (wind), a1, a0, C0, C1, D (Eq 10), 1/tau, gain (Eq 12), F0, F1,
    1/n_ref^2 (Table 1 + Eq 9), a, b (Eq 11), alpha per P.
    """
    inv_m, inv_i, X_u, X_uu, N_r, N_rr, l_pivot = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    kx, kn = p[8], p[9]
    a1, a0, c0, c1, d0 = p[10], p[11], p[12], p[13], p[14]
    inv_tau, gain, f0, f1, inv_nref2, eff_a, eff_b, ang = p[15], p[16], p[17], p[18], p[19], p[20], p[21], p[22]
    # Eq 10 outputs (rpm), never negative; Table 1 + Eq 9 thrust per jet at speed through water.
    n_p = max(c0 * x6 + c1 * x7 + d0 * u0, 0.0)
    n_s = max(c0 * x8 + c1 * x9 + d0 * u1, 0.0)
    fb = max(f0 - f1 * x3, 0.0) * inv_nref2
    # Eq 11 (|P|) and the nozzle angle, with the nozzle's mechanical end stops at +-10000.
    pp = min(max(x10, -P_NOZZLE_END_STOP), P_NOZZLE_END_STOP)
    ps = min(max(x11, -P_NOZZLE_END_STOP), P_NOZZLE_END_STOP)
    ep = eff_a * _exp_neg(eff_b * abs(pp))
    sp = _sin_small(ang * pp)
    if ps == pp:
        es, ss = ep, sp
    else:
        es = eff_a * _exp_neg(eff_b * abs(ps))
        ss = _sin_small(ang * ps)
    tp = fb * n_p * n_p * ep
    ts = fb * n_s * n_s * es
    tau_u = u8 * tp + u9 * ts  # Eq 13, times the bucket's net thrust fractions
    tau_r = l_pivot * (sp * tp + ss * ts)
    # Wind (Fossen 2021 Sec 10.1.1) from the true wind in the body frame. The hull's own air
    # drag is already inside the field-identified Table 4 damping, so the boat's velocity is
    # not added (it would be counted twice). With gamma = -atan2(v_rw, u_rw):
    # V^2 cos(gamma) = V u_rw and V^2 sin(2 gamma) = -2 u_rw v_rw.
    u_rw = -(c * u6 + s * u7)
    v_rw = s * u6 - c * u7
    x_wind = -kx * math.sqrt(u_rw * u_rw + v_rw * v_rw) * u_rw
    n_wind = -2.0 * kn * u_rw * v_rw
    return (c * x3 - s * x4 + u4,
            s * x3 + c * x4 + u5,
            x5,
            (tau_u + x_wind + X_u * x3 + X_uu * abs(x3) * x3) * inv_m,
            0.0,
            (tau_r + n_wind + N_r * x5 + N_rr * abs(x5) * x5) * inv_i,
            x7, -a0 * x6 - a1 * x7 + u0,
            x9, -a0 * x8 - a1 * x9 + u1,
            (gain * u2 - x10) * inv_tau,
            (gain * u3 - x11) * inv_tau)


@njit(**_JIT)
def _deriv_soa(X, U, p, out):
    """out[:, i] = f(X[:, i], U[:, i]) for every boat i (X (12, B), U (10, B))."""
    for i in range(X.shape[1]):
        psi = X[2, i]
        k = _f(X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i], X[6, i], X[7, i], X[8, i],
               X[9, i], X[10, i], X[11, i], U[0, i], U[1, i], U[2, i], U[3, i], U[4, i], U[5, i],
               U[6, i], U[7, i], U[8, i], U[9, i], p, math.cos(psi), math.sin(psi))
        for j in range(12):
            out[j, i] = k[j]


@njit(inline="always", **_JIT)
def _rk4_one(X, U, p, dt, i):
    """One classical RK4 step of boat i in place (the fused fast path of integrate.rk4_step)."""
    h = 0.5 * dt
    x0, x1, x2, x3, x4, x5 = X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i]
    x6, x7, x8, x9, x10, x11 = X[6, i], X[7, i], X[8, i], X[9, i], X[10, i], X[11, i]
    u0, u1, u2, u3, u4, u5, u6, u7 = U[0, i], U[1, i], U[2, i], U[3, i], U[4, i], U[5, i], U[6, i], U[7, i]
    u8, u9 = U[8, i], U[9, i]
    c, s = math.cos(x2), math.sin(x2)
    a = _f(x0, x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11, u0, u1, u2, u3, u4, u5, u6, u7, u8, u9, p, c, s)
    cb, sb = _rotate(c, s, h * a[2])
    b = _f(x0 + h * a[0], x1 + h * a[1], x2 + h * a[2], x3 + h * a[3], x4 + h * a[4], x5 + h * a[5],
           x6 + h * a[6], x7 + h * a[7], x8 + h * a[8], x9 + h * a[9], x10 + h * a[10], x11 + h * a[11],
           u0, u1, u2, u3, u4, u5, u6, u7, u8, u9, p, cb, sb)
    cc, sc = _rotate(c, s, h * b[2])
    e = _f(x0 + h * b[0], x1 + h * b[1], x2 + h * b[2], x3 + h * b[3], x4 + h * b[4], x5 + h * b[5],
           x6 + h * b[6], x7 + h * b[7], x8 + h * b[8], x9 + h * b[9], x10 + h * b[10], x11 + h * b[11],
           u0, u1, u2, u3, u4, u5, u6, u7, u8, u9, p, cc, sc)
    cd, sd = _rotate(c, s, dt * e[2])
    f = _f(x0 + dt * e[0], x1 + dt * e[1], x2 + dt * e[2], x3 + dt * e[3], x4 + dt * e[4],
           x5 + dt * e[5], x6 + dt * e[6], x7 + dt * e[7], x8 + dt * e[8], x9 + dt * e[9],
           x10 + dt * e[10], x11 + dt * e[11], u0, u1, u2, u3, u4, u5, u6, u7, u8, u9, p, cd, sd)
    w = dt / 6.0
    X[0, i] = x0 + w * (a[0] + 2.0 * b[0] + 2.0 * e[0] + f[0])
    X[1, i] = x1 + w * (a[1] + 2.0 * b[1] + 2.0 * e[1] + f[1])
    X[2, i] = x2 + w * (a[2] + 2.0 * b[2] + 2.0 * e[2] + f[2])
    X[3, i] = x3 + w * (a[3] + 2.0 * b[3] + 2.0 * e[3] + f[3])
    X[4, i] = x4 + w * (a[4] + 2.0 * b[4] + 2.0 * e[4] + f[4])
    X[5, i] = x5 + w * (a[5] + 2.0 * b[5] + 2.0 * e[5] + f[5])
    X[6, i] = x6 + w * (a[6] + 2.0 * b[6] + 2.0 * e[6] + f[6])
    X[7, i] = x7 + w * (a[7] + 2.0 * b[7] + 2.0 * e[7] + f[7])
    X[8, i] = x8 + w * (a[8] + 2.0 * b[8] + 2.0 * e[8] + f[8])
    X[9, i] = x9 + w * (a[9] + 2.0 * b[9] + 2.0 * e[9] + f[9])
    X[10, i] = x10 + w * (a[10] + 2.0 * b[10] + 2.0 * e[10] + f[10])
    X[11, i] = x11 + w * (a[11] + 2.0 * b[11] + 2.0 * e[11] + f[11])


@njit(**_JIT)
def _rk4_soa(X, U, p, dt):
    """Fused RK4 step of every boat in place; two boats per iteration for instruction-level parallelism."""
    nb = X.shape[1]
    half = nb // 2
    for i in range(half):
        _rk4_one(X, U, p, dt, i)
        _rk4_one(X, U, p, dt, i + half)
    if nb % 2:
        _rk4_one(X, U, p, dt, nb - 1)


@njit(inline="always", **_JIT)
def _interp(x, xp, fp):
    """Piecewise-linear table lookup, clamped at the ends (np.interp for one scalar, short tables)."""
    n = xp.shape[0]
    if x <= xp[0]:
        return fp[0]
    if x >= xp[n - 1]:
        return fp[n - 1]
    k = 1
    while xp[k] < x:
        k += 1
    w = (x - xp[k - 1]) / (xp[k] - xp[k - 1])
    return fp[k - 1] + w * (fp[k] - fp[k - 1])


@njit(**_JIT)
def _step_soa(X, U, buf, bbuf, buf_i, jet_on, joy_u, joy_r, t_ju, t_rpm, t_jr, t_noz, t_bj, t_bk, p, dt):
    """Table 2 lookups, the exact nozzle and bucket dead time (ring buffers `buf`, `bbuf`, (B, D))
    and one RK4 step.

    Returns the next ring-buffer index; t_* are the Table 2 columns and the bucket table.
    """
    nb = X.shape[1]
    d = buf.shape[1]
    bucket = False  # a constant bucket table (the paper's jets: bucket up) needs no lookup or delay line
    for j in range(1, t_bk.shape[0]):
        if t_bk[j] != t_bk[0]:
            bucket = True
    for i in range(nb):
        ju = joy_u[i]
        rpm = _interp(ju, t_ju, t_rpm)
        jr = joy_r[i]
        noz = math.copysign(_interp(abs(jr), t_jr, t_noz), jr)
        U[0, i] = rpm * jet_on[0]
        U[1, i] = rpm * jet_on[1]
        if d == 0:
            U[2, i] = noz
        else:
            U[2, i] = buf[i, buf_i]
            buf[i, buf_i] = noz
        U[3, i] = U[2, i]
        if bucket:
            bk = _interp(ju, t_bj, t_bk)
            if d == 0:
                U[8, i] = bk
            else:
                U[8, i] = bbuf[i, buf_i]
                bbuf[i, buf_i] = bk
            U[9, i] = U[8, i]
    _rk4_soa(X, U, p, dt)
    return 0 if d == 0 else (buf_i + 1) % d


def usv_dynamics(t: float, x: ArrayLike, u: ArrayLike, params: UsvParams | NDArray) -> NDArray:
    """Public f(t, x, u, params) -> x' for one state (12,) or a batch (B, 12); u (10,) or (B, 10).

    A u of 8 columns (no bucket fractions) means the bucket up (the paper's case).
    """
    p = params.as_array() if isinstance(params, UsvParams) else np.asarray(params, dtype=float)
    xa = np.asarray(x, dtype=float)
    ua = np.asarray(u, dtype=float)
    if ua.shape[-1] == NU - 2:
        ua = np.concatenate([ua, np.ones(ua.shape[:-1] + (2,))], axis=-1)
    if ua.shape[-1] != NU or xa.shape[-1] != NX:
        raise ConfigError(f"usv_dynamics needs x (..., {NX}) and u (..., {NU}), got {xa.shape} and {ua.shape}")
    single = xa.ndim == 1
    x2 = np.atleast_2d(xa)
    X = np.ascontiguousarray(x2.T)
    U = np.ascontiguousarray(np.broadcast_to(np.atleast_2d(ua), (x2.shape[0], NU)).T)
    out = np.empty_like(X)
    _deriv_soa(X, U, p, out)
    return out[:, 0] if single else out.T.copy()


def rpm_output(x: NDArray, rpm_cmd: NDArray, params: UsvParams) -> NDArray:
    """Eq 10's output n_rpm = C x + D f for both jets; x (..., 12), rpm_cmd (..., 2) -> (..., 2)."""
    _, _, C, D = params.waterjet.rpm_state_space
    xs = np.stack([x[..., 6:8], x[..., 8:10]], -2)
    return np.maximum(xs @ C + D * rpm_cmd, 0.0)


# ------------------------------------------------------------------------------- simulator
class Usv:
    """Stateful USV simulator: one boat or a batch, fixed step dt, exact nozzle dead time.

    ``step(joy_u, joy_r)`` applies Table 2, the dead time and one fused RK4 step. Port and
    starboard jets follow the common joystick command unless ``fail_jet("port"|"stbd")`` stops one.
    """

    def __init__(self, params: UsvParams | None = None, dt: float = 0.05, batch: int | None = None,
                 current: Current | None = None, wind: Wind | None = None) -> None:
        self.params = params or UsvParams.paper()
        if not (math.isfinite(dt) and dt > 0):
            raise ConfigError(f"dt must be > 0, got {dt}")
        delay = self.params.waterjet.nozzle_delay_s
        steps = delay / dt
        if abs(steps - round(steps)) > 1e-9:
            raise ConfigError(f"dt ({dt} s) must divide the nozzle dead time ({delay} s) exactly")
        self.dt = float(dt)
        self.delay_steps = int(round(steps))
        self.single = batch is None
        self.batch = 1 if batch is None else int(batch)
        self._p = self.params.as_array()
        self._X = np.zeros((NX, self.batch))  # structure of arrays for the kernels
        self._U = np.zeros((NU, self.batch))
        self.x = self._X.T  # (B, 12) view: the state as users index it
        self._u = self._U.T
        self._buf = np.zeros((self.batch, self.delay_steps))
        self._bbuf = np.ones((self.batch, self.delay_steps))
        wj = self.params.waterjet
        self._tabs = tuple(np.asarray(t, dtype=float) for t in (
            wj.joy_u_table, wj.rpm_table, wj.joy_r_table, wj.nozzle_table, wj.bucket_joy_u_table,
            wj.bucket_thrust_table))
        self._ju = np.zeros(self.batch)
        self._jr = np.zeros(self.batch)
        self._buf_i = 0
        self._jet_on = np.ones(2)
        self.t = 0.0
        self.set_environment(current or Current(), wind or Wind())
        self.reset()

    def set_environment(self, current: Current, wind: Wind) -> None:
        self.current, self.wind = current, wind
        self._u[:, 4:6] = current.ned[:2]
        self._u[:, 6:8] = wind.ned

    def reset(self, north: ArrayLike = 0.0, east: ArrayLike = 0.0, psi: ArrayLike = 0.0,
              u: ArrayLike = 0.0, r: ArrayLike = 0.0, joy_u: float = 0.0, joy_r: float = 0.0) -> None:
        """Start at a pose and velocity with the waterjets in steady state for (joy_u, joy_r)."""
        self.t = 0.0
        self.x[:] = 0.0
        self.x[:, IX_N], self.x[:, IX_E], self.x[:, IX_PSI] = north, east, psi
        self.x[:, IX_U], self.x[:, IX_R] = u, r
        wj = self.params.waterjet
        rpm = float(wj.rpm_command(joy_u))
        noz = float(wj.nozzle_command(joy_r))
        a0 = wj.rpm_den[1]
        for i, ix in enumerate((IX_RPM_P, IX_RPM_S)):
            self.x[:, ix] = rpm * self._jet_on[i] / a0  # steady state of Eq 10: x1 = f / a0, x2 = 0
        self.x[:, IX_NOZ_P] = self.x[:, IX_NOZ_S] = nozzle_steady_position(noz)
        self._u[:, 0], self._u[:, 1] = rpm * self._jet_on[0], rpm * self._jet_on[1]  # as if held
        self._u[:, 2] = self._u[:, 3] = noz
        bk = float(wj.bucket_thrust_fraction(joy_u))
        self._u[:, 8] = self._u[:, 9] = bk
        self._buf[:] = noz  # the dead-time line holds the steady command
        self._bbuf[:] = bk
        self._buf_i = 0

    def fail_jet(self, side: str) -> None:
        """Stop one waterjet's engine ("port" or "stbd"): its rpm command becomes 0."""
        if side not in ("port", "stbd"):
            raise ConfigError(f"jet side must be 'port' or 'stbd', got {side!r}")
        self._jet_on[0 if side == "port" else 1] = 0.0

    def step(self, joy_u: ArrayLike, joy_r: ArrayLike) -> NDArray:
        """Advance one dt with joystick commands (scalars or (B,) arrays); returns the state.

        Commands are not range-checked here (hot path): validate at the edge with
        `waterjet.validate_joystick`; the lookups clamp anything past Table 2.
        """
        self._ju[:] = joy_u
        self._jr[:] = joy_r
        self._buf_i = _step_soa(self._X, self._U, self._buf, self._bbuf, self._buf_i, self._jet_on,
                                  self._ju, self._jr, *self._tabs, self._p, self.dt)
        self.t += self.dt
        return self.state

    @property
    def state(self) -> NDArray:
        return self.x[0] if self.single else self.x

    @property
    def rpm(self) -> NDArray:
        """Engine speeds (port, stbd) [rpm], Eq 10 outputs for the inputs of the last step."""
        out = rpm_output(self.x, self._u[:, 0:2], self.params)
        return out[0] if self.single else out

    @property
    def nozzle(self) -> NDArray:
        """Nozzle positions (port, stbd), -10000..10000 (Eq 12 outputs)."""
        out = self.x[:, IX_NOZ_P:IX_NOZ_S + 1]
        return out[0].copy() if self.single else out.copy()


def nozzle_steady_position(nozzle_cmd: float) -> float:
    """Steady-state nozzle position for a Table 2 nozzle command (Eq 12's DC gain, NOZZLE_SIGN)."""
    return NOZZLE_SIGN * nozzle_cmd


# ------------------------------------------------------------------------------- steady states
def steady_surge(params: UsvParams, joy_u: float, joy_r: float = 0.0) -> float:
    """Steady surge speed through water [m/s] for a joystick setting: sum F eta = d_u(u).

    For a turning boat surge and yaw decouple in this model (no Coriolis), so this holds in a
    steady turn too.
    """
    from scipy.optimize import brentq

    wj = params.waterjet
    n = float(wj.rpm_command(joy_u))
    p = float(nozzle_steady_position(wj.nozzle_command(joy_r)))
    eta = wj.eff_a * math.exp(wj.eff_b * abs(p)) * float(wj.bucket_thrust_fraction(joy_u))

    def g(u: float) -> float:
        f = thrust_force(n, u, wj.thrust_f0_n, wj.thrust_f1_ns_per_m, wj.thrust_n_ref_rpm)
        return 2.0 * f * eta - float(params.surge_damping(u))

    if eta == 0.0:
        return 0.0
    return brentq(g, 0.0, 20.0, xtol=1e-12) if eta > 0 else brentq(g, -20.0, 0.0, xtol=1e-12)


def steady_yaw_rate(params: UsvParams, joy_u: float, joy_r: float) -> float:
    """Steady yaw rate [rad/s] for a joystick setting: tau_r(u_ss) = d_r(r)."""
    from scipy.optimize import brentq

    wj = params.waterjet
    u = steady_surge(params, joy_u, joy_r)
    n = float(wj.rpm_command(joy_u))
    p = float(nozzle_steady_position(wj.nozzle_command(joy_r)))
    f = float(thrust_force(n, u, wj.thrust_f0_n, wj.thrust_f1_ns_per_m, wj.thrust_n_ref_rpm))
    _, tau_r = jet_forces(f, f, p, p, wj.eff_a, wj.eff_b, NOZZLE_ANGLE_PER_P, params.l_pivot)
    if tau_r == 0:
        return 0.0
    sgn = math.copysign(1.0, tau_r)
    return sgn * brentq(lambda r: float(params.yaw_damping(r)) - abs(tau_r), 0.0, 10.0, xtol=1e-12)
