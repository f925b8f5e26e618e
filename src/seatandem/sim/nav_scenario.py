"""The paper's AUV navigation test, simulated: truth, sensors, the USBL chain and the filter (issue 5).

Paper Section 4.3: the AUV follows three waypoints at a constant depth of 1.5 m with a constant
surge PWM, from a random initial pose, in an estuary with a river current (38 m^3/s to the
south) while the USV stays moored at the harbour and tracks it with its USBL. The AUV's truth
here comes from a small kinematic generator (`AuvKinematics`), because navigation is what is
under test, not the vehicle model:

- guidance: proportional LOS on the TRUE position (paper Eqs 19-22, lookahead ``lookahead_m``),
  sphere of acceptance ``acceptance_m`` (Eq 23, 3 L = 1.4 m for a BlueROV2); after the last
  waypoint the thrusters stop and the AUV drifts (Section 3.2.3);
- yaw: a rate-limited proportional heading loop (``yaw_gain``, ``yaw_rate_max_dps``);
- surge: first-order (``speed_tau_s``) toward ``speed_scale`` times the filter's nominal
  PWM -> speed map (`navigation.ekf.speed_from_pwm`): the filter's map is wrong by that factor,
  as a real one would be; sway: ``sideslip`` * r in turns (unmodelled by the filter);
- current: the mean river current plus a Gauss-Markov gust (``gust_std_mps``, ``gust_tau_s``);
- depth 1.5 m with a small heave-control oscillation; roll/pitch a small oscillation.

The moored USV swings slowly on its mooring (position, heading) and rolls/pitches in small waves.

Data flow (paper Figs 12-13): the USV's GPS-compass (/usv_gps, /usv_heading) and the USBL fix
cross the tether to the AUV with ``link_delay_s``; the AUV's own depth sensor, AHRS and RC
commands are local. On the AUV the `UsblNavigator` (the paper's chain) turns each fix into a
raw position; the `AuvPositionFilter` fuses it and runs at 10 Hz.

The run has two phases so that the GNC part can be replayed: `simulate` produces the truth and
the time-ordered list of message deliveries to the AUV; `navigate_log` runs the navigation
over it (optionally without some fixes, to measure what one fix did to the estimate).

Scenario files (YAML) follow `ScenarioConfig`; unknown keys are a `ConfigError` naming the key
path. Keys: name, duration_s, dt_s, link_delay_s, origin{lat_deg, lon_deg}, usv{...}, auv{...},
current{...}, gnss{GnssParams}, usbl{SeatracParams}, depth{DepthParams}, ahrs{AhrsParams},
usbl_nav{UsblNavParams without mount}, filter{AuvFilterParams}.
"""

from __future__ import annotations

import dataclasses
import heapq
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..errors import ConfigError
from ..frames import ssa
from ..geodesy import LocalNed
from ..messages import RcCommand
from ..navigation.ekf import AuvFilterParams, AuvPositionFilter, speed_from_pwm
from ..navigation.usbl_nav import UsblMount, UsblNavigator, UsblNavParams
from ..sensors.ahrs import Ahrs, AhrsParams
from ..sensors.depth import DepthParams, DepthSensor
from ..sensors.gnss import GnssParams, GpsCompass
from ..sensors.truth import PairTruth, VehicleTruth
from ..sensors.usbl import SeatracParams, SeatracUsbl

__all__ = ["ScenarioConfig", "load_scenario", "simulate", "navigate_log", "run_scenario", "NavRun", "SimLog",
           "outage_metrics", "outlier_effects", "parse_scenario", "scenario_yaml",
           "PAPER_WAYPOINTS"]

#: Three waypoints (north, east) [m] relative to the moored USV, 20-60 m away (the Must-show range band).
PAPER_WAYPOINTS = ((20.0, -20.0), (45.0, -35.0), (50.0, 10.0))


# ------------------------------------------------------------------------------------ config
class _M(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class OriginConfig(_M):
    lat_deg: float = Field(61.4930, ge=-90, le=90)  # Pyhajarvi, Tampere (PAPER_NOTES "Field-test conditions")
    lon_deg: float = Field(23.7420, ge=-180, le=180)


class UsvConfig(_M):
    north_m: float = 0.0
    east_m: float = 0.0
    heading_deg: float = 30.0
    swing_m: float = Field(0.3, ge=0)
    swing_deg: float = Field(3.0, ge=0)
    swing_period_s: float = Field(40.0, gt=0)
    roll_deg: float = Field(2.0, ge=0)
    pitch_deg: float = Field(1.0, ge=0)
    wave_period_s: float = Field(3.0, gt=0)


class AuvConfig(_M):
    waypoints_m: list[tuple[float, float]] = Field(default_factory=lambda: [tuple(w) for w in PAPER_WAYPOINTS],
                                                   min_length=2)
    depth_m: float = Field(1.5, ge=0)
    surge_pwm_us: float = Field(1650.0, ge=1100, le=1900)
    start_radius_m: float = Field(3.0, ge=0)
    acceptance_m: float = Field(1.4, gt=0)
    lookahead_m: float = Field(3.0, gt=0)
    yaw_gain: float = Field(1.0, gt=0)
    yaw_rate_max_dps: float = Field(20.0, gt=0)
    speed_scale: float = Field(0.9, gt=0)
    speed_tau_s: float = Field(1.5, gt=0)
    sideslip: float = 0.2
    heave_amp_m: float = Field(0.05, ge=0)
    drift_after_s: float = Field(10.0, ge=0)


class CurrentConfig(_M):
    speed_mps: float = Field(0.095, ge=0)  # 38 m^3/s through about 100 m x 4 m (our estimate of the estuary)
    toward_deg: float = 180.0
    gust_std_mps: float = Field(0.02, ge=0)
    gust_tau_s: float = Field(30.0, gt=0)


class ScenarioConfig(_M):
    name: str = "paper_auv_test"
    duration_s: float = Field(240.0, gt=0, le=7200)
    dt_s: float = Field(0.02, gt=0, le=0.1)
    link_delay_s: float = Field(0.3, ge=0, le=5)
    origin: OriginConfig = OriginConfig()
    usv: UsvConfig = UsvConfig()
    auv: AuvConfig = AuvConfig()
    current: CurrentConfig = CurrentConfig()
    gnss: dict[str, Any] = Field(default_factory=dict)
    usbl: dict[str, Any] = Field(default_factory=dict)
    depth: dict[str, Any] = Field(default_factory=dict)
    ahrs: dict[str, Any] = Field(default_factory=dict)
    usbl_nav: dict[str, Any] = Field(default_factory=dict)
    filter: dict[str, Any] = Field(default_factory=dict)

    def with_(self, **sections) -> "ScenarioConfig":
        """A copy with some sections' entries replaced, e.g. ``with_(usbl={"outages": [[60, 90]]})``."""
        data = self.model_dump()
        for k, v in sections.items():
            if isinstance(data.get(k), dict) and isinstance(v, dict):
                data[k] = {**data[k], **v}
            else:
                data[k] = v
        return parse_scenario(data)

    # the device/filter parameter sections, checked against their dataclasses
    def gnss_params(self) -> GnssParams:
        return _build(GnssParams, "gnss", self.gnss)

    def usbl_params(self) -> SeatracParams:
        return _build(SeatracParams, "usbl", self.usbl)

    def depth_params(self) -> DepthParams:
        return _build(DepthParams, "depth", self.depth)

    def ahrs_params(self) -> AhrsParams:
        return _build(AhrsParams, "ahrs", self.ahrs)

    def filter_params(self) -> AuvFilterParams:
        return _build(AuvFilterParams, "filter", self.filter)

    def usbl_nav_params(self) -> UsblNavParams:
        """The chain's parameters: the mount and noise figures default to the USBL section's (the
        installation as surveyed); ``usbl_nav`` overrides them."""
        u = self.usbl_params()
        d = self.depth_params()
        g = self.gnss_params()
        base = dict(mount=UsblMount.from_deg(u.lever_arm_m, *u.mount_rpy_deg), sound_speed_mps=u.vos_setting_mps,
                    range_noise_m=max(u.range_noise_m, 0.03), azimuth_noise_deg=max(u.azimuth_noise_deg, 0.1),
                    elevation_noise_deg=max(u.elevation_noise_deg, 0.1), fit_gain=u.fit_gain,
                    heading_noise_deg=max(g.heading_noise_deg, 0.01), depth_noise_m=max(d.noise_std_m, 0.01) + abs(d.bias_m))
        extra = dict(self.usbl_nav)
        if "mount" in extra:
            raise ConfigError("usbl_nav.mount: set the mounting in usbl.lever_arm_m / usbl.mount_rpy_deg")
        return _build(UsblNavParams, "usbl_nav", {**base, **extra})


def _build(cls, section: str, data: dict):
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    for k in data:
        if k not in names:
            raise ConfigError(f"unknown key {section}.{k} (known: {', '.join(sorted(names))})")
    kw = {}
    for k, v in data.items():
        if isinstance(v, list):
            v = tuple(tuple(a) if isinstance(a, list) else a for a in v)
        kw[k] = v
    try:
        return cls(**kw)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{section}: {exc}") from None


def parse_scenario(data: dict | None) -> ScenarioConfig:
    try:
        cfg = ScenarioConfig.model_validate(data or {})
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(p) for p in err["loc"])
        if err["type"] == "extra_forbidden":
            raise ConfigError(f"unknown key {loc}") from None
        raise ConfigError(f"scenario {loc}: {err['msg']} (got {err.get('input')!r})") from None
    # build every section once so that a bad value fails here, naming its key
    cfg.gnss_params(), cfg.usbl_params(), cfg.depth_params(), cfg.ahrs_params(), cfg.filter_params()
    cfg.usbl_nav_params()
    return cfg


def scenario_yaml(cfg: ScenarioConfig) -> str:
    """The scenario as YAML with every key resolved (the device and filter sections in full)."""
    import yaml

    def plain(v):
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        return v

    data = cfg.model_dump()
    for key, params in (("gnss", cfg.gnss_params()), ("usbl", cfg.usbl_params()), ("depth", cfg.depth_params()),
                        ("ahrs", cfg.ahrs_params()), ("filter", cfg.filter_params())):
        data[key] = {f.name: getattr(params, f.name) for f in dataclasses.fields(params) if f.init}
    return yaml.safe_dump(plain(data), sort_keys=False)


def load_scenario(path: str | Path | None) -> ScenarioConfig:
    """Read a YAML scenario (None: the built-in paper AUV test)."""
    if path is None:
        return parse_scenario({})
    import yaml

    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ConfigError(f"cannot read scenario {p}: {exc.strerror}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"scenario {p} is not valid YAML: {str(exc).splitlines()[0]}") from None
    if data is not None and not isinstance(data, dict):
        raise ConfigError(f"scenario {p} must be a mapping of keys, got {type(data).__name__}")
    return parse_scenario(data)


# ------------------------------------------------------------------------------------ truth
class AuvKinematics:
    """The kinematic AUV of the module docstring."""

    def __init__(self, cfg: ScenarioConfig, rng: np.random.Generator, filt: AuvFilterParams) -> None:
        a = cfg.auv
        self.cfg, self.a = cfg, a
        self.wps = np.array([[w[0] + cfg.usv.north_m, w[1] + cfg.usv.east_m] for w in a.waypoints_m], dtype=float)
        rr, th = a.start_radius_m * math.sqrt(rng.random()), rng.uniform(-math.pi, math.pi)
        self.n = self.wps[0, 0] + rr * math.cos(th)
        self.e = self.wps[0, 1] + rr * math.sin(th)
        self.psi = rng.uniform(-math.pi, math.pi)
        self.u, self.v, self.r = 0.0, 0.0, 0.0
        self.k = 1  # active leg: wps[k-1] -> wps[k]
        self.done_t = math.inf
        self.pwm = int(round(a.surge_pwm_us))
        self.yaw_pwm = 1500
        self.u_nominal = speed_from_pwm(a.surge_pwm_us, filt.u_max_fwd_mps, filt.u_max_rev_mps, filt.pwm_deadband_us)
        c = cfg.current
        ang = math.radians(c.toward_deg)
        self.c_mean = (c.speed_mps * math.cos(ang), c.speed_mps * math.sin(ang))
        g = rng.standard_normal(2) * c.gust_std_mps
        self.gust = (float(g[0]), float(g[1]))
        self._gust_a = math.exp(-cfg.dt_s / c.gust_tau_s)

    def step(self, t: float, dt: float, rng: np.random.Generator) -> None:
        a, c = self.a, self.cfg.current
        if math.isinf(self.done_t):
            p0, p1 = self.wps[self.k - 1], self.wps[self.k]
            if math.hypot(p1[0] - self.n, p1[1] - self.e) <= a.acceptance_m:
                if self.k + 1 < len(self.wps):
                    self.k += 1
                    p0, p1 = self.wps[self.k - 1], self.wps[self.k]
                else:
                    self.done_t = t
            chi_p = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
            ecte = -(self.n - p0[0]) * math.sin(chi_p) + (self.e - p0[1]) * math.cos(chi_p)
            psi_d = chi_p - math.atan(ecte / a.lookahead_m)
            rmax = math.radians(a.yaw_rate_max_dps)
            r_cmd = max(-rmax, min(rmax, a.yaw_gain * float(ssa(psi_d - self.psi))))
        else:
            r_cmd = 0.0
        if not math.isinf(self.done_t):
            self.pwm = 1500
        self.yaw_pwm = int(round(1500 + 400 * r_cmd / math.radians(a.yaw_rate_max_dps)))
        self.r += (r_cmd - self.r) * min(dt / 0.5, 1.0)
        u_ss = a.speed_scale * self.u_nominal if self.pwm != 1500 else 0.0
        self.u += (u_ss - self.u) * (1.0 - math.exp(-dt / a.speed_tau_s))
        self.v = -a.sideslip * self.r
        al = self._gust_a if dt == self.cfg.dt_s else math.exp(-dt / c.gust_tau_s)
        g = math.sqrt(1 - al * al) * c.gust_std_mps
        self.gust = (al * self.gust[0] + g * rng.standard_normal(), al * self.gust[1] + g * rng.standard_normal())
        cn, ce = self.c_mean[0] + self.gust[0], self.c_mean[1] + self.gust[1]
        cs, sn = math.cos(self.psi), math.sin(self.psi)
        self.n += (self.u * cs - self.v * sn + cn) * dt
        self.e += (self.u * sn + self.v * cs + ce) * dt
        self.psi = float(ssa(self.psi + self.r * dt))
        self._cur = (cn, ce)

    def truth(self, t: float) -> VehicleTruth:
        cn, ce = getattr(self, "_cur", (0.0, 0.0))
        cs, sn = math.cos(self.psi), math.sin(self.psi)
        ug = self.u + cs * cn + sn * ce
        vg = self.v - sn * cn + cs * ce
        d = self.a.depth_m + self.a.heave_amp_m * math.sin(2 * math.pi * t / 15.0)
        return VehicleTruth(t, self.n, self.e, d, roll=math.radians(1.0) * math.sin(2 * math.pi * t / 5.0),
                            pitch=math.radians(1.0) * math.sin(2 * math.pi * t / 7.0), yaw=self.psi,
                            u=ug, v=vg, r=self.r)


def usv_truth(cfg: ScenarioConfig, t: float, phase: float) -> VehicleTruth:
    """The moored USV: a slow swing on the mooring plus small roll/pitch in waves."""
    u = cfg.usv
    w = 2 * math.pi / u.swing_period_s
    ww = 2 * math.pi / u.wave_period_s
    sw = math.sin(w * t + phase)
    yaw = math.radians(u.heading_deg + u.swing_deg * sw)
    return VehicleTruth(t, u.north_m + u.swing_m * sw, u.east_m + 0.5 * u.swing_m * math.cos(w * t + phase), 0.0,
                        roll=math.radians(u.roll_deg) * math.sin(ww * t), pitch=math.radians(u.pitch_deg)
                        * math.sin(ww * t * 0.8 + 1.0), yaw=yaw, u=u.swing_m * w * math.cos(w * t + phase),
                        r=math.radians(u.swing_deg) * w * math.cos(w * t + phase))


# ------------------------------------------------------------------------------------ phase 1
@dataclass
class SimLog:
    """Truth and the deliveries to the AUV: ``events`` = [(deliver_t, seq, kind, msg)] sorted."""

    cfg: ScenarioConfig
    seed: int
    origin: LocalNed
    t: np.ndarray
    truth: np.ndarray  # (n, 3) AUV north, east, down
    events: list
    outlier_seqs: set = field(default_factory=set)
    fixes_sent: int = 0
    pings: int = 0


def simulate(cfg: ScenarioConfig, seed: int) -> SimLog:
    """Phase 1: run the truth and the sensors; collect the AUV's incoming messages in time order."""
    rng = np.random.default_rng(seed)
    origin = LocalNed(cfg.origin.lat_deg, cfg.origin.lon_deg)
    fp = cfg.filter_params()
    auv = AuvKinematics(cfg, rng, fp)
    gps = GpsCompass(cfg.gnss_params(), origin)
    usbl = SeatracUsbl(cfg.usbl_params())
    depth = DepthSensor(cfg.depth_params())
    ahrs = Ahrs(cfg.ahrs_params())
    phase = rng.uniform(0, 2 * math.pi)
    r_gps, r_usbl, r_dep, r_ahrs = (np.random.default_rng(s) for s in rng.integers(0, 2**63, size=4))
    dt, delay = cfg.dt_s, cfg.link_delay_s
    cmd_period = 1.0 / fp.rate_hz
    next_cmd = 0.0
    n_steps = int(round(cfg.duration_s / dt)) + 1
    ts = np.empty(n_steps)
    tr = np.empty((n_steps, 3))
    events: list = []
    seq = 0
    outliers: set = set()
    fixes = 0
    last = n_steps
    for i in range(n_steps):
        t = i * dt
        if i:
            auv.step(t, dt, rng)
        ta = auv.truth(t)
        tu = usv_truth(cfg, t, phase)
        ts[i] = t
        tr[i] = (ta.north, ta.east, ta.down)
        out = gps.sample(t, tu, r_gps)
        if out:
            for m in out:
                events.append((t + delay, seq, "gps" if m.__class__.__name__ == "GnssFix" else "heading", m))
                seq += 1
        f = usbl.sample(t, PairTruth(tu, ta), r_usbl)
        if f is not None:
            if usbl.last_outlier:
                outliers.add(seq)
            events.append((f.stamp + delay, seq, "usbl", f))
            seq += 1
            fixes += 1
        m = depth.sample(t, ta, r_dep)
        if m is not None:
            events.append((t, seq, "depth", m))
            seq += 1
        m = ahrs.sample(t, ta, r_ahrs)
        if m is not None:
            events.append((t, seq, "attitude", m))
            seq += 1
        if t + 1e-9 >= next_cmd:
            next_cmd += cmd_period
            events.append((t, seq, "command", RcCommand(t, "auv", ch4_pwm_us=auv.yaw_pwm, ch5_pwm_us=auv.pwm)))
            seq += 1
        if t >= auv.done_t + cfg.auv.drift_after_s:
            last = i + 1
            break
    events.sort(key=lambda ev: (ev[0], ev[1]))
    return SimLog(cfg, seed, origin, ts[:last], tr[:last], events, outliers, fixes, usbl.pings)


# ------------------------------------------------------------------------------------ phase 2
@dataclass
class NavRun:
    """One run's navigation results (arrays, SI units, NED) and its metrics."""

    seed: int
    t_truth: np.ndarray
    truth: np.ndarray
    raw_t: np.ndarray  # the AUV epoch of each raw USBL position
    raw: np.ndarray  # (k, 3)
    raw_outlier: np.ndarray  # bool: the simulator made it a multipath outlier (scoring only)
    raw_fused: np.ndarray  # bool: the filter fused it
    est_t: np.ndarray
    est: np.ndarray  # (m, 3)
    est_std: np.ndarray  # (m,) sqrt(P_nn + P_ee)
    jumps: list  # (fix epoch, |change of the estimate| [m], d2, fused, outlier, seq, std after)
    nav_rejected: dict
    filter_stats: dict
    metrics: dict = field(default_factory=dict)


def _truth_at(log: SimLog, t: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(t, log.t, log.truth[:, k]) for k in range(3)], -1)


def navigate_log(log: SimLog, skip: frozenset = frozenset()) -> NavRun:
    """Phase 2: the AUV's navigation over the deliveries (the fixes whose seq is in ``skip`` never arrive)."""
    cfg = log.cfg
    fp = cfg.filter_params()
    nav = UsblNavigator(log.origin, cfg.usbl_nav_params())
    filt = AuvPositionFilter(fp)
    period = 1.0 / fp.rate_hz
    t_end = float(log.t[-1])
    raw_t, raw, raw_out, raw_fused, jumps = [], [], [], [], []
    est_t, est, est_std = [], [], []
    ev = log.events
    i, n_ev = 0, len(ev)
    k = 0
    while True:
        tk = k * period
        if tk > t_end + 1e-9:
            break
        while i < n_ev and ev[i][0] <= tk + 1e-9:
            _, seq, kind, msg = ev[i]
            i += 1
            if kind == "gps":
                nav.on_gps(msg)
            elif kind == "heading":
                nav.on_heading(msg)
            elif kind == "depth":
                nav.on_depth(msg)
                filt.on_depth(msg)
            elif kind == "attitude":
                filt.on_attitude(msg)
            elif kind == "command":
                filt.on_command(msg)
            elif kind == "usbl" and seq not in skip:
                pos = nav.on_fix(msg)
                if pos is None:
                    continue
                before = (filt.x[0], filt.x[1]) if filt.initialized else None
                fused = filt.on_usbl(pos)
                after = (filt.x[0], filt.x[1])
                jump = math.hypot(after[0] - before[0], after[1] - before[1]) if before is not None else 0.0
                raw_t.append(pos.stamp)
                raw.append((pos.north, pos.east, pos.down))
                raw_out.append(seq in log.outlier_seqs)
                raw_fused.append(bool(fused))
                jumps.append((pos.stamp, jump, filt.last_d2, bool(fused), seq in log.outlier_seqs, seq,
                              filt.horizontal_std_m))
        o = filt.step(tk)
        if o is not None:
            est_t.append(tk)
            est.append((o.north, o.east, o.down))
            est_std.append(filt.horizontal_std_m)
        k += 1
    run = NavRun(log.seed, log.t, log.truth, np.array(raw_t), np.array(raw).reshape(-1, 3), np.array(raw_out, bool),
                 np.array(raw_fused, bool), np.array(est_t), np.array(est).reshape(-1, 3), np.array(est_std), jumps,
                 dict(nav.rejected), dict(filt.stats))
    run.metrics = _metrics(log, run, nav, filt)
    return run


def _hrmse(a: np.ndarray, b: np.ndarray) -> float:
    if len(a) == 0:
        return math.nan
    d = a[:, :2] - b[:, :2]
    return float(np.sqrt(np.mean(np.sum(d * d, axis=1))))


def _metrics(log: SimLog, run: NavRun, nav: UsblNavigator, filt: AuvPositionFilter) -> dict:
    tr_raw = _truth_at(log, run.raw_t) if len(run.raw_t) else np.zeros((0, 3))
    m: dict = {}
    m["usbl_rmse_m"] = _hrmse(run.raw, tr_raw)
    inl = ~run.raw_outlier
    m["usbl_rmse_inliers_m"] = _hrmse(run.raw[inl], tr_raw[inl])
    if len(run.raw_t):
        sel = run.est_t >= run.raw_t[0]
        m["ekf_rmse_m"] = _hrmse(run.est[sel], _truth_at(log, run.est_t[sel]))
        m["ekf_depth_rmse_m"] = float(np.sqrt(np.mean((run.est[sel, 2] - _truth_at(log, run.est_t[sel])[:, 2]) ** 2)))
    else:
        m["ekf_rmse_m"] = m["ekf_depth_rmse_m"] = math.nan
    m["ratio"] = m["ekf_rmse_m"] / m["usbl_rmse_m"] if m["usbl_rmse_m"] > 0 else math.nan
    m["ratio_inliers"] = m["ekf_rmse_m"] / m["usbl_rmse_inliers_m"] if m["usbl_rmse_inliers_m"] > 0 else math.nan
    m["pings"] = log.pings
    m["fixes_received"] = log.fixes_sent
    m["fixes_used"] = int(filt.stats.get("fixes_used", 0))
    m["outliers_rejected"] = int(filt.stats.get("outliers_rejected", 0))
    m["outliers_injected"] = len(log.outlier_seqs)
    m["outliers_fused"] = int(np.sum(run.raw_outlier & run.raw_fused))
    m["invalid_rejected"] = int(sum(nav.rejected.values()) + sum(v for k, v in filt.stats.items() if k.startswith(
        ("usbl_", "command_", "attitude_", "depth_invalid", "depth_out", "step_"))))
    m["max_jump_m"] = max((j[1] for j in run.jumps), default=0.0)
    m["n_raw"] = int(len(run.raw_t))
    m["n_raw_inliers"] = int(np.sum(inl))
    m["n_est"] = int(np.sum(run.est_t >= run.raw_t[0])) if len(run.raw_t) else 0
    m["duration_s"] = float(log.t[-1])
    return m


def outlier_effects(log: SimLog, base: NavRun | None = None) -> list[tuple[int, float]]:
    """For each injected outlier: the largest horizontal difference [m] it makes to the estimate over
    the rest of the run (the run with it vs the same run where it never arrived)."""
    base = base or navigate_log(log)
    out = []
    for seq in sorted(log.outlier_seqs):
        alt = navigate_log(log, frozenset({seq}))
        # compare at the times both runs have an estimate (without the fix the filter may start later)
        common, ia, ib = np.intersect1d(np.round(base.est_t, 6), np.round(alt.est_t, 6), return_indices=True)
        d = base.est[ia, :2] - alt.est[ib, :2]
        out.append((seq, float(np.max(np.hypot(d[:, 0], d[:, 1]))) if len(common) else 0.0))
    return out


def run_scenario(cfg: ScenarioConfig, seed: int, effects: bool = True) -> NavRun:
    """Both phases, plus (``effects``) the outlier counterfactuals in ``metrics['outlier_max_effect_m']``."""
    log = simulate(cfg, seed)
    run = navigate_log(log)
    if effects:
        eff = outlier_effects(log, run)
        run.metrics["outlier_max_effect_m"] = max((e for _, e in eff), default=0.0)
    return run


def outage_metrics(run: NavRun, t0: float, t1: float, n_first: int = 3) -> dict:
    """Uncertainty at the start and end of a USBL outage [t0, t1) and the jumps of the first fixes after it."""
    def std_at(t):
        return float(np.interp(t, run.est_t, run.est_std))

    after = [j for j in run.jumps if j[0] >= t1][:n_first]
    return {"std_start_m": std_at(t0), "std_end_m": std_at(t1),
            "first_jumps_m": [j[1] for j in after], "max_first_jump_m": max((j[1] for j in after), default=math.nan)}
