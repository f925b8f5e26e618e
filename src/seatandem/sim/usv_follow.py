"""One USV run along a path: the paper's Usv model, a GPS-compass pose, LOS, avoidance, autopilot.

Lock-step loop at `dt` (paper Fig 13, with the USV's chain): pose (truth plus optional seeded
GNSS/heading noise, as a GPS compass gives it) -> [avoidance re-plan when the visible obstacle
set changes] -> LineOfSight (guidance.los) -> UsvAutopilot.track -> JoystickCommand -> Usv.step.
After the last waypoint (Section 3.2.3 final stop) the run ends, or, with ``dp_hold_s > 0``,
the autopilot switches to DP (`UsvAutopilot.hold`) at the last waypoint for that long.

No dependency on the mission code; navigation filters are not used (truth plus noise).

Choices where the paper is silent (documented here, checked in tests/sim/test_usv_follow.py):
- Lookahead Delta = 8 m (one hull length): the paper's Delta = 3 m (Table 5) is the AUV's; the 8 m
  boat turns on a >= 15 m radius. Acceptance radius R = 5 m (< the 10 m spacing; PAPER_NOTES).
- Cruise 2 m/s through the water (Joy_u ~ 575); obstacles are seen within 60 m (the MRS1000's
  64 m range), kept on the planner's map once seen, and a new one triggers a re-plan.
- DP (dp_hold_s > 0) runs the plant with the AJ245s' reversing buckets worked below Table 2's
  range (`neutral_usv_params`, `WaterjetParams.with_bucket`: Joy_u 400 -> 0 lowers the bucket at
  the 690 rpm idle, to astern thrust). With the literal Table 2 the idle 690 rpm drives the hull at
  >= 0.88 m/s through the water, and without astern thrust a boat that has no sway dynamics (the
  paper's model) cannot stand still when the wind comes from abaft the current-facing bow; with the
  bucket DP holds within ~0.7 m for a 6 m/s wind from any direction in a 0.2 m/s current (tested).
- ``reached``: guidance stopped with the true position within R (+ 3 sigma of the GNSS noise).
"""

from __future__ import annotations

import math

import numpy as np

from ..control.usv_autopilot import UsvAutopilot, UsvAutopilotParams
from ..errors import ConfigError
from ..guidance.avoidance import AvoidancePlanner, hull_clearance
from ..guidance.los import USV_ACCEPTANCE_RADIUS_M, LineOfSight
from ..guidance.paths import straight_line
from ..messages import Obstacle
from ..vehicles.environment import Current, Wind
from ..vehicles.usv import IX_PSI, IX_U, Usv, UsvParams
from .follow import FollowResult

#: Default law gains for the USV at U = 2 m/s with Delta = 8 m: the linearised loop
#: e'' + (U/Delta) e' + U gamma e = 0 has zeta = 0.88; integral Ki = gamma and ILOS
#: kappa = gamma Delta^2 give the same characteristic polynomial.
DEFAULT_GAINS = {"proportional": {}, "integral": {"ki": 0.01}, "ilos": {"kappa": 0.64},
                 "alos": {"gamma": 0.01}}
#: The USV's lookahead: one hull length (Table 3). The paper's Delta = 3 m (Table 5) is the AUV's;
#: the 8 m boat turns with a >= 15 m radius, so a 3 m lookahead asks for more than it can steer.
USV_LOOKAHEAD_M = 8.0
USV_LENGTH_M = 8.0  # Table 3
USV_HALF_WIDTH_M = 1.25  # 2.5 m beam of the 8 m boat (estimate; the paper gives no beam)


def default_usv_path(length_m: float = 200.0, spacing_m: float = 10.0) -> np.ndarray:
    """The default USV path: a straight leg north from the origin with 10 m spacing (Section 3.2.3)."""
    return straight_line((0.0, 0.0), (length_m, 0.0), spacing_m=spacing_m)


def neutral_usv_params(params: UsvParams | None = None, reverse: float = 0.5) -> UsvParams:
    """The USV for DP: the AJ245s' reversing buckets worked over Joy_u 0..400 (`WaterjetParams.with_bucket`).

    Table 2 is the paper's; below Joy_u 400 the engines idle at 690 rpm and the bucket goes from up
    (Joy_u 400) through neutral (Joy_u 133, no net thrust) to full astern (Joy_u 0). The autopilot's
    matching table is `UsvAutopilotParams.with_neutral`.
    """
    p = params or UsvParams.paper()
    return p.with_(waterjet=p.waterjet.with_bucket(reverse))


def run_usv_follow(path=None, current: Current | None = None, wind: Wind | None = None,
                   law: str = "proportional", seed: int = 0, *, speed_mps: float = 2.0,
                   lookahead_m: float = USV_LOOKAHEAD_M,
                   acceptance_radius_m: float = USV_ACCEPTANCE_RADIUS_M, gains: dict | None = None,
                   dt: float = 0.05, gnss_sigma_m: float = 0.0, heading_sigma_rad: float = 0.0,
                   initial_pose: tuple[float, float, float] | None = None,
                   t_max_s: float | None = None, dp_hold_s: float = 0.0,
                   stop_decel_mps2: float = 0.012, obstacles: list[Obstacle] | None = None,
                   lidar_range_m: float = 60.0, avoidance_margin_m: float = 4.0,
                   neutral: bool | None = None, usv_params: UsvParams | None = None,
                   autopilot_params: UsvAutopilotParams | None = None,
                   record_every: int = 1) -> FollowResult:
    """Run the USV along `path` ((k, 2) NED waypoints [m]; default `default_usv_path()`).

    current/wind: `vehicles.environment` objects. law: a `guidance.los` law, with `gains`
    (default `DEFAULT_GAINS[law]`). seed: the Generator for the GNSS/heading noise.
    The boat starts at the first waypoint heading along the first leg at `speed_mps` (or at
    `initial_pose` (north, east, psi) with that speed). With ``dp_hold_s > 0`` the speed
    set-point ramps down as sqrt(2 a d) toward the end (a = stop_decel_mps2) and DP holds the
    last waypoint for dp_hold_s; DP needs the neutral Table 2 (`neutral`, default on when
    dp_hold_s > 0). obstacles: `messages.Obstacle`s, seen once within lidar_range_m.
    Metrics (FollowResult.extra): min_clearance_m (hull to box), dp_* for the DP phase.
    """
    if not (math.isfinite(speed_mps) and speed_mps > 0):
        raise ConfigError(f"speed_mps must be > 0, got {speed_mps}")
    if dp_hold_s < 0 or not math.isfinite(dp_hold_s):
        raise ConfigError(f"dp_hold_s must be >= 0, got {dp_hold_s}")
    if gnss_sigma_m < 0 or heading_sigma_rad < 0:
        raise ConfigError(f"noise sigmas must be >= 0, got {gnss_sigma_m}, {heading_sigma_rad}")
    if int(record_every) < 1:
        raise ConfigError(f"record_every must be >= 1, got {record_every}")
    rng = np.random.default_rng(seed)
    wps = default_usv_path() if path is None else np.asarray(path, dtype=float)
    if wps.ndim != 2 or wps.shape[1] not in (2, 3):
        raise ConfigError(f"USV path must be (k, 2) or (k, 3) waypoints, got shape {wps.shape}")
    wps = wps[:, :2]
    gains = DEFAULT_GAINS.get(law, {}) if gains is None else gains
    LineOfSight(wps, lookahead_m, acceptance_radius_m, law=law, **gains)  # validate early
    neutral = dp_hold_s > 0 if neutral is None else neutral
    params = neutral_usv_params(usv_params) if neutral else (usv_params or UsvParams.paper())
    ap_params = autopilot_params or (UsvAutopilotParams.with_neutral() if neutral else UsvAutopilotParams.paper())
    autopilot = UsvAutopilot(ap_params)
    usv = Usv(params=params, dt=dt, current=current or Current(), wind=wind or Wind())
    if initial_pose is None:
        psi0 = math.atan2(wps[1, 1] - wps[0, 1], wps[1, 0] - wps[0, 0])
        n0, e0 = wps[0]
    else:
        n0, e0, psi0 = (float(v) for v in initial_pose)
    joy_u0 = ap_params.joy_u_for_rpm(ap_params.rpm_for_speed(speed_mps))
    usv.reset(north=n0, east=e0, psi=psi0, u=speed_mps, joy_u=joy_u0)
    target = (float(wps[-1, 0]), float(wps[-1, 1]))
    obstacles = list(obstacles or [])
    planner = AvoidancePlanner(USV_HALF_WIDTH_M, avoidance_margin_m, acceptance_radius_m=acceptance_radius_m)
    visible: tuple[int, ...] = ()
    active = wps
    los = LineOfSight(active, lookahead_m, acceptance_radius_m, law=law, **gains)
    replans = 0
    plans: list = []
    along_offset = 0.0  # along-track of the active path's start in the original path's measure
    orig = LineOfSight(wps, lookahead_m, acceptance_radius_m)  # e(t) and along on the given path
    length = orig.path_length_m
    if t_max_s is None:
        t_max_s = 2.5 * length / speed_mps + 120.0 + dp_hold_s
    n_steps = int(math.ceil(t_max_s / dt))
    rec: dict[str, list[float]] = {k: [] for k in ("t", "n", "e", "psi", "psi_d", "cte", "along", "u",
                                                   "joy_u", "joy_r")}
    finished = False
    reached = False
    closest = math.inf
    t_finish = math.nan
    dp_dist: list[float] = []
    x = usv.state
    cmd = None
    for i in range(n_steps):
        t = i * dt
        n_true, e_true, psi_true, u_true = float(x[0]), float(x[1]), float(x[IX_PSI]), float(x[IX_U])
        n_m, e_m, psi_m = n_true, e_true, psi_true
        if gnss_sigma_m > 0:
            n_m += gnss_sigma_m * rng.standard_normal()
            e_m += gnss_sigma_m * rng.standard_normal()
        if heading_sigma_rad > 0:
            psi_m += heading_sigma_rad * rng.standard_normal()
        closest = min(closest, math.hypot(n_true - target[0], e_true - target[1]))
        if obstacles and not finished:
            # obstacles once seen stay on the planner's map (leaving the LiDAR's range behind the
            # boat is no reason to re-plan); a new one in range triggers a re-plan
            seen = tuple(k for k, ob in enumerate(obstacles)
                         if k in visible or math.hypot(ob.north - n_m, ob.east - e_m) <= lidar_range_m)
            if seen != visible:
                visible = seen
                # re-plan the original path from here (same obstacles -> same detours)
                active = planner.plan((n_m, e_m), wps, [obstacles[k] for k in visible])
                legs = np.hypot(*np.diff(active, axis=0).T)
                r_eff = min(acceptance_radius_m, 0.8 * float(legs.min()))
                los = LineOfSight(active, lookahead_m, r_eff, law=law, **gains)
                replans += 1
                plans.append((t, active))
        ref = orig.update((n_true, e_true), dt)
        if not finished:
            out = los.update((n_m, e_m), dt)
            if out.finished:
                finished = True
                t_finish = t
                # reached: guidance stopped (Section 3.2.3) with the true position having come
                # within the acceptance radius (plus 3 sigma of the GNSS noise guidance saw)
                reached = closest <= acceptance_radius_m + 3.0 * gnss_sigma_m + 1e-9
                if dp_hold_s <= 0:
                    break
        if not finished:
            speed_d = speed_mps
            if dp_hold_s > 0:
                togo = math.hypot(n_m - target[0], e_m - target[1])
                speed_d = min(speed_mps, math.sqrt(2.0 * stop_decel_mps2 * togo))
            cmd = autopilot.track(t, out.heading, speed_d, psi_m, u_true, dt)
            psi_d = out.heading
        else:
            if t - t_finish > dp_hold_s:
                break
            cmd = autopilot.hold(t, target, (n_m, e_m), psi_m, u_true, dt)
            psi_d = autopilot.last_heading_cmd
            dp_dist.append(math.hypot(n_true - target[0], e_true - target[1]))
        if i % record_every == 0:
            rec["t"].append(t)
            rec["n"].append(n_true)
            rec["e"].append(e_true)
            rec["psi"].append(psi_true)
            rec["psi_d"].append(psi_d)
            rec["cte"].append(ref.cross_track_error if not ref.finished else math.nan)
            rec["along"].append(ref.along_track)
            rec["u"].append(u_true)
            rec["joy_u"].append(cmd.joy_u)
            rec["joy_r"].append(cmd.joy_r)
        x = usv.step(cmd.joy_u, cmd.joy_r)
    arr = {k: np.asarray(v, dtype=float) for k, v in rec.items()}
    extra: dict = {"replans": replans, "closest_to_target_m": float(closest),
                   "t_finish_s": float(t_finish)}
    if obstacles:
        extra["min_clearance_m"] = float(min(
            (hull_clearance(arr["n"], arr["e"], arr["psi"], ob, USV_LENGTH_M, USV_HALF_WIDTH_M)
             for ob in obstacles), default=math.inf))
    if dp_hold_s > 0:
        d = np.asarray(dp_dist)
        extra["dp_time_s"] = float(len(d) * dt)
        extra["dp_max_dist_m"] = float(d.max()) if len(d) else math.nan
        extra["dp_final_dist_m"] = float(d[-1]) if len(d) else math.nan
        last = d[-int(round(60.0 / dt)):] if len(d) * dt >= 60.0 else d[:0]
        extra["dp_last60s_max_dist_m"] = float(last.max()) if len(last) else math.nan
    res = FollowResult(vehicle="usv", law=law, waypoints=np.asarray(wps), t=arr["t"], north=arr["n"],
                       east=arr["e"], yaw=arr["psi"], yaw_cmd=arr["psi_d"], cte=arr["cte"],
                       along=arr["along"], reached=bool(reached), speed=arr["u"], extra=extra)
    res.extra_series = {"joy_u": arr["joy_u"], "joy_r": arr["joy_r"], "dp_dist": np.asarray(dp_dist),
                        "active_path": np.asarray(active), "plans": plans}
    return res


def avoidance_layout(seed: int, length_m: float = 200.0, max_obstacles: int = 5):
    """A seeded obstacle layout for the avoidance sweep: 1..max_obstacles boxes between start and target.

    Path north from (0, 0) to (length_m, 0) (10 m spacing); each obstacle's centre is uniform in
    [40, length - 30] m along and +-8 m across the path, half extents uniform 0.5..3 m (buoys to
    small boats; boxes may overlap); a 0..0.2 m/s current in a random direction.
    Returns (path, obstacles, current).
    """
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, max_obstacles + 1))
    obs = []
    for j in range(k):
        obs.append(Obstacle(stamp=0.0, frame_id="ned", north=float(rng.uniform(40.0, length_m - 30.0)),
                            east=float(rng.uniform(-8.0, 8.0)), half_north_m=float(rng.uniform(0.5, 3.0)),
                            half_east_m=float(rng.uniform(0.5, 3.0)), obstacle_id=j))
    current = Current(float(rng.uniform(0.0, 0.2)), float(rng.uniform(0.0, 360.0)))
    return default_usv_path(length_m), obs, current
