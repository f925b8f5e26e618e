"""The vehicles' software stacks as Nodes on a Transport (paper Fig 13), and their executor.

Every module of Fig 13 is a `Node` (``stack.interfaces``): a name, typed input and output
topics, a period and a pure ``step(t, inputs) -> outputs``. Beyond the interface, a node may
list ``events``: topics whose EVERY message it needs (a sonar beam, a LiDAR telegram, a GPS
fix for interpolation), delivered to ``on_message(t, topic, msg) -> outputs`` as it arrives
(a ROS subscriber with a queue); ``period = 0`` means event-driven only.

`VehicleStack(transport, nodes)` runs them on any `Transport` (the LocalBus of the lock-step
simulator, or the Zenoh bus of the distributed runner): it subscribes to every input topic,
keeps the latest message per topic (depth 1) and ``spin(t)`` steps every node that is due, in
the order given, publishing their outputs.

Topics (the paper's names where it has them):

AUV: /sonar_beam -> [target_detection] -> /sonar_target (+ /sonar_detections per sweep);
/usbl_fix, /usv_gps, /usv_heading, /depth, /attitude, /rc_channel* -> [navigation] -> /odometry;
[path] -> /path_coverage; [mission] -> /target, /auv/mission_state; [guidance] ->
/auv/heading_cmd, /auv/guidance_status; [controller] -> /rc_channel3, /rc_channel4, /rc_channel5.

USV: /usv_gps, /usv_heading -> [navigation] -> /usv/odometry; /lidar_scan -> [lidar_detection]
-> /obstacles; [mission] -> /target_ack, /usv/mission_state, /usv/path, /usv/dp_setpoint;
[guidance, with avoidance] -> /usv/heading_cmd, /usv/guidance_status, /usv/active_path;
[controller] -> /Joy_u, /Joy_r.

Exchange topics (`bus.USV_TO_AUV`, `bus.AUV_TO_USV`): /usv_gps, /usv_heading, /usbl_fix,
/target_ack to the AUV; /target, /auv/mission_state to the USV.

`build_auv_stack(scenario, transport)` and `build_usv_stack(scenario, transport)` build one
vehicle each (the distributed runner runs them in separate processes).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..frames import ssa
from ..geodesy import LocalNed
from ..messages import (Attitude, Command, Depth, GnssFix, Heading, HeadingCommand, JoystickCommand, LidarScan,
                        MissionState, Obstacle, ObstacleList, Odometry, Path, RcCommand, SonarBeam, Target, TargetAck,
                        UsblFix)

__all__ = ["GuidanceStatus", "BaseNode", "VehicleStack", "build_auv_stack", "build_usv_stack", "AUV_TOPICS",
           "USV_TOPICS"]

EPS = 1e-9


@dataclass(slots=True)
class GuidanceStatus:
    """LOS state per guidance step (stack-internal; a candidate for messages.py).

    path_stamp: the stamp of the Path being followed (so the mission knows which path finished);
    cross_track_error e (Eq 22) [m], along_track [m], path_angle chi_p (Eq 20) [rad], leg index,
    finished: the Section 3.2.3 stop criterion on the last waypoint.
    """

    stamp: float
    frame_id: str
    path_stamp: float
    leg: int
    cross_track_error: float
    along_track: float
    path_angle: float
    heading_cmd: float
    finished: bool


class BaseNode:
    name: str = "node"
    inputs: Mapping[str, type] = {}
    outputs: Mapping[str, type] = {}
    events: tuple[str, ...] = ()
    period: float = 0.1
    offset: float = 0.0

    def step(self, t: float, inputs: Mapping[str, Any]) -> Mapping[str, Any]:
        return {}

    def on_message(self, t: float, topic: str, msg: Any) -> Mapping[str, Any] | None:
        return None


class VehicleStack:
    """Runs nodes on a Transport (module docstring). ``spin(t)`` once per simulation step."""

    def __init__(self, transport, nodes: list[BaseNode], name: str = "vehicle") -> None:
        self.transport = transport
        self.nodes = list(nodes)
        self.name = name
        self.latest: dict[str, Any] = {}
        self.now = 0.0
        self._next = [n.offset for n in self.nodes]
        self._in = [tuple(n.inputs) for n in self.nodes]
        topics: dict[str, type] = {}
        for n in self.nodes:
            for tp, ty in n.inputs.items():
                topics.setdefault(tp, ty)
        ev: dict[str, list[BaseNode]] = {}
        for n in self.nodes:
            for tp in n.events:
                ev.setdefault(tp, []).append(n)
                topics.setdefault(tp, n.inputs.get(tp))
        self._event_nodes = ev
        for tp, ty in topics.items():
            transport.subscribe(tp, ty, self._on)

    def _on(self, topic: str, msg: Any) -> None:
        self.latest[topic] = msg
        for node in self._event_nodes.get(topic, ()):
            out = node.on_message(self.now, topic, msg)
            if out:
                self._publish(out)

    def _publish(self, out: Mapping[str, Any]) -> None:
        pub = self.transport.publish
        for tp, m in out.items():
            if m is not None:
                pub(tp, m)

    def spin(self, t: float) -> None:
        self.now = t
        latest = self.latest
        for i, node in enumerate(self.nodes):
            if node.period <= 0 or t + EPS < self._next[i]:
                continue
            self._next[i] += node.period
            if self._next[i] <= t:
                self._next[i] = t + node.period
            out = node.step(t, {tp: latest.get(tp) for tp in self._in[i]})
            if out:
                self._publish(out)

    def node(self, name: str) -> BaseNode:
        for n in self.nodes:
            if n.name == name:
                return n
        raise KeyError(name)


# =========================================================================== AUV nodes
class AuvPathNode(BaseNode):
    """Publishes the coverage path (/path_coverage, Fig 13) at start and every 10 s (latched)."""

    name = "path"
    outputs = {"/path_coverage": Path}
    period = 10.0

    def __init__(self, waypoints: np.ndarray) -> None:
        self.waypoints = np.asarray(waypoints, dtype=float)

    def step(self, t, inputs):
        return {"/path_coverage": Path(0.0, "ned", self.waypoints)}


class SonarDetectionNode(BaseNode):
    """Target detection (Fig 13): Algorithm 1 per beam, Algorithm 2 + k-of-n per sweep (perception.sonar)."""

    name = "target_detection"
    inputs = {"/odometry": Odometry}
    outputs = {"/sonar_target": Target, "/sonar_detections": Target}
    events = ("/sonar_beam",)
    period = 0.0

    def __init__(self, cfg, mount_xy_frd=(0.0, 0.0), mount_yaw: float = 0.0) -> None:
        from ..perception.sonar import SonarDetector

        self.det = SonarDetector(cfg, mount_xy_frd=tuple(mount_xy_frd), mount_yaw=mount_yaw)
        self._odo: Odometry | None = None
        self.sweeps = 0

    def on_message(self, t, topic, msg):
        if topic == "/odometry":
            return None
        return self._beam(msg)

    def _beam(self, beam: SonarBeam):
        odo = self._latest_odo
        if odo is None:
            return None
        sweep = self.det.add(beam, (odo.north, odo.east, odo.yaw))
        if sweep is None:
            return None
        self.sweeps += 1
        self.last_sweep = sweep
        out = {}
        for tg in sweep.raw:
            self._pub.publish("/sonar_detections", tg)
        if sweep.targets:
            best = max(sweep.targets, key=lambda c: (c.confirmations, c.hits))
            out["/sonar_target"] = best
        return out


class AuvNavigationNode(BaseNode):
    """The paper's USBL chain (navigation.usbl_nav) feeding the AUV filter (navigation.ekf) -> /odometry."""

    name = "navigation"
    inputs = {}
    outputs = {"/odometry": Odometry}
    events = ("/usv_gps", "/usv_heading", "/depth", "/attitude", "/usbl_fix", "/rc_channel5")
    period = 0.1

    def __init__(self, origin: LocalNed, nav_params=None, filter_params=None) -> None:
        from ..navigation.ekf import AuvPositionFilter
        from ..navigation.usbl_nav import UsblNavigator

        self.nav = UsblNavigator(origin, nav_params)
        self.filt = AuvPositionFilter(filter_params)
        self.raw: list[Odometry] = []

    def on_message(self, t, topic, msg):
        if topic == "/usv_gps":
            self.nav.on_gps(msg)
        elif topic == "/usv_heading":
            self.nav.on_heading(msg)
        elif topic == "/depth":
            self.nav.on_depth(msg)
            self.filt.on_depth(msg)
        elif topic == "/attitude":
            self.filt.on_attitude(msg)
        elif topic == "/rc_channel5":
            self.filt.on_command(msg)
        elif topic == "/usbl_fix":
            pos = self.nav.on_fix(msg)
            if pos is not None:
                self.raw.append(pos)
                self.filt.on_usbl(pos)
        return None

    def step(self, t, inputs):
        o = self.filt.step(t)
        return {"/odometry": o} if o is not None else {}


class AuvMissionNode(BaseNode):
    """Fig 9, AUV side (mission.auv) on topics."""

    name = "mission"
    inputs = {"/sonar_target": Target, "/auv/guidance_status": GuidanceStatus, "/path_coverage": Path,
              "/target_ack": TargetAck, "/command": Command}
    outputs = {"/target": Target, "/auv/mission_state": MissionState}
    period = 0.1

    def __init__(self, mission) -> None:
        self.mission = mission
        self._last_sonar = None

    def step(self, t, inputs):
        gs = inputs["/auv/guidance_status"]
        path = inputs["/path_coverage"]
        st = inputs["/sonar_target"]
        conf = None
        if st is not None and st is not self._last_sonar:
            self._last_sonar = st
            conf = [st]
        finished = bool(gs is not None and gs.finished and path is not None and gs.path_stamp == path.stamp)
        d = self.mission.step(t, path_available=path is not None, path_finished=finished, confirmed=conf,
                              ack=inputs["/target_ack"], command=inputs["/command"])
        return {"/target": d.target, "/auv/mission_state": MissionState(t, "auv", "auv", d.state.value, d.detail)}


class AuvGuidanceNode(BaseNode):
    """LOS path following on /path_coverage (guidance.los, sphere of acceptance Eq 23)."""

    name = "guidance"
    inputs = {"/path_coverage": Path, "/odometry": Odometry, "/auv/mission_state": MissionState}
    outputs = {"/auv/heading_cmd": HeadingCommand, "/auv/guidance_status": GuidanceStatus}
    period = 0.1

    def __init__(self, lookahead_m: float, acceptance_radius_m: float, law: str, gain: float, depth_m: float) -> None:
        self.la, self.R, self.law, self.gain, self.depth = lookahead_m, acceptance_radius_m, law, gain, depth_m
        self.los = None
        self._path_stamp = None
        self._t = None

    def _gains(self):
        return {"integral": {"ki": self.gain}, "ilos": {"kappa": self.gain}, "alos": {"gamma": self.gain}}.get(self.law, {})

    def step(self, t, inputs):
        from ..guidance.los import LineOfSight

        path, odo, ms = inputs["/path_coverage"], inputs["/odometry"], inputs["/auv/mission_state"]
        if path is None or odo is None:
            return {}
        if self.los is None or path.stamp != self._path_stamp:
            w = np.asarray(path.waypoints, dtype=float)
            if w.shape[1] == 2:
                w = np.column_stack([w, np.full(len(w), self.depth)])
            self.los = LineOfSight(w, self.la, self.R, law=self.law, **self._gains())
            self._path_stamp = path.stamp
        dt = 0.1 if self._t is None else max(t - self._t, 1e-3)
        self._t = t
        active = ms is not None and ms.state == "COVERAGE"
        if not active and not self.los.finished:
            # keep the LOS state (no integration) while stopped
            return {}
        out = self.los.update((odo.north, odo.east, odo.down), dt)
        depth = float(self.los.waypoints[min(out.leg + 1, len(self.los.waypoints) - 1)][2])
        return {"/auv/heading_cmd": HeadingCommand(t, "auv", out.heading, math.nan, depth),
                "/auv/guidance_status": GuidanceStatus(t, "auv", self._path_stamp, out.leg, out.cross_track_error,
                                                       out.along_track, out.path_angle, out.heading, out.finished)}


class AuvControllerNode(BaseNode):
    """Yaw PID + heave P + constant surge (control.auv_autopilot, Table 5) -> /rc_channel3..5; STOP = neutral."""

    name = "controller"
    inputs = {"/auv/heading_cmd": HeadingCommand, "/attitude": Attitude, "/depth": Depth,
              "/auv/mission_state": MissionState}
    outputs = {"/rc_channel3": RcCommand, "/rc_channel4": RcCommand, "/rc_channel5": RcCommand}
    period = 0.1

    def __init__(self, params) -> None:
        from ..control.auv_autopilot import AuvAutopilot

        self.ap = AuvAutopilot(params)
        self._t = None

    def step(self, t, inputs):
        cmd, att, dep, ms = inputs["/auv/heading_cmd"], inputs["/attitude"], inputs["/depth"], inputs["/auv/mission_state"]
        dt = 0.1 if self._t is None else max(t - self._t, 1e-3)
        self._t = t
        follow = ms is not None and ms.state == "COVERAGE"
        if not follow or cmd is None or att is None or dep is None:
            rc = self.ap.neutral(t)
            self.ap.reset()
        else:
            rc = self.ap.update(t, cmd.heading, att.yaw, cmd.depth_m, dep.depth_m, dt)
        return {"/rc_channel3": rc, "/rc_channel4": rc, "/rc_channel5": rc}


# =========================================================================== USV nodes
class UsvNavigationNode(BaseNode):
    """GPS-compass -> the USV's pose in the local NED frame (geodesy.LocalNed), speed over ground along the hull."""

    name = "navigation"
    inputs = {"/usv_heading": Heading}
    outputs = {"/usv/odometry": Odometry}
    events = ("/usv_gps",)
    period = 0.0

    def __init__(self, origin: LocalNed) -> None:
        self.origin = origin
        self._prev_heading: tuple[float, float] | None = None  # (stamp, heading) for the yaw rate
        self._r = math.nan
        self._prev_fix: tuple[float, float, float] | None = None  # (stamp, n, e)
        self._vel: tuple[float, float] | None = None  # low-passed differenced ground velocity (n, e)
        self.vel_tau_s = 0.5

    def on_message(self, t, topic, fix: GnssFix):
        hd = self._heading
        if hd is None or not hd.valid or fix.fix_quality == 0 or not math.isfinite(fix.lat_deg):
            return None
        n, e, _ = self.origin.to_ned(fix.lat_deg, fix.lon_deg)
        u = v = math.nan
        if math.isfinite(fix.speed_mps):
            c = fix.course if math.isfinite(fix.course) else hd.heading
            u = fix.speed_mps * math.cos(c - hd.heading)
            v = fix.speed_mps * math.sin(c - hd.heading)
        else:
            # no Doppler velocity (a NavSatFix carries none: the distributed run, ROS 2 sources):
            # differenced positions, low-passed (time constant vel_tau_s)
            pv = self._prev_fix
            if pv is not None and fix.stamp > pv[0]:
                dt = fix.stamp - pv[0]
                vn, ve = (n - pv[1]) / dt, (e - pv[2]) / dt
                if self._vel is not None and dt < 2.0:
                    a = dt / (self.vel_tau_s + dt)
                    vn, ve = self._vel[0] + a * (vn - self._vel[0]), self._vel[1] + a * (ve - self._vel[1])
                self._vel = (vn, ve)
            if self._vel is not None:
                c, s = math.cos(hd.heading), math.sin(hd.heading)
                u, v = c * self._vel[0] + s * self._vel[1], -s * self._vel[0] + c * self._vel[1]
        self._prev_fix = (fix.stamp, float(n), float(e))
        # yaw rate: the GPS compass heading differenced between its messages (NaN until two)
        prev = self._prev_heading
        if prev is None or hd.stamp > prev[0]:
            if prev is not None:
                self._r = float(ssa(hd.heading - prev[1])) / (hd.stamp - prev[0])
            self._prev_heading = (hd.stamp, hd.heading)
        return {"/usv/odometry": Odometry(fix.stamp, "ned", float(n), float(e), 0.0, 0.0, 0.0, hd.heading, u, v,
                                          r=self._r)}


class LidarDetectionNode(BaseNode):
    """LiDAR obstacles (perception.lidar.LidarDetector, Algorithm 2 per frame) -> /obstacles."""

    name = "lidar_detection"
    inputs = {"/usv/odometry": Odometry}
    outputs = {"/obstacles": ObstacleList}
    events = ("/lidar_scan",)
    period = 0.0

    def __init__(self, cfg, mount=(0.0, 0.0, 0.0)) -> None:
        from ..perception.lidar import LidarDetector

        self.det = LidarDetector(cfg, mount=tuple(mount))

    def on_message(self, t, topic, scan: LidarScan):
        odo = self._odo
        if odo is None:
            return None
        frame = self.det.add(scan, (odo.north, odo.east, odo.yaw))
        if frame is None:
            return None
        self.last_frame = frame
        return {"/obstacles": frame.obstacles}


class UsvMissionNode(BaseNode):
    """Fig 9, USV side (mission.usv) on topics; plans the straight line (guidance.paths) on /target."""

    name = "mission"
    inputs = {"/target": Target, "/usv/odometry": Odometry, "/usv/guidance_status": GuidanceStatus,
              "/command": Command, "/manual_joy": JoystickCommand}
    outputs = {"/target_ack": TargetAck, "/usv/mission_state": MissionState, "/usv/path": Path,
               "/usv/dp_setpoint": Odometry}
    period = 0.1

    def __init__(self, mission, manual_timeout_s: float = 0.5) -> None:
        self.mission = mission
        self.manual_timeout_s = manual_timeout_s
        self.path_stamp = None

    def step(self, t, inputs):
        odo, gs, mj = inputs["/usv/odometry"], inputs["/usv/guidance_status"], inputs["/manual_joy"]
        pose = (odo.north, odo.east, odo.yaw) if odo is not None else None
        finished = bool(gs is not None and gs.finished and gs.path_stamp == self.path_stamp)
        manual = mj is not None and t - mj.stamp <= self.manual_timeout_s
        d = self.mission.step(t, pose=pose, target=inputs["/target"], path_finished=finished,
                              command=inputs["/command"], manual=manual)
        out: dict[str, Any] = {"/target_ack": d.ack,
                               "/usv/mission_state": MissionState(t, "usv", "usv", d.state.value, d.detail)}
        if d.path is not None:
            self.path_stamp = t
            out["/usv/path"] = Path(t, "ned", d.path)
        if d.dp_setpoint is not None:
            n, e, h = d.dp_setpoint
            out["/usv/dp_setpoint"] = Odometry(t, "ned", n, e, 0.0, 0.0, 0.0, h)
        return out


class UsvGuidanceNode(BaseNode):
    """LOS (guidance.los, circle of acceptance Eq 24) with safety-boundary-box avoidance (guidance.avoidance)."""

    name = "guidance"
    inputs = {"/usv/path": Path, "/usv/odometry": Odometry, "/obstacles": ObstacleList,
              "/usv/mission_state": MissionState, "/target": Target}
    outputs = {"/usv/heading_cmd": HeadingCommand, "/usv/guidance_status": GuidanceStatus, "/usv/active_path": Path}
    #: LiDAR obstacles this close to the /target estimate are the target itself (the buoy's freeboard): the USV
    #: holds a stand-off from it instead of planning around it
    target_clear_m = 2.0
    period = 0.1

    def __init__(self, lookahead_m, acceptance_radius_m, law, gain, speed_mps, planner, stop_decel_mps2=0.025,
                 obstacle_memory_s: float = 60.0) -> None:
        self.la, self.R, self.law, self.gain, self.speed = lookahead_m, acceptance_radius_m, law, gain, speed_mps
        self.planner = planner
        self.decel = stop_decel_mps2
        self.min_speed = min(0.3, speed_mps)
        self.pivot_cos = (math.cos(math.radians(30.0)), math.cos(math.radians(90.0)))
        self.los = None
        self.path = None
        self._t = None
        self.replans = 0
        self.memory_s = obstacle_memory_s
        self._obs: dict = {}  # obstacle memory: id -> ((n_min, n_max, e_min, e_max), last seen)
        self._next_id = 0
        self._last_obs_msg = None

    def _gains(self):
        return {"integral": {"ki": self.gain}, "ilos": {"kappa": self.gain}, "alos": {"gamma": self.gain}}.get(self.law, {})

    def _make_los(self, wps):
        from ..guidance.los import LineOfSight

        wps = np.asarray(wps, dtype=float)[:, :2]
        legs = np.hypot(*np.diff(wps, axis=0).T)
        r_eff = min(self.R, 0.8 * float(legs.min()))
        self.los = LineOfSight(wps, self.la, r_eff, law=self.law, **self._gains())
        self.active = wps

    def _obstacles(self, t, msg):
        """A stable obstacle memory: a LiDAR box joins the remembered obstacle it overlaps (or whose centre
        is within 2 m) and grows it to the union; boxes not seen for ``memory_s`` are forgotten. The set
        given to the avoidance planner then changes only when an obstacle appears or vanishes."""
        if msg is not None and msg is not self._last_obs_msg:
            self._last_obs_msg = msg
            mem = self._obs
            for o in msg.obstacles:
                lo_n, hi_n = o.north - o.half_north_m, o.north + o.half_north_m
                lo_e, hi_e = o.east - o.half_east_m, o.east + o.half_east_m
                hit = None
                for k, (box, _) in mem.items():
                    if (lo_n <= box[1] + 0.5 and box[0] - 0.5 <= hi_n and lo_e <= box[3] + 0.5 and box[2] - 0.5 <= hi_e) \
                            or math.hypot(o.north - (box[0] + box[1]) / 2, o.east - (box[2] + box[3]) / 2) < 2.0:
                        hit = k
                        break
                if hit is None:
                    self._next_id += 1
                    mem[self._next_id] = ((lo_n, hi_n, lo_e, hi_e), t)
                else:
                    b = mem[hit][0]
                    mem[hit] = ((min(b[0], lo_n), max(b[1], hi_n), min(b[2], lo_e), max(b[3], hi_e)), t)
        self._obs = {k: v for k, v in self._obs.items() if t - v[1] <= self.memory_s}
        return [Obstacle(t, "ned", (b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[1] - b[0]) / 2, (b[3] - b[2]) / 2, k)
                for k, (b, _) in sorted(self._obs.items())]

    def step(self, t, inputs):
        path, odo, ms = inputs["/usv/path"], inputs["/usv/odometry"], inputs["/usv/mission_state"]
        obs = self._obstacles(t, inputs["/obstacles"])
        tg = inputs["/target"]
        if tg is not None and obs:
            c = self.target_clear_m
            obs = [o for o in obs if not (abs(o.north - tg.north) <= o.half_north_m + c
                                          and abs(o.east - tg.east) <= o.half_east_m + c)]
        if path is None or odo is None:
            return {}
        out: dict[str, Any] = {}
        if self.path is None or path.stamp != self.path.stamp:
            self.path = path
            self.goal = np.asarray(path.waypoints, dtype=float)[-1, :2]
            wps = np.asarray(path.waypoints, dtype=float)[:, :2]
            self.planner._last = None
            new = self.planner.update((odo.north, odo.east), wps, obs) if obs else None
            self._make_los(new if new is not None else wps)
            if new is not None:
                self.replans += 1
            out["/usv/active_path"] = Path(t, "ned", self.active)
        elif ms is not None and ms.state == "TRANSIT" and not self.los.finished:
            new = self.planner.update((odo.north, odo.east), np.asarray(self.path.waypoints, dtype=float)[:, :2], obs)
            if new is not None and len(new) >= 2:
                self._make_los(new)
                self.replans += 1
                out["/usv/active_path"] = Path(t, "ned", self.active)
        if ms is None or ms.state != "TRANSIT":
            return out
        dt = 0.1 if self._t is None else max(t - self._t, 1e-3)
        self._t = t
        o = self.los.update((odo.north, odo.east), dt)
        # transit at the set speed (the waterjets need rpm to steer, Eq 13: yaw moment ~ thrust);
        # slow down only over the last leg toward the stand-off
        togo = math.hypot(odo.north - self.goal[0], odo.east - self.goal[1])
        speed = min(self.speed, max(math.sqrt(2.0 * self.decel * togo), self.min_speed))
        # a pivot turn first when the LOS heading is far off the bow: full speed within 30 deg,
        # none beyond 90 deg (the reversing bucket at neutral turns the boat on the spot), so a
        # path starting behind the boat is not met with a >= 8 m turning circle round its waypoints
        ce = math.cos(ssa(o.heading - odo.yaw))
        speed *= min(max((ce - self.pivot_cos[1]) / (self.pivot_cos[0] - self.pivot_cos[1]), 0.0), 1.0)
        out["/usv/heading_cmd"] = HeadingCommand(t, "usv", o.heading, speed)
        out["/usv/guidance_status"] = GuidanceStatus(t, "usv", self.path.stamp, o.leg, o.cross_track_error,
                                                     o.along_track, o.path_angle, o.heading, o.finished)
        return out


class UsvControllerNode(BaseNode):
    """Heading/speed autopilot and DP (control.usv_autopilot) -> /Joy_u, /Joy_r; the manual joystick wins."""

    name = "controller"
    inputs = {"/usv/heading_cmd": HeadingCommand, "/usv/odometry": Odometry, "/usv/mission_state": MissionState,
              "/usv/dp_setpoint": Odometry, "/manual_joy": JoystickCommand}
    outputs = {"/Joy_u": JoystickCommand, "/Joy_r": JoystickCommand}
    period = 0.1

    def __init__(self, params, manual_timeout_s: float = 0.5) -> None:
        from ..control.usv_autopilot import UsvAutopilot
        from ..navigation.current import CurrentEstimator

        self.ap = UsvAutopilot(params)
        self.current = CurrentEstimator()
        self.manual_timeout_s = manual_timeout_s
        self._t = None
        self._mode = None
        self._odo_t = None


    def step(self, t, inputs):
        cmd, odo, ms, sp, mj = (inputs[k] for k in ("/usv/heading_cmd", "/usv/odometry", "/usv/mission_state",
                                                    "/usv/dp_setpoint", "/manual_joy"))
        dt = 0.1 if self._t is None else max(t - self._t, 1e-3)
        self._t = t
        if mj is not None and t - mj.stamp <= self.manual_timeout_s:  # the display computers' priority
            self._mode = "manual"
            j = JoystickCommand(t, "usv", mj.joy_u, mj.joy_r)
            return {"/Joy_u": j, "/Joy_r": j}
        if odo is None or ms is None:
            return {}
        speed = odo.u if math.isfinite(odo.u) else 0.0
        if self._odo_t is None or odo.stamp > self._odo_t:  # the current across the hull (navigation.current)
            if self._odo_t is not None:
                self.current.update(odo.yaw, odo.v, odo.stamp - self._odo_t)
            self._odo_t = odo.stamp
        state = ms.state
        mode = "track" if state == "TRANSIT" else ("dp" if sp is not None and state != "MANUAL" else None)
        if mode != self._mode:
            self.ap.reset()
            self._mode = mode
        if mode == "track" and cmd is not None:
            j = self.ap.track(t, cmd.heading, cmd.speed_mps, odo.yaw, speed, dt)
        elif mode == "dp":
            # DP regulates the surge through the water: odometry gives it over ground
            j = self.ap.hold(t, (sp.north, sp.east), (odo.north, odo.east), odo.yaw,
                             self.current.water_surge(odo.yaw, speed), dt, hold_heading=sp.yaw)
        else:
            j = JoystickCommand(t, "usv", 0.0, 0.0)
        return {"/Joy_u": j, "/Joy_r": j}


# =========================================================================== builders
AUV_TOPICS = ("/sonar_beam", "/depth", "/attitude", "/usbl_fix", "/odometry", "/path_coverage", "/sonar_target",
              "/sonar_detections", "/target", "/auv/mission_state", "/auv/heading_cmd", "/auv/guidance_status",
              "/rc_channel3", "/rc_channel4", "/rc_channel5", "/usv_gps", "/usv_heading", "/target_ack", "/command")
USV_TOPICS = ("/usv_gps", "/usv_heading", "/lidar_scan", "/usbl_fix", "/usv/odometry", "/obstacles", "/target",
              "/target_ack", "/usv/mission_state", "/usv/path", "/usv/dp_setpoint", "/usv/heading_cmd",
              "/usv/guidance_status", "/usv/active_path", "/Joy_u", "/Joy_r", "/manual_joy", "/command",
              "/auv/mission_state")


def origin_of(scenario) -> LocalNed:
    return LocalNed(scenario.origin.lat_deg, scenario.origin.lon_deg)


def coverage_waypoints(scenario) -> np.ndarray:
    """The AUV's coverage path (k, 3) from the scenario: given waypoints or a lawnmower (guidance.paths)."""
    from ..guidance.paths import lawnmower, waypoint_path

    a = scenario.auv
    c = a.coverage
    if c.kind == "waypoints":
        w = waypoint_path(np.asarray(c.waypoints, dtype=float))
    else:
        ar = c.area
        h = math.radians(ar.heading_deg)
        fwd = np.array([math.cos(h), math.sin(h)])
        stb = np.array([-math.sin(h), math.cos(h)])
        p0 = np.array([ar.north_m, ar.east_m])
        poly = np.array([p0, p0 + fwd * ar.length_m, p0 + fwd * ar.length_m + stb * ar.width_m, p0 + stb * ar.width_m])
        sonar_range = float(scenario.sensors.sonar.get("range_m", 10.0))
        sector = float(scenario.sensors.sonar.get("sector_deg", 90.0))
        from ..guidance.paths import swath_width_m

        overlap = max(0.0, 1.0 - c.lane_spacing_m / swath_width_m(sonar_range, sector))
        w = lawnmower(poly, sonar_range, overlap=min(overlap, 0.95), sector_deg=sector, direction_deg=ar.heading_deg)
    return np.column_stack([w[:, :2], np.full(len(w), a.depth_m)])


def detection_config(scenario):
    from ..perception.config import DetectionConfig

    try:
        return DetectionConfig(**scenario.detection)
    except ConfigError as exc:
        raise ConfigError(f"scenario.detection: {exc}") from None


def auv_autopilot_params(scenario):
    from ..control.auv_autopilot import AuvAutopilotParams
    from ..vehicles.auv import AuvParams, hover_ch3_us

    return AuvAutopilotParams.paper(surge_pwm_us=float(scenario.auv.surge_pwm_us),
                                    heave_trim_us=hover_ch3_us(AuvParams.bluerov2()) - 1500.0,
                                    acceptance_radius_m=scenario.auv.acceptance_radius_m,
                                    los_kp_per_m=1.0 / scenario.auv.lookahead_m)


def usv_autopilot_params(scenario):
    from ..control.usv_autopilot import UsvAutopilotParams

    return UsvAutopilotParams.with_neutral()


def build_auv_stack(scenario, transport) -> VehicleStack:
    """The AUV's nodes (Fig 13, left) on `transport`."""
    from ..mission.auv import AuvMission, AuvMissionParams

    origin = origin_of(scenario)
    a = scenario.auv

    def to_wgs84(n, e, d):
        la, lo, _ = origin.to_wgs84(n, e, 0.0)
        return float(la), float(lo)

    mission = AuvMission(AuvMissionParams(start_s=a.start_s, repeat_period_s=a.target_repeat_s), to_wgs84=to_wgs84)
    nodes = [
        AuvNavigationNode(origin, _usbl_nav_params(scenario)),
        SonarDetectionNode(detection_config(scenario), tuple(scenario.sensors.sonar.get("mount_xyz_frd", (0, 0, 0)))[:2],
                           float(scenario.sensors.sonar.get("mount_yaw", 0.0))),
        AuvPathNode(coverage_waypoints(scenario)),
        AuvMissionNode(mission),
        AuvGuidanceNode(a.lookahead_m, a.acceptance_radius_m, a.guidance_law, a.guidance_gain, a.depth_m),
        AuvControllerNode(auv_autopilot_params(scenario)),
    ]
    st = VehicleStack(transport, nodes, "auv")
    _wire_private_inputs(st)
    return st


def build_usv_stack(scenario, transport) -> VehicleStack:
    """The USV's nodes (Fig 13, right) on `transport`."""
    from ..guidance.avoidance import AvoidancePlanner
    from ..guidance.paths import straight_line
    from ..mission.usv import UsvMission

    origin = origin_of(scenario)
    u = scenario.usv

    def planner(start_ne, target_ne):
        d = math.hypot(target_ne[0] - start_ne[0], target_ne[1] - start_ne[1])
        chi = math.atan2(target_ne[1] - start_ne[1], target_ne[0] - start_ne[0])
        standoff = min(u.standoff_m, max(d - 1.2 * u.acceptance_radius_m, 0.0))
        if d - standoff < 1.2 * u.acceptance_radius_m:  # already there: a short leg past the stand-off
            end = (start_ne[0] + 1.2 * u.acceptance_radius_m * math.cos(chi),
                   start_ne[1] + 1.2 * u.acceptance_radius_m * math.sin(chi))
            return np.array([start_ne, end]), (end[0], end[1], chi)
        w = straight_line(start_ne, target_ne, spacing_m=u.waypoint_spacing_m, standoff_m=standoff)
        return w, (float(w[-1, 0]), float(w[-1, 1]), chi)

    from ..sim.usv_follow import USV_HALF_WIDTH_M

    avoid = AvoidancePlanner(USV_HALF_WIDTH_M, u.safety_margin_m, acceptance_radius_m=u.acceptance_radius_m)
    lidar_mount = scenario.sensors.lidar.get("mount_xyz_frd", (1.0, 0.0, -1.2))
    nodes = [
        UsvNavigationNode(origin),
        LidarDetectionNode(detection_config(scenario), (float(lidar_mount[0]), float(lidar_mount[1]),
                                                        float(scenario.sensors.lidar.get("mount_yaw", 0.0)))),
        UsvMissionNode(UsvMission(planner, (u.start.north_m, u.start.east_m, math.radians(u.start.heading_deg)))),
        UsvGuidanceNode(u.lookahead_m, u.acceptance_radius_m, u.guidance_law, u.guidance_gain, u.speed_mps, avoid),
        UsvControllerNode(usv_autopilot_params(scenario)),
    ]
    st = VehicleStack(transport, nodes, "usv")
    _wire_private_inputs(st)
    return st


def _usbl_nav_params(scenario):
    from ..navigation.usbl_nav import UsblMount, UsblNavParams

    u = dict(scenario.sensors.usbl)
    mount = UsblMount.from_deg(u.get("lever_arm_m", (0.0, 0.0, 0.0)), *u.get("mount_rpy_deg", (0.0, 0.0, 0.0)))
    return UsblNavParams.paper(mount=mount)


def _wire_private_inputs(st: VehicleStack) -> None:
    """Event nodes read the latest pose/heading from the stack's cache (properties below)."""
    for n in st.nodes:
        n._stack = st
        n._pub = st.transport


def _latest(topic):
    return property(lambda self: self._stack.latest.get(topic))


SonarDetectionNode._latest_odo = _latest("/odometry")
UsvNavigationNode._heading = _latest("/usv_heading")
LidarDetectionNode._odo = _latest("/usv/odometry")
