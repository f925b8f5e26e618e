"""Lock-step co-simulation of the co-operative mission (paper Sections 3.2.3, 4.2-4.3, Figs 9, 12-19).

One fixed step ``dt`` (scenario ``time.dt_s``, 0.05 s) advances, in this order:

1. both vehicles with the actuator commands their buses hold (USV: /Joy_u, /Joy_r through the
   waterjets, `vehicles.usv.Usv`, Table 2 with the DP neutral of `sim.usv_follow`; AUV:
   /rc_channel3..5 through ArduSub mixing and the T200s, `vehicles.auv.Auv`), in the scenario's
   current (and wind for the USV);
2. every sensor at its own rate and its own sample times inside the step (MRS1000 50 telegrams/s,
   Micron one beam per ping, GPS-compass 10 Hz, SeaTrac USBL ~1 Hz, depth and AHRS 10 Hz), each
   publishing on its vehicle's bus (the USBL head is on the USV: /usbl_fix crosses the link);
3. the inter-vehicle link (`stack.bus.Link`: delay, loss, outages) delivers what is due;
4. ground-station events (abort / hold / resume, manual joystick periods);
5. both stacks (`stack.nodes`) step the nodes that are due.

Every random draw comes from Generators spawned from the seed in a fixed order, so a run is
reproducible from (scenario, seed). `run_mission(scenario, seed, log=..., record=...)` returns a
`MissionResult` whose ``summary`` holds the keys of summary.json; logging (MCAP) and figures
are optional, so campaigns can skip them.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..errors import ConfigError
from ..messages import Command, JoystickCommand, Obstacle, Odometry, Target
from ..stack.bus import AUV_TO_USV, USV_TO_AUV, Link, LinkParams, LocalBus
from ..stack.nodes import build_auv_stack, build_usv_stack, coverage_waypoints, origin_of
from .scenario import Scenario

__all__ = ["MissionRunner", "MissionResult", "run_mission", "SUMMARY_KEYS", "build_world"]

SUMMARY_KEYS = ("scenario", "seed", "outcome", "target_detected", "target_true_ned", "target_estimated_ned",
                "target_error_m", "auv_detect_time_s", "usv_arrival_time_s", "usv_final_distance_m",
                "auv_cte_rms_m", "usv_cte_rms_m", "min_obstacle_clearance_m", "messages_lost", "sim_time_s",
                "wall_time_s", "realtime_factor")

#: The exchange topics of this simulator (paper Fig 12 plus the USBL fix, which the X150 head on
#: the USV outputs and the AUV's navigation uses; and the /target hand-shake).
EXCHANGE_USV_TO_AUV = USV_TO_AUV + ("/usbl_fix",)
EXCHANGE_AUV_TO_USV = AUV_TO_USV

RECORD_PERIOD_S = 0.1
_WARM = False  # the numba kernels are loaded (MissionRunner._warm_kernels)


@dataclass
class MissionResult:
    summary: dict
    series: dict[str, np.ndarray]
    events: dict[str, Any] = field(default_factory=dict)


def build_world(scenario: Scenario):
    """The scene the sonar and the LiDAR see (sensors.world): targets and obstacles of the scenario."""
    from ..sensors.world import Box, Buoy, Cylinder, Sphere, World

    b = scenario.environment.bottom
    solids = []
    for i, t in enumerate(scenario.targets):
        if t.kind == "buoy":
            solids.append(Buoy(t.north_m, t.east_m, float_radius_m=t.radius_m, name=f"target{i}"))
        else:
            solids.append(Sphere(t.north_m, t.east_m, t.down_m, t.radius_m, name=f"target{i}"))
    for i, o in enumerate(scenario.obstacles):
        if o.kind == "boat":
            draft = 0.5
            solids.append(Box(o.north_m, o.east_m, (draft - o.height_m) / 2.0, o.length_m / 2, o.width_m / 2,
                              (o.height_m + draft) / 2.0, math.radians(o.heading_deg), name=f"obstacle{i}"))
        else:
            solids.append(Cylinder(o.north_m, o.east_m, o.radius_m, -o.height_m, b.depth_m + 1.0, name=f"obstacle{i}"))
    return World(depth_m=b.depth_m, slope_north=b.slope_north, slope_east=b.slope_east, solids=tuple(solids))


def true_obstacles(scenario: Scenario) -> list[Obstacle]:
    """Axis-aligned true obstacle boxes (a yawed boat by its bounding box: conservative clearance)."""
    out = []
    for i, o in enumerate(scenario.obstacles):
        if o.kind == "boat":
            h = math.radians(o.heading_deg)
            hn = abs(math.cos(h)) * o.length_m / 2 + abs(math.sin(h)) * o.width_m / 2
            he = abs(math.sin(h)) * o.length_m / 2 + abs(math.cos(h)) * o.width_m / 2
        else:
            hn = he = o.radius_m
        out.append(Obstacle(0.0, "ned", o.north_m, o.east_m, hn, he, i + 1))
    return out


def _build(cls, ctor, overrides: dict, where: str):
    try:
        return getattr(cls, ctor)(**overrides) if ctor else cls(**overrides)
    except ConfigError as exc:
        raise ConfigError(f"scenario.sensors.{where}: {exc}") from None
    except TypeError as exc:
        raise ConfigError(f"scenario.sensors.{where}: {exc}") from None


def _tuplify(d: dict) -> dict:
    return {k: (tuple(tuple(a) if isinstance(a, list) else a for a in v) if isinstance(v, list) else v)
            for k, v in d.items()}


class MissionRunner:
    """The co-simulation (module docstring). ``run()`` -> MissionResult; ``step()`` one dt."""

    def __init__(self, scenario: Scenario, seed: int | None = None, *, logger=None, record: bool = True) -> None:
        from ..sensors.ahrs import Ahrs, AhrsParams
        from ..sensors.depth import DepthParams, DepthSensor
        from ..sensors.gnss import GnssParams, GpsCompass
        from ..sensors.lidar import Mrs1000, Mrs1000Params
        from ..sensors.sonar import MicronParams, MicronSonar
        from ..sensors.usbl import SeatracParams, SeatracUsbl
        from ..vehicles.auv import Auv, AuvParams
        from ..vehicles.environment import Current, Wind
        from ..vehicles.usv import Usv
        from .usv_follow import neutral_usv_params

        self.scenario = sc = scenario
        self.seed = int(sc.seed if seed is None else seed)
        self.dt = sc.time.dt_s
        ss = np.random.SeedSequence(self.seed)
        names = ("start", "sonar", "lidar", "gnss", "usbl", "depth", "ahrs", "link")
        self.rng = dict(zip(names, (np.random.default_rng(s) for s in ss.spawn(len(names)))))
        self.origin = origin_of(sc)
        env = sc.environment
        self.current = Current(env.current.speed_mps, env.current.toward_deg)
        self.wind = Wind(env.wind.speed_mps, env.wind.from_deg)
        self.vc = self.current.ned
        self.world = build_world(sc)
        self.world.scatterers  # build the sonar's patches once (cached)
        # vehicles with the paper's random initial pose
        r = self.rng["start"]
        us, uj = sc.usv.start, sc.usv.start_jitter
        self.usv = Usv(params=neutral_usv_params(), dt=self.dt, current=self.current, wind=self.wind)
        ang = r.uniform(0, 2 * math.pi)
        rad = uj.position_m * math.sqrt(r.uniform())
        self.usv.reset(north=us.north_m + rad * math.cos(ang), east=us.east_m + rad * math.sin(ang),
                       psi=math.radians(us.heading_deg + r.uniform(-uj.yaw_deg, uj.yaw_deg)))
        a_s, aj = sc.auv.start, sc.auv.start_jitter
        self.auv = Auv(AuvParams.bluerov2(), dt=self.dt, current=self.current)
        ang = r.uniform(0, 2 * math.pi)
        rad = aj.position_m * math.sqrt(r.uniform())
        self.auv.reset(north=a_s.north_m + rad * math.cos(ang), east=a_s.east_m + rad * math.sin(ang),
                       down=a_s.depth_m, psi=math.radians(a_s.yaw_deg + r.uniform(-aj.yaw_deg, aj.yaw_deg)))
        # sensors
        s = sc.sensors
        self.sonar = MicronSonar(_build(MicronParams, None, _tuplify(s.sonar), "sonar"))
        self.lidar = Mrs1000(_build(Mrs1000Params, None, _tuplify(s.lidar), "lidar"))
        self.gnss = GpsCompass(_build(GnssParams, "rtk", _tuplify(s.gnss), "gnss"), self.origin)
        self.usbl = SeatracUsbl(_build(SeatracParams, "x150", _tuplify(s.usbl), "usbl"))
        self.depth = DepthSensor(_build(DepthParams, "bar30", _tuplify(s.depth), "depth"))
        self.ahrs = Ahrs(_build(AhrsParams, "pixhawk", _tuplify(s.ahrs), "ahrs"))
        # buses, link, stacks
        self.usv_bus = LocalBus("usv")
        self.auv_bus = LocalBus("auv")
        lk = sc.link
        self.link = Link(self.usv_bus, self.auv_bus,
                         LinkParams(lk.delay_s, lk.jitter_s, lk.loss, tuple((o.start_s, o.end_s) for o in lk.outages)),
                         self.rng["link"], EXCHANGE_USV_TO_AUV, EXCHANGE_AUV_TO_USV)
        self.logger = logger
        if logger is not None:
            self.usv_bus.tap(logger.on_bus_message)
            self.auv_bus.tap(logger.on_bus_message)
        self.usv_stack = build_usv_stack(sc, self.usv_bus)
        self.auv_stack = build_auv_stack(sc, self.auv_bus)
        self.coverage = coverage_waypoints(sc)
        self.t = 0.0
        self.k = 0
        self._events = sorted(sc.events, key=lambda e: e.t_s)
        self._ev_i = 0
        self._manual: list[tuple[float, float, float, float]] = []  # (t0, t1, joy_u, joy_r)
        self._next_manual = 0.0
        self.done = False
        self.outcome = "timeout"
        self._end_at = math.inf
        self._arrived_at = math.nan
        self.record = record
        self._rec: dict[str, list] = {k: [] for k in REC_KEYS}
        self._next_rec = 0.0
        self._ref_los = self._make_ref_los()
        self.detections: list[tuple[float, float, float]] = []
        self.obstacles_seen: dict = {}
        self.active_paths: list[np.ndarray] = []
        self.auv_bus.subscribe("/sonar_detections", Target, lambda tp, m: self.detections.append((m.stamp, m.north, m.east)))
        from collections import deque

        self._beams: deque = deque(maxlen=120)
        self.sonar_snapshot = None
        self.lidar_snapshot = None
        self.auv_bus.subscribe("/sonar_beam", None, lambda tp, m: self._beams.append((m.bearing, m.ranges_m, m.intensities)))
        self.auv_bus.subscribe("/sonar_target", None, self._on_sonar_target)
        self.usv_bus.subscribe("/obstacles", None, self._on_obstacles)
        self.usv_bus.subscribe("/usv/active_path", None, lambda tp, m: self.active_paths.append(np.asarray(m.waypoints)))
        self._usv_prev = self._pose_usv()
        self._auv_prev = self._pose_auv()
        self.wall_time_s = 0.0
        self._warm_kernels()

    def _warm_kernels(self) -> None:
        """Load the sensors' and the perception's numba kernels now (from the on-disk cache, once per
        process and signature) rather than at their first use in the middle of the mission.

        Runs the real code paths on the start poses with a throwaway Generator and discards the
        outputs: no seeded Generator, sensor, bus or stack state is touched.
        """
        global _WARM
        if _WARM:
            return
        _WARM = True
        from ..messages import SonarBeam
        from ..perception.lidar import lidar_obstacles, lidar_targets
        from ..perception.sonar import SonarDetector

        g = np.random.default_rng(0)
        up, ap = self._pose_usv(), self._pose_auv()
        lid = self.lidar
        scans = lid.telegrams(up, list(range(len(lid.params.layers_deg))), self.world, g)
        # the detection node's path: one telegram at a time, each with its own pose
        scans = [lid.telegrams(up, [i], self.world, g)[0] for i in range(len(scans))]
        node = self.usv_stack.node("lidar_detection")
        if getattr(node, "det", None) is None:  # remote stacks (sim.distributed): no perception here
            return
        for poses in ([up[:2] + up[3:]] * len(scans), [(up[0] + 0.1 * i, up[1], up[3]) for i in range(len(scans))]):
            lidar_targets(scans, poses, node.det.cfg, mount=node.det.mount)
            lidar_obstacles(scans, poses, node.det.cfg, mount=node.det.mount)
        son = self.sonar
        sd = SonarDetector(self.auv_stack.node("target_detection").det.cfg)
        bearings = son.params.bearings
        for b in list(bearings[:3]) + list(bearings[2::-1]):
            inten = son.ping(ap, float(b), self.world, g)
            sd.add(SonarBeam(stamp=0.0, frame_id=son.params.frame_id, bearing=float(b), ranges_m=son._r.copy(),
                             intensities=inten, range_max_m=son.params.range_m), (ap[0], ap[1], ap[3]))
        # the AUV filter's kernels, through its public inputs on a throwaway filter
        from ..navigation.ekf import AuvPositionFilter

        filt = AuvPositionFilter(self.auv_stack.node("navigation").filt.params)
        cov = np.diag([1.0, 1.0, 1.0, 0.1, 0.1, 0.1])
        for tf in (0.0, 0.1):
            filt.on_usbl(Odometry(tf, "ned", ap[0], ap[1], ap[2], covariance=cov))
        filt.step(0.2)
        filt.on_usbl(Odometry(0.25, "ned", ap[0], ap[1], ap[2], covariance=cov))
        filt.step(0.3)

    # ------------------------------------------------------------------ helpers
    def _make_ref_los(self):
        from ..guidance.los import LineOfSight

        sc = self.scenario
        return LineOfSight(self.coverage, sc.auv.lookahead_m, sc.auv.acceptance_radius_m)

    def _on_sonar_target(self, topic, msg) -> None:
        if self.sonar_snapshot is None:
            sw = getattr(self.auv_stack.node("target_detection"), "last_sweep", None)
            if sw is not None:
                n = len(sw.bearings)
                beams = list(self._beams)
                self.sonar_snapshot = {"sweep": sw, "beams": beams[-(n + 1):-1] if len(beams) > n else beams}

    def _on_obstacles(self, topic, msg) -> None:
        if self.lidar_snapshot is None and msg.obstacles and self.usv_mission.state.value == "TRANSIT":
            self.lidar_snapshot = getattr(self.usv_stack.node("lidar_detection"), "last_frame", None)
        for o in msg.obstacles:
            self.obstacles_seen[(round(o.north, 0), round(o.east, 0))] = o

    def _pose_usv(self) -> tuple[float, float, float, float]:
        x = self.usv._X
        return (float(x[0, 0]), float(x[1, 0]), 0.0, float(x[2, 0]))

    def _pose_auv(self) -> tuple[float, float, float, float]:
        x = self.auv._X
        return (float(x[0, 0]), float(x[1, 0]), float(x[2, 0]), float(x[5, 0]))

    def _truths(self, t: float):
        from ..sensors.truth import PairTruth, VehicleTruth

        vn, ve = float(self.vc[0]), float(self.vc[1])
        x = self.usv._X[:, 0]
        c, s = math.cos(x[2]), math.sin(x[2])
        ut = VehicleTruth(t, float(x[0]), float(x[1]), 0.0, 0.0, 0.0, float(x[2]),
                          float(x[3] + c * vn + s * ve), float(x[4] - s * vn + c * ve), 0.0, 0.0, 0.0, float(x[5]))
        y = self.auv._X[:, 0]
        c, s = math.cos(y[5]), math.sin(y[5])
        at = VehicleTruth(t, float(y[0]), float(y[1]), float(y[2]), float(y[3]), float(y[4]), float(y[5]),
                          float(y[6] + c * vn + s * ve), float(y[7] - s * vn + c * ve), float(y[8]),
                          float(y[9]), float(y[10]), float(y[11]))
        return ut, at, PairTruth(ut, at)

    @staticmethod
    def _interp(a, b, w):
        dy = (b[3] - a[3] + math.pi) % (2 * math.pi) - math.pi
        return (a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2]), a[3] + w * dy)

    # ------------------------------------------------------------------ one step
    def step(self) -> None:
        dt, t0 = self.dt, self.t
        ub, ab = self.usv_bus.latest, self.auv_bus.latest
        j = ub.get("/Joy_u")
        self.usv.step(j.joy_u, j.joy_r) if j is not None else self.usv.step(0.0, 0.0)
        rc3, rc4, rc5 = ab.get("/rc_channel3"), ab.get("/rc_channel4"), ab.get("/rc_channel5")
        self.auv.step_rc(rc3.ch3_pwm_us if rc3 else 1500, rc4.ch4_pwm_us if rc4 else 1500,
                         rc5.ch5_pwm_us if rc5 else 1500, 1500)
        self.k += 1
        t = self.t = self.k * dt
        up, ap = self._pose_usv(), self._pose_auv()
        world = self.world
        # sensors at their own times inside (t0, t]
        son, rs = self.sonar, self.rng["sonar"]
        pub_a, pub_u = self.auv_bus.publish, self.usv_bus.publish
        while son.next_time <= t + 1e-9:
            ts = son.next_time
            beam = son.sample(ts, self._interp(self._auv_prev, ap, (ts - t0) / dt), world, rs)
            if beam is None:
                break
            pub_a("/sonar_beam", beam)
        lid, rl = self.lidar, self.rng["lidar"]
        while lid.next_time <= t + 1e-9:
            ts = lid.next_time
            scan = lid.sample(ts, self._interp(self._usv_prev, up, (ts - t0) / dt), world, rl)
            if scan is None:
                break
            pub_u("/lidar_scan", scan)
        ut, at, pair = self._truths(t)
        out = self.gnss.sample(t, ut, self.rng["gnss"])
        if out:
            pub_u("/usv_gps", out[0])
            pub_u("/usv_heading", out[1])
        fix = self.usbl.sample(t, pair, self.rng["usbl"])
        if fix is not None:
            pub_u("/usbl_fix", fix)
        d = self.depth.sample(t, at, self.rng["depth"])
        if d is not None:
            pub_a("/depth", d)
        att = self.ahrs.sample(t, at, self.rng["ahrs"])
        if att is not None:
            pub_a("/attitude", att)
        self._usv_prev, self._auv_prev = up, ap
        # link, ground station, stacks
        self.link.advance(t)
        self._ground_station(t)
        self.usv_stack.spin(t)
        self.auv_stack.spin(t)
        if self.logger is not None:
            self.logger.on_truth(t, ut, at)
        if self.record and t + 1e-9 >= self._next_rec:
            self._next_rec += RECORD_PERIOD_S
            self._record(t, ut, at)
        self._check_end(t)

    def _ground_station(self, t: float) -> None:
        evs = self._events
        while self._ev_i < len(evs) and evs[self._ev_i].t_s <= t + 1e-9:
            ev = evs[self._ev_i]
            self._ev_i += 1
            if ev.command is not None:
                for who, bus in (("usv", self.usv_bus), ("auv", self.auv_bus)):
                    if ev.vehicle in (who, "all"):
                        bus.publish("/command", Command(t, "gcs", ev.vehicle, ev.command))
            else:
                m = ev.manual
                self._manual.append((ev.t_s, ev.t_s + m.duration_s, m.joy_u, m.joy_r))
        if self._manual and t + 1e-9 >= self._next_manual:
            self._next_manual = t + 0.1
            for a, b, ju, jr in self._manual:
                if a <= t < b:
                    self.usv_bus.publish("/manual_joy", JoystickCommand(t, "usv/joystick", ju, jr))

    # ------------------------------------------------------------------ termination
    @property
    def usv_mission(self):
        return self.usv_stack.node("mission").mission

    @property
    def auv_mission(self):
        return self.auv_stack.node("mission").mission

    def _check_end(self, t: float) -> None:
        sc = self.scenario
        um, am = self.usv_mission, self.auv_mission
        if t >= sc.time.max_duration_s - 1e-9:
            self.done = True
            return
        if math.isfinite(self._end_at):
            if t >= self._end_at - 1e-9:
                self.done = True
            return
        us, as_ = um.state.value, am.state.value
        if us == "ABORTED" and as_ == "ABORTED":
            self.outcome = "aborted"
            self._end_at = t + sc.time.hold_s
        elif us == "DP_STANDOFF":
            self.outcome = "target_reached"
            self._end_at = t + sc.time.hold_s
        elif as_ == "NO_TARGET":
            self.outcome = "no_target"
            self._end_at = t + sc.time.hold_s

    # ------------------------------------------------------------------ recording
    def _record(self, t: float, ut, at) -> None:
        R = self._rec
        ul, al = self.usv_bus.latest, self.auv_bus.latest
        uo, ao = ul.get("/usv/odometry"), al.get("/odometry")
        ug, ag = ul.get("/usv/guidance_status"), al.get("/auv/guidance_status")
        joy, rc = ul.get("/Joy_u"), al.get("/rc_channel3")
        nan = math.nan
        ref = self._ref_los.update((at.north, at.east, at.down), RECORD_PERIOD_S) if not self._ref_los.finished else None
        row = (t, ut.north, ut.east, ut.yaw, ut.u, at.north, at.east, at.down, at.yaw,
               uo.north if uo else nan, uo.east if uo else nan, uo.yaw if uo else nan,
               ao.north if ao else nan, ao.east if ao else nan, ao.down if ao else nan, ao.yaw if ao else nan,
               ug.heading_cmd if ug and ug.stamp > t - 0.25 else nan, ug.cross_track_error if ug and ug.stamp > t - 0.25 else nan,
               ag.heading_cmd if ag and ag.stamp > t - 0.25 else nan, ag.cross_track_error if ag and ag.stamp > t - 0.25 else nan,
               ref.cross_track_error if ref is not None and self.auv_mission.state.value == "COVERAGE" else nan,
               joy.joy_u if joy else nan, joy.joy_r if joy else nan,
               rc.ch3_pwm_us if rc else 1500, rc.ch4_pwm_us if rc else 1500, rc.ch5_pwm_us if rc else 1500,
               USV_CODES[self.usv_mission.state.value], AUV_CODES[self.auv_mission.state.value])
        for k, v in zip(REC_KEYS, row):
            R[k].append(v)

    # ------------------------------------------------------------------ run
    def run(self, progress: Callable[["MissionRunner"], None] | None = None, progress_every_s: float = 1.0) -> MissionResult:
        t_wall = _time.perf_counter()
        next_p = 0.0
        while not self.done:
            self.step()
            if progress is not None and self.t >= next_p:
                next_p += progress_every_s
                progress(self)
        self.wall_time_s = _time.perf_counter() - t_wall
        if progress is not None:
            progress(self)
        return self.result()

    def result(self) -> MissionResult:
        from ..guidance.avoidance import hull_clearance
        from .usv_follow import USV_HALF_WIDTH_M, USV_LENGTH_M

        sc = self.scenario
        um, am = self.usv_mission, self.auv_mission
        ser = {k: np.asarray(v, dtype=float) for k, v in self._rec.items()}
        est = am.target
        true = [(t.north_m, t.east_m, t.down_m) for t in sc.targets]
        tt = te = None
        err = math.nan
        if est is not None:
            te = (est.north, est.east, est.down)
            if true:
                k = int(np.argmin([math.hypot(a[0] - est.north, a[1] - est.east) for a in true]))
                tt = true[k]
                err = math.hypot(tt[0] - est.north, tt[1] - est.east)
        elif true:
            tt = true[0]
        ux, uy = float(self.usv._X[0, 0]), float(self.usv._X[1, 0])
        fin = math.hypot(ux - um.standoff[0], uy - um.standoff[1]) if um.standoff is not None else math.nan
        cte_a = ser.get("auv_cte_true", np.zeros(0))
        cte_a = cte_a[np.isfinite(cte_a)]
        usv_tr = ser["usv_state"] == USV_CODES["TRANSIT"] if len(ser["t"]) else np.zeros(0, bool)
        cte_u = ser["usv_cte"][usv_tr] if len(ser["t"]) else np.zeros(0)
        cte_u = cte_u[np.isfinite(cte_u)]
        obs = true_obstacles(sc)
        clear = math.nan
        if obs and len(ser["t"]):
            clear = min(hull_clearance(ser["usv_n"], ser["usv_e"], ser["usv_psi"], o, USV_LENGTH_M, USV_HALF_WIDTH_M)
                        for o in obs)
        sim_t = self.t
        wall = self.wall_time_s
        st = self.link.stats
        summary = {
            "scenario": sc.name,
            "seed": self.seed,
            "outcome": self.outcome,
            "target_detected": est is not None,
            "target_true_ned": list(tt) if tt is not None else None,
            "target_estimated_ned": list(te) if te is not None else None,
            "target_error_m": err,
            "auv_detect_time_s": am.detect_time,
            "usv_arrival_time_s": um.arrival_time,
            "usv_final_distance_m": fin,
            "auv_cte_rms_m": float(np.sqrt(np.mean(cte_a ** 2))) if cte_a.size else math.nan,
            "usv_cte_rms_m": float(np.sqrt(np.mean(cte_u ** 2))) if cte_u.size else math.nan,
            "min_obstacle_clearance_m": clear,
            "messages_lost": st.lost,
            "sim_time_s": sim_t,
            "wall_time_s": wall,
            "realtime_factor": sim_t / wall if wall > 0 else math.nan,
            # beyond the list
            "expected_outcome": sc.expect.outcome,
            "usv_standoff_ned": list(um.standoff) if um.standoff is not None else None,
            "usv_on_station": bool(fin <= sc.usv.arrival_tolerance_m) if math.isfinite(fin) else False,
            "usv_final_state": um.state.value,
            "auv_final_state": am.state.value,
            "target_sends": am.sends,
            "target_acked": am.acked,
            "usv_replans": um.replans,
            "avoidance_replans": self.usv_stack.node("guidance").replans,
            "messages_sent_link": st.sent,
            "messages_delivered_link": st.delivered,
            "sonar_sweeps": self.auv_stack.node("target_detection").sweeps,
            "usbl_fixes_used": int(self.auv_stack.node("navigation").filt.stats.get("fixes_used", 0)),
            "transitions_usv": [list(x) for x in um.transitions],
            "transitions_auv": [list(x) for x in am.transitions],
        }
        lid = self.lidar_snapshot or getattr(self.usv_stack.node("lidar_detection"), "last_frame", None)
        events = {"sonar_snapshot": self.sonar_snapshot, "lidar_snapshot": lid, "auv_depth_cmd": sc.auv.depth_m,
                  "coverage": self.coverage, "detections": np.asarray(self.detections, dtype=float).reshape(-1, 3),
                  "obstacles_seen": list(self.obstacles_seen.values()), "active_paths": self.active_paths,
                  "usv_path": um.path, "true_obstacles": obs, "true_targets": true, "world": self.world}
        return MissionResult(summary, ser, events)


REC_KEYS = ("t", "usv_n", "usv_e", "usv_psi", "usv_u", "auv_n", "auv_e", "auv_d", "auv_psi",
            "usv_est_n", "usv_est_e", "usv_est_psi", "auv_est_n", "auv_est_e", "auv_est_d", "auv_est_psi",
            "usv_psi_cmd", "usv_cte", "auv_psi_cmd", "auv_cte", "auv_cte_true", "joy_u", "joy_r",
            "rc3", "rc4", "rc5", "usv_state", "auv_state")
USV_CODES = {"DP_WAIT": 0, "TRANSIT": 1, "DP_STANDOFF": 2, "MANUAL": 3, "HOLD": 4, "ABORTED": 5}
AUV_CODES = {"IDLE": 0, "COVERAGE": 1, "TARGET_FOUND": 2, "NO_TARGET": 3, "HOLD": 4, "ABORTED": 5}


def run_mission(scenario: Scenario, seed: int | None = None, *, log=None, record: bool = True,
                progress=None) -> MissionResult:
    """Run one mission. log: an `io.mcap_log.McapLogger` (or None); progress(runner) called every sim second."""
    r = MissionRunner(scenario, seed, logger=log, record=record)
    return r.run(progress)
