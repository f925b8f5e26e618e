"""The AUV following its straight survey path (paper Section 4.3, Figs 15-16).

Loop, every ``dt`` (the model step and the control period, 20 Hz by default):

    truth (6-DOF BlueROV2, vehicles.auv) -> navigation: position from truth, optionally as a
    USBL-like fix (seeded Gaussian noise, held between fixes at the USBL rate); heading from the
    AHRS and depth from the pressure sensor, both truth
    -> guidance.los.LineOfSight (Eqs 19-23, sphere of acceptance R = 3 L_AUV, Delta = 3 m)
    -> control.auv_autopilot.AuvAutopilot (Table 5) -> RC PWMs ch3/ch4/ch5
    -> ArduSub MANUAL mixing -> six T200s -> the model.

When LOS reports the last waypoint the autopilot STOPs (Section 3.2.3) and the run ends.

The default path is ours (the paper's Fig 15 shows three waypoints some tens of metres apart at
the harbour; their coordinates are not printed): NED (0, 0), (30, 10), (50, -10) [m], all at
1.5 m depth (the paper's constant depth). The random initial pose (Section 4.3: "initial
position and orientation ... random") is drawn from the run's seed: north and east uniform within
+-5 m of the first waypoint, heading uniform in [-pi, pi), depth uniform in [0, 0.5] m (launched at
the surface), at rest.
"""

from __future__ import annotations

import math

import numpy as np

from ..control.auv_autopilot import AuvAutopilot, AuvAutopilotParams
from ..errors import ConfigError
from ..frames import ssa
from ..guidance.los import LineOfSight
from ..vehicles.auv import IX_D, IX_E, IX_N, IX_PSI, Auv, AuvParams, hover_ch3_us
from ..vehicles.environment import Current
from .follow import FollowResult

PAPER_DEPTH_M = 1.5
#: Our stand-in for the paper's Fig 15 path: three waypoints (north, east, down) [m].
DEFAULT_WAYPOINTS = ((0.0, 0.0, PAPER_DEPTH_M), (30.0, 10.0, PAPER_DEPTH_M), (50.0, -10.0, PAPER_DEPTH_M))
#: Constant surge command (Section 3.2.1: "a constant PWM value"); about 0.44 m/s through water.
DEFAULT_SURGE_PWM_US = 1570.0
#: LOS law gains used when a law needs one and none is given, for U = 0.44 m/s and Delta = 3 m:
#: the linearised cross-track loop e'' + (U/Delta) e' + U gamma e = 0 then has zeta = 0.9
#: (gamma = 0.0151); the integral law (ki = gamma) and ILOS (kappa = gamma Delta^2) give the same
#: characteristic polynomial. Table 5 itself runs `proportional` (Ki = 0).
DEFAULT_GAINS = {"proportional": {}, "integral": {"ki": 0.0151}, "ilos": {"kappa": 0.136},
                 "alos": {"gamma": 0.0151}}


def _waypoints(waypoints, depth_m: float) -> np.ndarray:
    w = np.asarray(DEFAULT_WAYPOINTS if waypoints is None else waypoints, dtype=float)
    if w.ndim != 2 or w.shape[1] not in (2, 3):
        raise ConfigError(f"AUV waypoints must be rows of (north, east) or (north, east, down), got shape {w.shape}")
    if w.shape[1] == 2:
        w = np.column_stack([w, np.full(len(w), depth_m)])
    return w


def run_auv_follow(waypoints=None, current: Current | None = None, law: str = "proportional", seed: int = 0,
                   t_max: float = 600.0, random_initial_pose: bool = True, dt: float = 0.05,
                   usbl_sigma_m: float = 0.0, usbl_period_s: float = 1.0,
                   autopilot: AuvAutopilotParams | None = None, params: AuvParams | None = None,
                   ki: float = 0.0, kappa: float = 0.0, gamma: float = 0.0,
                   initial_pose: tuple[float, float, float, float] | None = None, wind=None,
                   gains: dict | None = None) -> FollowResult:
    """Run the AUV along `waypoints` ((k, 2) at the paper's 1.5 m, or (k, 3) NED [m]).

    current: a constant `Current` (default none). law, ki, kappa, gamma: the LOS law and its
    gain (`guidance.los`); ``gains`` (a dict of those) overrides them, and a law that needs a
    gain none of them gives gets `DEFAULT_GAINS`. seed: the initial pose and the USBL noise. usbl_sigma_m: standard
    deviation [m] of each horizontal axis of the position fix, one fix every usbl_period_s
    (0 = truth every step). autopilot: Table 5 by default, with the surge PWM of
    `DEFAULT_SURGE_PWM_US` and the heave trim that holds this vehicle's net buoyancy
    (`vehicles.auv.hover_ch3_us`). initial_pose: (north, east, down, psi) overrides the
    random pose. wind: accepted for a common `seatandem follow` interface and ignored (the AUV
    runs at 1.5 m; wind reaches it only through the current). Returns a `FollowResult` with
    down and depth_cmd filled; ``extra`` holds the seed, the initial pose and the RC range used.
    """
    del wind
    if not (math.isfinite(t_max) and t_max > 0):
        raise ConfigError(f"t_max must be > 0, got {t_max}")
    if not (math.isfinite(dt) and dt > 0):
        raise ConfigError(f"dt must be > 0, got {dt}")
    if not (math.isfinite(usbl_sigma_m) and usbl_sigma_m >= 0):
        raise ConfigError(f"usbl_sigma_m must be >= 0, got {usbl_sigma_m}")
    if not (math.isfinite(usbl_period_s) and usbl_period_s > 0):
        raise ConfigError(f"usbl_period_s must be > 0, got {usbl_period_s}")
    params = params or AuvParams.bluerov2()
    if autopilot is None:
        autopilot = AuvAutopilotParams.paper(surge_pwm_us=DEFAULT_SURGE_PWM_US,
                                             heave_trim_us=hover_ch3_us(params) - 1500.0)
    wp = _waypoints(waypoints, PAPER_DEPTH_M)
    g = {"ki": ki, "kappa": kappa, "gamma": gamma}
    if gains is not None:
        unknown = set(gains) - set(g)
        if unknown:
            raise ConfigError(f"unknown LOS gain(s) {sorted(unknown)}; known: ki, kappa, gamma")
        g.update(gains)
    if not any(g.values()):
        g.update(DEFAULT_GAINS.get(law, {}))
    ki, kappa, gamma = g["ki"], g["kappa"], g["gamma"]
    los = LineOfSight(wp, autopilot.lookahead_m, autopilot.acceptance_radius_m, law=law, ki=ki, kappa=kappa,
                      gamma=gamma)
    rng = np.random.default_rng(seed)
    if initial_pose is not None:
        n0, e0, d0, psi0 = (float(v) for v in initial_pose)
    elif random_initial_pose:
        n0 = wp[0, 0] + rng.uniform(-5.0, 5.0)
        e0 = wp[0, 1] + rng.uniform(-5.0, 5.0)
        psi0 = rng.uniform(-math.pi, math.pi)
        d0 = rng.uniform(0.0, 0.5)
    else:
        n0, e0, d0 = wp[0]
        psi0 = math.atan2(wp[1, 1] - wp[0, 1], wp[1, 0] - wp[0, 0])
    auv = Auv(params, dt=dt, current=current or Current())
    auv.reset(north=n0, east=e0, down=d0, psi=psi0)
    ap = AuvAutopilot(autopilot)

    n_max = int(math.ceil(t_max / dt))
    rec = np.full((n_max + 1, 10), np.nan)  # t, n, e, d, psi, psi_d, cte, along, speed, depth_cmd
    fix_every = max(int(round(usbl_period_s / dt)), 1) if usbl_sigma_m > 0 else 1
    fix = np.array([n0, e0, d0])
    ch_lo, ch_hi = math.inf, -math.inf
    reached = False
    k = 0
    x = auv.state
    for k in range(n_max + 1):
        t = k * dt
        if k % fix_every == 0:
            fix = x[[IX_N, IX_E, IX_D]].copy()
            if usbl_sigma_m > 0:
                fix[:2] += rng.normal(0.0, usbl_sigma_m, 2)
        pos = (fix[0], fix[1], float(x[IX_D]))  # depth from the pressure sensor, not the USBL
        out = los.update(pos, dt)
        vel = auv.velocity_ned
        zc = wp[out.leg + 1, 2]
        rec[k] = (t, x[IX_N], x[IX_E], x[IX_D], ssa(float(x[IX_PSI])), out.heading, out.cross_track_error,
                  out.along_track, math.hypot(vel[0], vel[1]), zc)
        if out.finished:
            reached = True
            cmd = ap.stop(t)
        else:
            cmd = ap.update(t, out.heading, float(x[IX_PSI]), zc, float(x[IX_D]), dt)
        chans = (cmd.ch3_pwm_us, cmd.ch4_pwm_us, cmd.ch5_pwm_us, cmd.ch6_pwm_us)
        ch_lo, ch_hi = min(ch_lo, *chans), max(ch_hi, *chans)
        if reached or k == n_max:
            break
        x = auv.step_command(cmd)
    rec = rec[:k + 1]
    return FollowResult(
        vehicle="auv", law=law, waypoints=wp, t=rec[:, 0], north=rec[:, 1], east=rec[:, 2], yaw=rec[:, 4],
        yaw_cmd=rec[:, 5], cte=rec[:, 6], along=rec[:, 7], reached=reached, down=rec[:, 3], depth_cmd=rec[:, 9],
        speed=rec[:, 8],
        extra={"seed": int(seed), "initial_pose": [float(n0), float(e0), float(d0), float(psi0)],
               "rc_min_us": int(ch_lo), "rc_max_us": int(ch_hi), "surge_pwm_us": float(autopilot.surge_pwm_us),
               "heave_trim_us": float(autopilot.heave_trim_us), "usbl_sigma_m": float(usbl_sigma_m)})
