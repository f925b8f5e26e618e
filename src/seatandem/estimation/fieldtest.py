"""A realistic synthetic field-test log of the USV, for trying the estimator and for its tests.

What a real manoeuvring log of the paper's boat looks like (Section 2.3, Figs 3 and 5): an
operator's joystick steps in surge and yaw (held for seconds, as in Fig 3), a river current and
wind (Section 4.3: discharge to the south, wind from the south-south-west), and measured,
noisy signals. The truth is the paper's model (`vehicles.usv.Usv`: Table 2, Eqs 9-13, Table 4
in the consistent sign reading), stepped at 20 Hz.

Log format: the `seatandem simulate usv` CSV columns (`io.csvlog.USV_LOG_COLUMNS`) with the same
row convention (row k: measurements at t_k, the joystick applied from t_k; n_rpm sampled just
before the command of row k acts). Two deliberate differences, as a real boat's log has them:

- ``u, v`` are GPS-derived velocities OVER GROUND in body axes (the GPS velocity rotated by the
  GPS-compass heading), not through the water: with a current, v is not zero (the paper's model
  has no sway). `hull.estimate_hull` estimates the current from v.
- measurement noise: white Gaussian on u, v (sigma_u), r (sigma_r), yaw, north/east, n_rpm and
  p_nozzle (device readings rounded to whole units).

Optional extra columns (``truth=True``): ``u_true, v_true, r_true`` (noise-free, over ground),
``u_water`` (the true surge through the water), ``cur_north, cur_east`` (the true current).
Every random quantity (joystick sequence, noise) draws from the Generator passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..frames import ssa
from ..vehicles.environment import Current, Wind
from ..vehicles.usv import IX_E, IX_N, IX_PSI, IX_R, IX_U, IX_V, Usv, UsvParams, steady_surge
from .logs import USV_LOG_COLUMNS, UsvLog

SIM_DT = 0.05  # 20 Hz, divides the 0.25 s nozzle dead time


@dataclass(frozen=True)
class FieldTestConfig:
    """Field-test settings. Defaults: a 10-minute log at 10 Hz (GPS-rate velocities), the paper's
    Section 4.3 wind (3.7 m/s from SSW) and a 0.15 m/s current to the south (an assumed speed: the
    paper gives the discharge, 30 m^3/s, not the cross-section)."""

    minutes: float = 10.0
    rate_hz: float = 10.0
    current_mps: float = 0.15
    current_toward_deg: float = 180.0
    wind_mps: float = 3.7
    wind_from_deg: float = 202.5
    sigma_u: float = 0.05  # m/s, on u and v
    sigma_r: float = 0.005  # rad/s
    sigma_yaw: float = 0.003  # rad (GPS compass)
    sigma_pos: float = 0.02  # m (RTK GPS)
    sigma_rpm: float = 10.0
    sigma_nozzle: float = 30.0
    surge_hold_s: tuple[float, float] = (8.0, 30.0)
    yaw_hold_s: tuple[float, float] = (3.0, 15.0)
    joy_u_levels: tuple[float, float] = (400.0, 1000.0)
    joy_r_max: float = 400.0
    truth: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.minutes) and 1.0 <= self.minutes <= 600.0):
            raise ConfigError(f"fieldtest minutes must be within 1..600, got {self.minutes}")
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ConfigError(f"fieldtest rate_hz must be > 0, got {self.rate_hz}")
        k = 1.0 / (self.rate_hz * SIM_DT)
        if abs(k - round(k)) > 1e-9 or round(k) < 1:
            raise ConfigError(f"fieldtest rate_hz must divide the 20 Hz simulation (20, 10, 5, 4, 2, 1 Hz), got {self.rate_hz}")
        for name in ("current_mps", "wind_mps", "sigma_u", "sigma_r", "sigma_yaw", "sigma_pos", "sigma_rpm",
                     "sigma_nozzle"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"fieldtest {name} must be finite and >= 0, got {v}")
        for name in ("surge_hold_s", "yaw_hold_s"):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise ConfigError(f"fieldtest {name} must be 0 < lo <= hi, got {(lo, hi)}")
        lo, hi = self.joy_u_levels
        if not 0 <= lo < hi <= 1000:
            raise ConfigError(f"fieldtest joy_u_levels must be within 0..1000, lo < hi, got {(lo, hi)}")
        if not 0 <= self.joy_r_max <= 1000:
            raise ConfigError(f"fieldtest joy_r_max must be within 0..1000, got {self.joy_r_max}")

    @classmethod
    def calm(cls, **kw) -> "FieldTestConfig":
        """The paper's model with noise only (no current, no wind), at 20 Hz (issue 9's "Must show" log)."""
        base = dict(current_mps=0.0, wind_mps=0.0, rate_hz=20.0)
        base.update(kw)
        return cls(**base)


def random_joystick(cfg: FieldTestConfig, n: int, dt: float, rng: np.random.Generator) -> tuple[NDArray, NDArray]:
    """Random operator steps like Fig 3: joy_u held 8-30 s, mostly large steps between the low and
    the high 30 % of 400..1000 (they excite the inertia and spread the speeds; the speed noise caps
    the NRMSE fit at about 1 - sigma_u / std(u)) and a middle level a fifth of the time, joy_r held 3-15 s, zero a quarter of the time, else +-50..max."""
    ju = np.empty(n)
    jr = np.empty(n)
    lo, hi = cfg.joy_u_levels
    span = hi - lo
    k, high = 0, bool(rng.random() < 0.5)
    while k < n:
        L = max(1, int(round(rng.uniform(*cfg.surge_hold_s) / dt)))
        if rng.random() < 0.2:  # now and then a middle level, so steady speeds spread too
            lev = float(rng.uniform(lo + 0.35 * span, hi - 0.35 * span))
        else:  # otherwise a large step to the other end (as the operator's steps in Fig 3)
            high = not high
            lev = float(rng.uniform(hi - 0.3 * span, hi) if high else rng.uniform(lo, lo + 0.3 * span))
        ju[k:k + L] = round(lev)
        k += L
    k = 0
    while k < n:
        L = max(1, int(round(rng.uniform(*cfg.yaw_hold_s) / dt)))
        if rng.random() < 0.25 or cfg.joy_r_max < 50:
            lev = 0.0
        else:
            lev = float(rng.choice([-1.0, 1.0]) * rng.uniform(50.0, cfg.joy_r_max))
        jr[k:k + L] = round(lev)
        k += L
    return ju, jr


def make_fieldtest_log(cfg: FieldTestConfig, rng: np.random.Generator, params: UsvParams | None = None,
                       joystick: tuple[NDArray, NDArray] | None = None) -> UsvLog:
    """Simulate a field test (module docstring). `joystick` (joy_u, joy_r at the log rows) overrides
    the random steps; `params` the boat (default the paper's)."""
    params = params or UsvParams.paper()
    k_log = int(round(1.0 / (cfg.rate_hz * SIM_DT)))
    dt_log = k_log * SIM_DT
    n = int(round(cfg.minutes * 60.0 / dt_log)) + 1
    if joystick is None:
        ju, jr = random_joystick(cfg, n, dt_log, rng)
    else:
        ju, jr = (np.asarray(j, dtype=float) for j in joystick)
        if ju.shape != (n,) or jr.shape != (n,):
            raise ConfigError(f"joystick series must have {n} rows for {cfg.minutes} min at {cfg.rate_hz} Hz")
    current = Current(cfg.current_mps, cfg.current_toward_deg)
    boat = Usv(params, dt=SIM_DT, current=current, wind=Wind(cfg.wind_mps, cfg.wind_from_deg))
    psi0 = float(rng.uniform(-math.pi, math.pi))
    boat.reset(psi=psi0, u=steady_surge(params, float(ju[0])), joy_u=float(ju[0]), joy_r=float(jr[0]))
    vc = current.ned[:2]
    X = np.empty((n, 6))
    rpm = np.empty(n)
    noz = np.empty(n)
    wj = params.waterjet
    for i in range(n):
        x = boat.state
        X[i] = (x[IX_N], x[IX_E], x[IX_PSI], x[IX_U], x[IX_V], x[IX_R])
        rpm[i] = boat.rpm[0] if i > 0 else float(wj.rpm_command(ju[0]))  # left limit; steady at the start
        noz[i] = boat.nozzle[0]
        if i + 1 < n:
            for _ in range(k_log):
                boat.step(ju[i], jr[i])
    psi = X[:, 2]
    c, s = np.cos(psi), np.sin(psi)
    u_g = X[:, 3] + vc[0] * c + vc[1] * s
    v_g = X[:, 4] - vc[0] * s + vc[1] * c
    t = np.arange(n) * dt_log
    cols = {
        "t": t, "joy_u": ju, "joy_r": jr,
        "n_rpm": np.round(rpm + rng.normal(0.0, cfg.sigma_rpm, n)),
        "p_nozzle": np.round(noz + rng.normal(0.0, cfg.sigma_nozzle, n)),
        "u": u_g + rng.normal(0.0, cfg.sigma_u, n),
        "v": v_g + rng.normal(0.0, cfg.sigma_u, n),
        "r": X[:, 5] + rng.normal(0.0, cfg.sigma_r, n),
        "north": X[:, 0] + rng.normal(0.0, cfg.sigma_pos, n),
        "east": X[:, 1] + rng.normal(0.0, cfg.sigma_pos, n),
        "yaw": np.asarray(ssa(psi + rng.normal(0.0, cfg.sigma_yaw, n)), dtype=float),
    }
    extra = {}
    if cfg.truth:
        extra = {"u_true": u_g, "v_true": v_g, "r_true": X[:, 5].copy(), "u_water": X[:, 3].copy(),
                 "cur_north": np.full(n, vc[0]), "cur_east": np.full(n, vc[1])}
    return UsvLog("<fieldtest>", *(cols[c] for c in USV_LOG_COLUMNS), extra=extra)


def write_log_csv(log: UsvLog, path) -> None:
    """Write a log in the simulate-usv CSV format (+ its extra columns), atomically."""
    from ..io.atomic import atomic_file
    from ..io.csvlog import write_table

    with atomic_file(path) as f:
        write_table(f, log.columns(), fmt="%.10g")
