"""Transfer-function identification with a dead time, by output error (paper Section 2.2, Eqs 10, 12).

The paper identified the waterjet's rpm dynamics (Eq 10, biproper second order) and the nozzle
dynamics (Eq 12, first order with a 0.25 s dead time) with MATLAB's System Identification
Toolbox from field data (Fig 3). This module does the same without MATLAB:

    y(s) = (b_nb s^nb + ... + b_0) / (s^na + a_{na-1} s^{na-1} + ... + a_0) exp(-delta s) u(s) [+ c]

with nb <= na chosen by the user (nb = na is the biproper case of Eq 10) and the input held
between samples (zero-order hold, as a digital joystick command is).

Method
------
- **Exact discretisation.** The continuous model is discretised exactly for a ZOH input,
  including a *fractional* dead time delta = (d + f) dt, 0 <= f < 1 (Astrom & Wittenmark,
  Computer-Controlled Systems, 3rd ed. 1997, Sec 2.3 "Sampling of systems with time delay"):
  x[k+1] = Phi x[k] + Gamma0 u[k-d] + Gamma1 u[k-d-1] with Phi = e^{A dt},
  Gamma0 = int_0^{(1-f)dt} e^{As} ds B, Gamma1 = e^{A(1-f)dt} int_0^{f dt} e^{As} ds B; the
  matrices come from one matrix exponential of [[A, B], [0, 0]] (Van Loan 1978). No Pade
  approximation; simulation is a compiled (numba) loop.
- **Sampling convention** of the output (matters only for a biproper model without delay):
  the log's row k holds the output measured just *before* the input of row k acts (the left
  limit, as `seatandem simulate usv` writes n_rpm and a device sampled at the command instant
  reads it), so y[k] = C x[k] + D u[k-1-d]. `before=False` takes y[k] = C x[k] + D u[k-d].
- **Output error** (Ljung, System Identification: Theory for the User, 2nd ed. 1999, Sec 4.2):
  the simulated output (not a one-step predictor) is fitted to the measured output, which is
  consistent for white measurement noise.
- **Separable least squares** (Golub & Pereyra 1973, "variable projection"): for a fixed
  denominator and delay the output is linear in the numerator (and the offset), so those are
  solved exactly by linear least squares while `scipy.optimize.least_squares` searches the
  denominator; then all parameters are refined jointly for the covariance.
- **Delay**: a grid search over whole samples 0..max_delay, then a continuous refinement inside
  +-1 sample (the fractional-delay discretisation makes the cost continuous in delta).
- **Fit** (MATLAB's `compare` / Ljung's NRMSE fit): 100 (1 - ||y - yhat|| / ||y - mean(y)||) %.
- **95 % confidence intervals** from the Jacobian J of the residuals at the optimum:
  cov = s^2 (J^T J)^-1, s^2 = SSR / (N - p) (Ljung 1999, Sec 9.3), half-width 1.96 sigma.
  The residual is only piecewise smooth in the delay (kinks at whole samples when the input
  switches on the sample grid), so the delay's interval is a central-difference approximation.

Input: the paper's transfer functions act on the Table 2 lookup of the joystick, f(Joy_u)
(rpm command) and f(Joy_r) (nozzle command), not on the raw joystick: `estimation.logs`
applies that map by default (`input_map="table2"`), and `"none"` identifies from the raw column.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm
from scipy.optimize import least_squares

from ..errors import EstimationError, InputError

Z95 = 1.959963984540054  # two-sided 95 % normal quantile
Q_CLIP = 12.0  # |log a_i| <= 12: denominator coefficients in [6e-6, 1.6e5] (no overflow in expm)


def nrmse_fit(y: ArrayLike, yhat: ArrayLike) -> float:
    """NRMSE fit [%] = 100 (1 - ||y - yhat|| / ||y - mean(y)||) (MATLAB `compare`; Ljung 1999).

    100 is a perfect fit, 0 is no better than the mean, negative is worse than the mean.
    """
    y = np.asarray(y, dtype=float)
    yhat = np.asarray(yhat, dtype=float)
    den = float(np.linalg.norm(y - y.mean()))
    if den == 0.0:
        raise EstimationError("the output is constant: the fit (NRMSE) is undefined")
    return 100.0 * (1.0 - float(np.linalg.norm(y - yhat)) / den)


# ------------------------------------------------------------------------------ discretisation
def companion(den_tail: NDArray) -> tuple[NDArray, NDArray]:
    """Controllable canonical (A, B) of 1 / (s^na + a_{na-1} s^{na-1} + ... + a_0).

    `den_tail` = (a_{na-1}, ..., a_0) (the monic denominator without its leading 1). States are
    v, v', ..., v^(na-1) with A(s) v = u, so s^i v = x_{i+1}.
    """
    a = np.asarray(den_tail, dtype=float)
    na = a.size
    A = np.zeros((na, na))
    A[:-1, 1:] = np.eye(na - 1)
    A[-1, :] = -a[::-1]  # x_na' = -a_0 x_1 - a_1 x_2 - ... + u
    B = np.zeros(na)
    B[-1] = 1.0
    return A, B


def _phi_gamma(A: NDArray, B: NDArray, h: float) -> tuple[NDArray, NDArray]:
    """(e^{Ah}, int_0^h e^{As} ds B) from one matrix exponential (Van Loan 1978)."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = B
    E = expm(M * h)
    return E[:n, :n], E[:n, n]


def zoh_delay_matrices(A: NDArray, B: NDArray, dt: float, delay: float) -> tuple[NDArray, NDArray, NDArray, int, float]:
    """Exact ZOH discretisation with a dead time: (Phi, Gamma0, Gamma1, d, f), delay = (d + f) dt.

    x[k+1] = Phi x[k] + Gamma0 u[k-d] + Gamma1 u[k-d-1] (Astrom & Wittenmark 1997, Sec 2.3).
    """
    if not (math.isfinite(delay) and delay >= 0):
        raise EstimationError(f"the dead time must be finite and >= 0, got {delay}")
    q = delay / dt
    d = int(math.floor(q + 1e-9))
    f = q - d
    if f < 1e-9:
        f = 0.0
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(-1)
    phi1, g0 = _phi_gamma(A, B, (1.0 - f) * dt)
    if f > 0.0:
        phif, gf = _phi_gamma(A, B, f * dt)
        g1 = phi1 @ gf
        phi = phi1 @ phif
    else:
        g1 = np.zeros_like(g0)
        phi = phi1
    return phi, g0, g1, d, f


@njit(cache=True)
def _sim_states(phi, g0, g1, d, frac_pos, w, x0):
    """States x[k] (N, n) and the delayed input seen by the output sample k (N,).

    `frac_pos` True: the sample sees u(t_k - delay - 0) (the left limit, `SAMPLE_BEFORE`), else
    u(t_k - delay). Inputs before the log starts are held at w[0] (the system starts in steady state).
    """
    n_s = w.shape[0]
    nx = phi.shape[0]
    X = np.empty((n_s, nx))
    ud = np.empty(n_s)
    x = x0.copy()
    xn = np.empty(nx)
    for k in range(n_s):
        i0 = k - d
        i1 = k - d - 1
        w0 = w[i0] if i0 >= 0 else w[0]
        w1 = w[i1] if i1 >= 0 else w[0]
        for j in range(nx):
            X[k, j] = x[j]
        ud[k] = w1 if frac_pos else w0
        for j in range(nx):
            acc = g0[j] * w0 + g1[j] * w1
            for m in range(nx):
                acc += phi[j, m] * x[m]
            xn[j] = acc
        for j in range(nx):
            x[j] = xn[j]
    return X, ud


def simulate_lti(A: NDArray, B: NDArray, C: NDArray, D: float, dt: float, delay: float,
                 u: ArrayLike, x0: NDArray | None = None, before: bool = True) -> NDArray:
    """Output y[k] = C x[k] + D u(t_k - delay [- 0]) of x' = A x + B u(t - delay), u ZOH on the grid dt.

    `before` (default, the log convention): the output sample sees the input just before t_k - delay.
    Starts in steady state for u[0] unless `x0` is given.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(-1)
    w = np.ascontiguousarray(np.asarray(u, dtype=float))
    phi, g0, g1, d, f = zoh_delay_matrices(A, B, dt, delay)
    if x0 is None:
        x0 = -np.linalg.solve(A, B) * w[0]
    X, ud = _sim_states(phi, g0, g1, d, before or f > 0.0, w, np.asarray(x0, dtype=float))
    return X @ np.asarray(C, dtype=float).reshape(-1) + D * ud


def _basis(den_tail: NDArray, nb: int, dt: float, delay: float, w: NDArray, offset: bool,
           before: bool = True) -> NDArray:
    """Columns whose combination with the numerator (b_0..b_nb) and offset is the model output.

    `before`: the output sample k is taken just before the input sample k acts (module docstring).
    """
    A, B = companion(den_tail)
    na = A.shape[0]
    phi, g0, g1, d, f = zoh_delay_matrices(A, B, dt, delay)
    x0 = np.zeros(na)
    x0[0] = w[0] / den_tail[-1]  # steady state: v = u / a_0
    X, ud = _sim_states(phi, g0, g1, d, before or f > 0.0, w, x0)
    cols = [X[:, i] for i in range(min(nb + 1, na))]
    if nb == na:  # s^na v = u - sum_j a_j x_{j+1}
        cols.append(ud - X @ np.asarray(den_tail, dtype=float)[::-1])
    if offset:
        cols.append(np.ones_like(ud))
    return np.column_stack(cols)


# ------------------------------------------------------------------------------ result
@dataclass(frozen=True)
class TfFit:
    """An identified transfer function exp(-delay s) num(s) / den(s) (+ offset).

    num, den: coefficients, highest power first (den monic), as scipy.signal / MATLAB print them.
    `ci95`: half-widths of the 95 % intervals for every entry of `param_names`.
    """

    input_name: str
    output_name: str
    n_poles: int
    n_zeros: int
    num: tuple[float, ...]
    den: tuple[float, ...]
    delay_s: float
    offset: float
    dt_s: float
    fit_pct: float
    param_names: tuple[str, ...]
    params: tuple[float, ...]
    ci95: tuple[float, ...]
    correlation: NDArray = field(repr=False)
    yhat: NDArray = field(repr=False)
    delay_grid_s: NDArray = field(repr=False)
    delay_grid_cost: NDArray = field(repr=False)
    input_map: str = "none"
    before: bool = True

    @property
    def dc_gain(self) -> float:
        """G(0) = b_0 / a_0."""
        return self.num[-1] / self.den[-1]

    @property
    def poles(self) -> NDArray:
        return np.roots(self.den)

    @property
    def zeros(self) -> NDArray:
        return np.roots(self.num) if len(self.num) > 1 else np.zeros(0)

    @property
    def delay_ci95(self) -> float:
        return self.ci95[self.param_names.index("delay_s")]

    def simulate(self, u: ArrayLike, dt: float | None = None) -> NDArray:
        """The model's output for input u (ZOH, steady start), sampled every dt (default: the fit's)."""
        w = np.ascontiguousarray(np.asarray(u, dtype=float))
        Phi = _basis(np.asarray(self.den[1:]), self.n_zeros, dt or self.dt_s, self.delay_s, w, False, self.before)
        return Phi @ np.asarray(self.num[::-1]) + self.offset

    def summary(self) -> dict:
        """JSON-ready description (parameters with 95 % intervals, fit, poles, delay)."""
        return {
            "input": self.input_name, "output": self.output_name, "input_map": self.input_map,
            "n_poles": self.n_poles, "n_zeros": self.n_zeros,
            "num": list(self.num), "den": list(self.den), "delay_s": self.delay_s,
            "delay_ci95_s": [self.delay_s - self.delay_ci95, self.delay_s + self.delay_ci95],
            "offset": self.offset, "dc_gain": self.dc_gain,
            "poles": [complex(p).real if abs(complex(p).imag) < 1e-12 else str(complex(p)) for p in self.poles],
            "fit_pct": self.fit_pct, "dt_s": self.dt_s,
            "params": {n: v for n, v in zip(self.param_names, self.params)},
            "ci95": {n: [v - h, v + h] for n, v, h in zip(self.param_names, self.params, self.ci95)},
            "correlation": {"names": list(self.param_names), "matrix": self.correlation.tolist()},
        }


def covariance_from_jacobian(J: NDArray, resid: NDArray) -> NDArray:
    """cov = s^2 (J^T J)^+ with s^2 = SSR / (N - p) (Ljung 1999, Sec 9.3); pinv for near-singular J."""
    n, p = J.shape
    s2 = float(resid @ resid) / max(n - p, 1)
    return s2 * np.linalg.pinv(J.T @ J)


def correlation_from_cov(cov: NDArray) -> NDArray:
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        c = cov / np.outer(sd, sd)
    c[~np.isfinite(c)] = 0.0
    np.fill_diagonal(c, 1.0)
    return c


# ------------------------------------------------------------------------------ identification
def identify_tf(u: ArrayLike, y: ArrayLike, dt: float, n_poles: int, n_zeros: int | None = None, *,
                max_delay_s: float = 1.0, offset: bool = False, input_name: str = "u",
                output_name: str = "y", input_map: str = "none", fix_delay_s: float | None = None,
                before: bool = True) -> TfFit:
    """Identify exp(-delay s) num(s)/den(s) [+ offset] from a uniformly sampled input/output log.

    u, y: input and output at the sample times (u held between samples, ZOH); dt: sample period.
    n_poles = na >= 1, n_zeros = nb in 0..na (nb = na: biproper, as Eq 10; default na - 1).
    The delay is searched over 0..max_delay_s (grid of whole samples, then refined), or fixed.
    """
    from ._threads import single_thread_blas

    with single_thread_blas():
        return _identify_tf(u, y, dt, n_poles, n_zeros, max_delay_s=max_delay_s, offset=offset,
                            input_name=input_name, output_name=output_name, input_map=input_map,
                            fix_delay_s=fix_delay_s, before=before)


def _identify_tf(u, y, dt, n_poles, n_zeros, *, max_delay_s, offset, input_name, output_name, input_map,
                 fix_delay_s, before) -> TfFit:
    u = np.ascontiguousarray(np.asarray(u, dtype=float))
    y = np.asarray(y, dtype=float)
    na = int(n_poles)
    nb = na - 1 if n_zeros is None else int(n_zeros)
    if na < 1 or na > 6:
        raise EstimationError(f"the number of poles (--order) must be 1..6, got {na}")
    if not 0 <= nb <= na:
        raise EstimationError(f"the number of zeros must be 0..{na} (the order), got {nb}")
    if u.shape != y.shape or u.ndim != 1:
        raise InputError(f"input and output must be 1-D of the same length, got {u.shape} and {y.shape}")
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        raise InputError(f"{input_name}/{output_name} contain NaN or inf")
    if not (math.isfinite(dt) and dt > 0):
        raise InputError(f"the sample period must be > 0, got {dt}")
    p_total = (nb + 1) + na + 1 + int(offset)
    if u.size < max(50, 10 * p_total):
        raise EstimationError(f"too few samples ({u.size}) to identify {p_total} parameters")
    urange = float(np.ptp(u))
    if urange <= 1e-9 * max(1.0, float(np.max(np.abs(u)))):
        raise EstimationError(f"no excitation in {input_name}: it is constant, the transfer function "
                              f"{input_name} -> {output_name} cannot be identified")
    if float(np.ptp(y)) == 0.0:
        raise EstimationError(f"the output {output_name} is constant: nothing to identify")

    def project(den_tail: NDArray, delay: float) -> tuple[NDArray, NDArray, NDArray]:
        Phi = _basis(den_tail, nb, dt, delay, u, offset, before)
        coef = _lstsq(Phi, y)
        return coef, y - Phi @ coef, Phi

    def vp_resid(q: NDArray, delay: float | None) -> NDArray:
        den_tail = np.exp(np.clip(q[:na], -Q_CLIP, Q_CLIP))
        dl = q[na] if delay is None else delay
        r = project(den_tail, dl)[1]
        return r if np.all(np.isfinite(r)) else np.full_like(y, 1e12)

    # Starts: all poles at -p for a few p (coefficients of (s + p)^na), log-parametrised so that
    # every a_i > 0 (necessary for stability; sufficient for na <= 2).
    starts = []
    for pole in (0.3, 1.0, 3.0, 10.0):
        c = np.poly(-pole * np.ones(na))[1:]
        starts.append(np.log(c))

    def fit_at(delay: float, q0s: list[NDArray], nfev: int) -> tuple[float, NDArray]:
        best = (math.inf, q0s[0])
        for q0 in q0s:
            try:
                r = least_squares(vp_resid, q0, args=(delay,), method="lm", max_nfev=nfev, diff_step=1e-7)
            except (ValueError, np.linalg.LinAlgError, FloatingPointError):
                continue
            cost = float(r.fun @ r.fun)
            if cost < best[0]:
                best = (cost, r.x)
        return best

    if fix_delay_s is not None:
        grid = np.array([float(fix_delay_s)])
    else:
        n_d = int(math.floor(max_delay_s / dt + 1e-9))
        grid = np.arange(n_d + 1) * dt
    costs = np.empty(grid.size)
    best_q = []
    for i, dl in enumerate(grid):
        q0s = starts if i == 0 else [best_q[-1]]
        c, q = fit_at(float(dl), q0s, 40 * (na + 1))
        costs[i] = c
        best_q.append(q)
    ib = int(np.argmin(costs))
    # The warm-started sweep can follow a poor local minimum: restart from every start there.
    c, q = fit_at(float(grid[ib]), [best_q[ib]] + starts, 100 * (na + 1))
    if c < costs[ib]:
        costs[ib], best_q[ib] = c, q
    q_best = best_q[ib]
    delay = float(grid[ib])
    if fix_delay_s is None:
        lo = max(0.0, delay - dt)
        hi = delay + dt
        res = least_squares(vp_resid, np.concatenate([q_best, [delay]]), args=(None,),
                            bounds=(np.r_[np.full(na, -Q_CLIP), lo], np.r_[np.full(na, Q_CLIP), hi]),
                            x_scale=np.r_[np.ones(na), dt], diff_step=np.r_[np.full(na, 1e-7), 1e-4])
        if float(res.fun @ res.fun) <= costs[ib]:
            q_best, delay = res.x[:na], float(res.x[na])
    den_tail = np.exp(q_best)
    coef, _, _ = project(den_tail, delay)
    b_low = coef[:nb + 1]  # b_0..b_nb
    c_off = float(coef[nb + 1]) if offset else 0.0

    # Joint refinement of every parameter and the covariance from its Jacobian.
    names = tuple([f"b{i}" for i in range(nb, -1, -1)] + [f"a{i}" for i in range(na - 1, -1, -1)]
                  + ["delay_s"] + (["offset"] if offset else []))

    def full_resid(theta: NDArray) -> NDArray:
        b_hi = theta[:nb + 1]
        a_hi = theta[nb + 1:nb + 1 + na]
        dl = theta[nb + 1 + na]
        Phi = _basis(a_hi, nb, dt, max(dl, 0.0), u, False, before)
        yh = Phi @ b_hi[::-1] + (theta[-1] if offset else 0.0)
        r = y - yh
        return r if np.all(np.isfinite(r)) else np.full_like(y, 1e12)

    theta0 = np.concatenate([b_low[::-1], den_tail, [delay], [c_off] if offset else []])
    steps = np.maximum(1e-6 * np.abs(theta0), 1e-9)
    steps[nb + 1 + na] = 1e-3 * dt
    J = _jacobian(full_resid, theta0, steps)
    r0 = full_resid(theta0)
    cov = covariance_from_jacobian(J, r0)
    ci = Z95 * np.sqrt(np.clip(np.diag(cov), 0.0, None))
    yhat = y - r0
    return TfFit(input_name=input_name, output_name=output_name, n_poles=na, n_zeros=nb,
                 num=tuple(float(v) for v in b_low[::-1]), den=(1.0,) + tuple(float(v) for v in den_tail),
                 delay_s=delay, offset=c_off, dt_s=float(dt), fit_pct=nrmse_fit(y, yhat),
                 param_names=names, params=tuple(float(v) for v in theta0), ci95=tuple(float(v) for v in ci),
                 correlation=correlation_from_cov(cov), yhat=yhat, delay_grid_s=grid,
                 delay_grid_cost=costs, input_map=input_map, before=before)


def _lstsq(Phi: NDArray, y: NDArray) -> NDArray:
    """Linear least squares by column-scaled normal equations (few columns, many rows: fast)."""
    sc = np.sqrt(np.einsum("ij,ij->j", Phi, Phi))
    sc[sc == 0] = 1.0
    P = Phi / sc
    G = P.T @ P
    try:
        c = np.linalg.solve(G, P.T @ y)
    except np.linalg.LinAlgError:
        c = np.linalg.lstsq(P, y, rcond=None)[0]
    return c / sc


def _jacobian(fun, theta: NDArray, steps: NDArray) -> NDArray:
    """Central-difference Jacobian of the residuals with per-parameter steps.

    At a delay that sits on a whole sample the residual has a kink; the central difference then
    averages the two one-sided slopes (module docstring).
    """
    J = np.empty((fun(theta).size, theta.size))
    for i in range(theta.size):
        e = np.zeros_like(theta)
        e[i] = steps[i]
        J[:, i] = (fun(theta + e) - fun(theta - e)) / (2.0 * steps[i])
    return J


# ------------------------------------------------------------------------------ from a USV log
#: The paper's structures (Eqs 10, 12) by output column: (poles, zeros).
PAPER_ORDERS = {"n_rpm": (2, 2), "p_nozzle": (1, 0)}
#: The input each paper transfer function is identified from, by output column.
PAPER_INPUTS = {"n_rpm": "joy_u", "p_nozzle": "joy_r"}


def map_input(log, column: str, input_map: str = "table2", params=None) -> NDArray:
    """The identification input: Table 2's f(Joy_u) (rpm command) or f(Joy_r) (nozzle command) of a
    joystick column (`input_map="table2"`, what Eqs 10 and 12 act on), or the raw column ("none")."""
    from ..vehicles.waterjet import WaterjetParams

    x = np.asarray(log.column(column), dtype=float)
    if input_map == "none":
        return x
    if input_map != "table2":
        raise InputError(f"input map must be 'table2' or 'none', got {input_map!r}")
    wj = params.waterjet if params is not None else WaterjetParams.paper()
    if column == "joy_u":
        return np.asarray(wj.rpm_command(x), dtype=float)
    if column == "joy_r":
        return np.asarray(wj.nozzle_command(x), dtype=float)
    return x  # not a joystick column: Table 2 does not apply


def identify_from_log(log, output: str, input: str | None = None, n_poles: int | None = None,
                      n_zeros: int | None = None, input_map: str = "table2", max_delay_s: float = 1.0,
                      offset: bool = False) -> TfFit:
    """Identify `input` -> `output` from a `logs.UsvLog`; defaults follow the paper (Eqs 10, 12)."""
    inp = input or PAPER_INPUTS.get(output)
    if inp is None:
        raise InputError(f"give the input column for output {output!r} (--input)")
    na_d, nb_d = PAPER_ORDERS.get(output, (1, 0))
    na = na_d if n_poles is None else n_poles
    nb = (nb_d if n_poles is None else min(nb_d, na)) if n_zeros is None else n_zeros
    y = np.asarray(log.column(output), dtype=float)
    if not np.all(np.isfinite(y)):
        k = int(np.nonzero(~np.isfinite(y))[0][0])
        raise InputError(f"{log.path}: row {k + 1}, column {output}: not a finite number (is the column logged?)")
    u = map_input(log, inp, input_map)
    name = f"f({inp})" if input_map == "table2" and inp in ("joy_u", "joy_r") else inp
    return identify_tf(u, y, log.dt, na, nb, max_delay_s=max_delay_s, offset=offset, input_name=name,
                       output_name=output, input_map=input_map if inp in ("joy_u", "joy_r") else "none")
