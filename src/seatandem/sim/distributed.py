"""Software in the loop over Zenoh: the world and each vehicle in its own process.

Three processes, as on the boats (paper Sections 1, 4.1, Fig 12), joined only by Zenoh:

- ``seatandem world``: the simulated world of `sim.runner.MissionRunner` (both vehicles'
  dynamics and every sensor at its own rate, current, wind, the scenario's ground-station
  events), paced in real time (``speed`` x). Its two in-process buses are bridged to the
  network; the sensor messages go to the vehicle that carries the sensor, the actuator
  commands (/Joy_u, /Joy_r; /rc_channel3..5) come back. It publishes /clock (the simulation
  time, as ROS's /clock, with the world's state: RUNNING, ENDED).
- ``seatandem vehicle usv`` / ``seatandem vehicle auv``: one vehicle's stack
  (`stack.nodes.build_usv_stack` / `build_auv_stack`, the very nodes of the in-process run)
  on a `ZenohBus`, stepped at the world's clock. Between the vehicles only the exchange topics
  cross (`fleet_routes`): /target, /target_ack, /usv_gps, /usv_heading, the USBL fix the head
  on the USV measures, and the AUV's mission state.
- `run_distributed` starts the three on 127.0.0.1 with explicit endpoints (each listens on its
  own port and connects to the others'; multicast and gossip scouting off), by default with
  mutual TLS from a throw-away fleet CA and access control by certificate name, waits for the
  world to finish, stops the vehicles and returns the summary the world wrote to summary.json:
  the same keys as the in-process run, from the same `MissionRunner.result()`.

At the end the world publishes /clock ENDED; each vehicle answers on /sim/report with its
mission's final values (target, detection and arrival times, stand-off, transitions, ...), which
the world's stand-in stacks (`RemoteStack`) hand to ``result()``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, TransportError
from ..stack.zenoh_bus import EXCHANGE_ROUTES, RELIABLE, SENSOR, STATE, Route, TopicQos, ZenohBus

__all__ = ["fleet_routes", "world_side_routes", "PARTICIPANTS", "CLOCK", "ACTUATOR", "session_settings",
           "run_vehicle", "run_world", "run_distributed", "DistributedRun", "RemoteStack", "vehicle_report"]

log = logging.getLogger(__name__)

WORLD, USV, AUV, GCS = "world", "usv", "auv", "gcs"
PARTICIPANTS = (WORLD, USV, AUV, GCS)

#: the world's clock: best effort, never stale by age (it IS the time), newest only
CLOCK = TopicQos("clock", reliable=False, block=False, priority="REAL_TIME", express=True, max_age_s=None, queue=4)
#: actuator commands (software in the loop): best effort, express, stale after 1 s
ACTUATOR = TopicQos("actuator", reliable=False, block=False, priority="REAL_TIME", express=True, max_age_s=1.0,
                    queue=8)

#: the switch interval of a real-time process (see `bench.transport`)
SWITCH_INTERVAL_S = 0.0005

_USV_DEVICES = ("/lidar_scan", "/usv_gps", "/usv_heading", "/usbl_fix")
_AUV_DEVICES = ("/sonar_beam", "/depth", "/attitude")


def fleet_routes() -> tuple[Route, ...]:
    """Every topic that crosses a process boundary in software in the loop, with its QoS."""
    ex = {(r.source, r.topic): r for r in EXCHANGE_ROUTES}
    to_world = {(USV, "/usv/mission_state"), (AUV, "/auv/mission_state")}
    routes: list[Route] = []
    for (src, topic), r in ex.items():
        routes.append(replace(r, sinks=tuple(r.sinks) + ((WORLD,) if (src, topic) in to_world else ())))
    routes += [
        # the exchange beyond the paper's three: the USBL fix the X150 head on the USV measures
        Route("/usbl_fix", USV, (AUV, GCS), STATE),
        # world -> the USV's devices, operator events
        *(Route(t, WORLD, (USV,), SENSOR, key=f"usv{t}") for t in _USV_DEVICES),
        Route("/manual_joy", WORLD, (USV,), ACTUATOR, key="usv/manual_joy", full_type=True),
        Route("/command", WORLD, (USV,), RELIABLE, key="usv/command"),
        # world -> the AUV's devices
        *(Route(t, WORLD, (AUV,), SENSOR, key=f"auv{t}") for t in _AUV_DEVICES),
        Route("/command", WORLD, (AUV,), RELIABLE, key="auv/command"),
        Route("/clock", WORLD, (USV, AUV, GCS), CLOCK, key="clock"),
        # USV -> world (actuators; what the run records), ground station
        Route("/Joy_u", USV, (WORLD,), ACTUATOR, full_type=True),
        Route("/Joy_r", USV, (WORLD,), ACTUATOR, full_type=True),
        Route("/usv/odometry", USV, (WORLD, GCS), SENSOR, key="odometry"),
        Route("/usv/guidance_status", USV, (WORLD,), SENSOR, key="guidance_status"),
        Route("/obstacles", USV, (WORLD, GCS), SENSOR),
        Route("/usv/active_path", USV, (WORLD, GCS), RELIABLE, key="active_path"),
        Route("/usv/path", USV, (GCS,), RELIABLE, key="path"),
        # AUV -> world, ground station
        *(Route(f"/rc_channel{c}", AUV, (WORLD,), ACTUATOR, full_type=True) for c in (3, 4, 5)),
        Route("/odometry", AUV, (WORLD, GCS), SENSOR),
        Route("/auv/guidance_status", AUV, (WORLD,), SENSOR, key="guidance_status"),
        Route("/sonar_detections", AUV, (WORLD, GCS), RELIABLE),
        Route("/path_coverage", AUV, (GCS,), RELIABLE),
        # end-of-run reports
        Route("/sim/report", USV, (WORLD,), RELIABLE, key="report"),
        Route("/sim/report", AUV, (WORLD,), RELIABLE, key="report"),
    ]
    types = _topic_types()
    return tuple(r if r.msg_type is not None else replace(r, msg_type=types[r.topic]) for r in routes)


def _topic_types() -> dict[str, type]:
    from .. import messages as m
    from ..stack.nodes import GuidanceStatus

    return {"/usbl_fix": m.UsblFix, "/lidar_scan": m.LidarScan, "/usv_gps": m.GnssFix, "/usv_heading": m.Heading,
            "/manual_joy": m.JoystickCommand, "/command": m.Command, "/sonar_beam": m.SonarBeam, "/depth": m.Depth,
            "/attitude": m.Attitude, "/clock": m.MissionState, "/Joy_u": m.JoystickCommand,
            "/Joy_r": m.JoystickCommand, "/usv/odometry": m.Odometry, "/usv/guidance_status": GuidanceStatus,
            "/obstacles": m.ObstacleList, "/usv/active_path": m.Path, "/usv/path": m.Path,
            "/rc_channel3": m.RcCommand, "/rc_channel4": m.RcCommand, "/rc_channel5": m.RcCommand,
            "/odometry": m.Odometry, "/auv/guidance_status": GuidanceStatus, "/sonar_detections": m.Target,
            "/path_coverage": m.Path, "/sim/report": m.MissionState}


def world_side_routes(side: str) -> tuple[Route, ...]:
    """The routes of the world's bus for one vehicle's side (the world has one bus per vehicle)."""
    out = []
    for r in fleet_routes():
        if r.source == WORLD:
            if r.key_suffix.startswith(f"{side}/") or (r.topic == "/clock" and side == USV):
                out.append(r)
        elif r.source == side and r.delivers_to(WORLD):
            out.append(r)
    return tuple(out)


def session_settings(name: str, listen: Sequence[str], connect: Sequence[str], tls_dir: str | os.PathLike | None = None,
                     lease_s: float = 10.0, scheme=None):
    """Zenoh settings of one participant; with `tls_dir` (``certs.make_fleet`` layout) mutual TLS and the fleet ACL."""
    from ..stack.zenoh_config import SessionSettings, TlsFiles, fleet_acl

    tls = acl = None
    if tls_dir is not None:
        d = Path(tls_dir)
        files = TlsFiles(str(d / "ca.pem"), str(d / f"{name}.pem"), str(d / f"{name}-key.pem"))
        for f in (files.ca_certificate, files.certificate, files.private_key):
            if not Path(f).is_file():
                raise ConfigError(f"--tls-dir {d}: missing {Path(f).name}")
        tls = files
        from ..stack.rmw_zenoh import NativeScheme

        acl = fleet_acl(name, fleet_routes(), scheme or NativeScheme(), PARTICIPANTS)
    return SessionSettings(listen=tuple(listen), connect=tuple(connect), tls=tls, acl=acl, lease_s=lease_s)


# --------------------------------------------------------------------------- reports
_MISSION_ATTRS = ("state", "standoff", "arrival_time", "path", "replans", "transitions", "target", "detect_time",
                  "sends", "acked")


def _jsonable(v: Any) -> Any:
    if isinstance(v, Enum):
        return v.value
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        d = {f.name: _jsonable(getattr(v, f.name)) for f in dataclasses.fields(v)}
        d["__type__"] = type(v).__name__
        return d
    if isinstance(v, np.ndarray):
        return {"__array__": v.tolist()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating,)):
        return float(v)
    if isinstance(v, (str, int, float, bool)) or v is None:
        return v
    return repr(v)


def _from_jsonable(v: Any) -> Any:
    from .. import messages

    if isinstance(v, dict):
        if "__array__" in v:
            return np.asarray(v["__array__"], dtype=float)
        if "__type__" in v:
            cls = getattr(messages, v["__type__"], None)
            fields = {k: _from_jsonable(x) for k, x in v.items() if k != "__type__"}
            return cls(**fields) if cls is not None else fields
        return {k: _from_jsonable(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_from_jsonable(x) for x in v]
    return v


def vehicle_report(name: str, stack, bus: ZenohBus) -> dict:
    """A vehicle's final values that the world's `MissionRunner.result()` reads from its mission."""
    mission = stack.node("mission").mission
    rep: dict[str, Any] = {"vehicle": name, "mission": {}, "nodes": {}, "transport": bus.totals(),
                           "transport_topics": bus.stats(),
                           "peer_events": [dataclasses.asdict(e) for e in bus.events]}
    for a in _MISSION_ATTRS:
        if hasattr(mission, a):
            rep["mission"][a] = _jsonable(getattr(mission, a))
    with contextlib.suppress(KeyError, AttributeError):
        rep["nodes"]["guidance"] = {"replans": _jsonable(stack.node("guidance").replans)}
    with contextlib.suppress(KeyError, AttributeError):
        rep["nodes"]["target_detection"] = {"sweeps": _jsonable(stack.node("target_detection").sweeps)}
    with contextlib.suppress(KeyError, AttributeError):
        rep["nodes"]["navigation"] = {"stats": _jsonable(dict(stack.node("navigation").filt.stats))}
    return rep


class _State:
    def __init__(self, value: str) -> None:
        self.value = value

    def __repr__(self) -> str:
        return f"<{self.value}>"


class _RemoteNode:
    """A stand-in node of a remote stack: the attributes the world's result() reads, None if not reported
    (so a figure of data that lives in the vehicle process, e.g. a LiDAR frame, is skipped)."""

    def __init__(self, attrs: dict | None = None) -> None:
        self._attrs = dict(attrs or {})

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        return self._attrs.get(name)


class _RemoteMission:
    """The remote mission as the world sees it: the live state from its mission-state topic, the rest
    from its final report."""

    def __init__(self, bus, topic: str, initial: str) -> None:
        self._bus, self._topic, self._initial = bus, topic, initial
        self.report: dict = {}

    @property
    def state(self) -> _State:
        msg = self._bus.latest.get(self._topic)
        if "state" in self.report:
            return _State(self.report["state"])
        return _State(msg.state if msg is not None else self._initial)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_") or name == "report":
            raise AttributeError(name)
        if name in self.report:
            return self.report[name]
        return {"standoff": None, "target": None, "path": np.zeros((0, 2)), "transitions": [], "replans": 0,
                "sends": 0, "acked": False}.get(name, math.nan)


class RemoteStack:
    """What `MissionRunner` holds for a vehicle whose stack runs in another process."""

    def __init__(self, name: str, bus, state_topic: str, initial: str) -> None:
        self.name = name
        self.transport = bus
        self.mission = _RemoteMission(bus, state_topic, initial)
        self._nodes: dict[str, _RemoteNode] = {}

    def spin(self, t: float) -> None:  # the real stack spins in its own process
        pass

    def node(self, name: str):
        if name == "mission":
            return _RemoteNode({"mission": self.mission})
        if name == "navigation":
            stats = self._nodes.get("navigation", _RemoteNode())._attrs.get("stats", {})
            return _RemoteNode({"filt": _RemoteNode({"stats": stats})})
        return self._nodes.get(name, _RemoteNode())

    def apply_report(self, rep: dict) -> None:
        self.mission.report = {k: _from_jsonable(v) for k, v in rep.get("mission", {}).items()}
        for k in ("standoff",):
            if isinstance(self.mission.report.get(k), list):
                self.mission.report[k] = tuple(self.mission.report[k])
        self._nodes = {n: _RemoteNode(_from_jsonable(a)) for n, a in rep.get("nodes", {}).items()}


# --------------------------------------------------------------------------- vehicle process
def run_vehicle(name: str, scenario, settings, *, max_wall_s: float | None = None, world_lost_exit_s: float = 30.0,
                on_event: Callable[[dict], None] | None = None, scheme=None, clock_source: str = "world",
                rate_hz: float = 100.0) -> dict:
    """Run one vehicle's stack on Zenoh until the world ends (or disappears, or `max_wall_s`).

    ``clock_source="world"``: step at the world's /clock (software in the loop). ``"utc"``: step
    at `rate_hz` with UTC time, as on board where the drivers stamp in UTC; runs until
    `max_wall_s` or an interrupt.
    """
    if clock_source not in ("world", "utc"):
        raise ConfigError(f"clock must be 'world' or 'utc', got {clock_source!r}")
    from ..messages import MissionState
    from ..stack.nodes import build_auv_stack, build_usv_stack

    if name not in (USV, AUV):
        raise ConfigError(f"vehicle must be usv or auv, got {name!r}")
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    emit = on_event or (lambda e: None)
    clock = {"t": math.nan, "state": None, "detail": ""}

    def on_clock(topic, msg):
        if clock_source == "utc":
            return
        if not math.isfinite(clock["t"]) or msg.stamp >= clock["t"]:
            clock["t"], clock["state"], clock["detail"] = msg.stamp, msg.state, msg.detail

    bus = ZenohBus(name, fleet_routes(), settings=settings, clock=lambda: clock["t"], scheme=scheme,
                   on_peer=lambda e: emit({"event": e.kind, "peer": e.peer, "wall_time": e.wall_time}))
    try:
        stack = (build_usv_stack if name == USV else build_auv_stack)(scenario, bus)
        bus.subscribe("/clock", MissionState, on_clock)
        emit({"event": "started", "vehicle": name, "zid": bus.zid})
        t_start = time.monotonic()
        last_spin = -math.inf
        world_seen_at = None
        world_lost_at = None
        reason = "max_wall"
        next_utc = time.monotonic()
        while max_wall_s is None or time.monotonic() - t_start < max_wall_s:
            bus.poll(timeout=0.002)
            if clock_source == "utc" and time.monotonic() >= next_utc:
                next_utc += 1.0 / rate_hz
                clock["t"] = time.time()
            t = clock["t"]
            if math.isfinite(t) and t > last_spin:
                stack.spin(t)
                last_spin = t
            if clock["state"] == "ENDED":
                reason = "world ended"
                break
            now = time.monotonic()
            if WORLD in bus.peers:
                world_seen_at, world_lost_at = now, None
            elif world_seen_at is not None:
                world_lost_at = world_lost_at or now
                if now - world_lost_at > world_lost_exit_s:
                    reason = "world lost"
                    break
        rep = vehicle_report(name, stack, bus)
        rep["end_reason"] = reason
        rep["sim_time_s"] = clock["t"]
        if reason == "world ended":
            bus.publish("/sim/report", MissionState(clock["t"], "report", name, str(rep["mission"].get("state", "")),
                                                    json.dumps(rep)))
            bus.flush(5.0)
            time.sleep(0.3)  # let the report leave before the session closes
        emit({"event": "stopped", "vehicle": name, "reason": reason})
        return rep
    finally:
        bus.close()


# --------------------------------------------------------------------------- world process
@contextlib.contextmanager
def _remote_stacks():
    """Build `MissionRunner` with `RemoteStack`s in place of the in-process stacks.

    Workaround: `MissionRunner` builds its stacks with `stack.nodes.build_*_stack` looked up in
    `sim.runner`'s namespace; there is no parameter for it yet, so the world process swaps those
    two names while it constructs the runner (a single-purpose process, nothing else runs).
    """
    from . import runner as R

    saved = R.build_usv_stack, R.build_auv_stack
    R.build_usv_stack = lambda sc, bus: RemoteStack(USV, bus, "/usv/mission_state", "DP_WAIT")
    R.build_auv_stack = lambda sc, bus: RemoteStack(AUV, bus, "/auv/mission_state", "IDLE")
    try:
        yield R
    finally:
        R.build_usv_stack, R.build_auv_stack = saved


def run_world(scenario, seed: int | None, settings, *, speed: float = 1.0, wait_peers_s: float = 60.0,
              report_wait_s: float = 10.0, max_wall_s: float | None = None, actuator_timeout_s: float = 1.0,
              progress: Callable[[dict], None] | None = None, logger=None, scheme=None) -> tuple[dict, Any]:
    """Run the simulated world in real time (x `speed`) with the vehicles over Zenoh.

    Returns (summary, MissionResult). The summary has the in-process run's keys plus
    ``distributed`` and ``transport`` (per-participant counters). `logger` (an
    `io.mcap_log.McapLogger`) records every message the world's buses see and the truth.
    """
    import zenoh  # noqa: F401  (fail early if missing)

    from ..messages import MissionState
    from ..stack.zenoh_bus import open_session

    if not (math.isfinite(speed) and speed > 0):
        raise ConfigError(f"--speed must be > 0, got {speed}")
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    with _remote_stacks() as R:
        runner = R.MissionRunner(scenario, seed, record=True, logger=logger)
    session = open_session(settings)
    buses: list[ZenohBus] = []
    try:
        for side, local, announce in ((USV, runner.usv_bus, True), (AUV, runner.auv_bus, False)):
            buses.append(ZenohBus(WORLD, world_side_routes(side), session=session, local=local,
                                  clock=lambda: runner.t, announce=announce, scheme=scheme,
                                  ros_graph=False if not announce else None))
        bu, ba = buses
        reports: dict[str, dict] = {}

        def on_report(topic, msg):
            try:
                reports[msg.vehicle] = json.loads(msg.detail)
            except (ValueError, TypeError):
                log.warning("world: unreadable report from %s", msg.vehicle)

        ba.subscribe("/sim/report", MissionState, on_report)
        bu.subscribe("/sim/report", MissionState, on_report)
        if not bu.wait_for_peers([USV, AUV], wait_peers_s):
            raise TransportError(f"the vehicles did not join within {wait_peers_s:.0f} s (peers: {bu.peers})")
        time.sleep(0.5)  # their subscriptions reach us before the first sample

        def publish_clock(state: str, detail: str = "") -> None:
            bu.publish("/clock", MissionState(runner.t, "sim", WORLD, state, detail))

        dt = runner.dt
        t_wall0 = time.monotonic()
        next_progress = 0.0
        publish_clock("RUNNING")
        while not runner.done:
            if max_wall_s is not None and time.monotonic() - t_wall0 > max_wall_s:
                raise TransportError(f"the world did not finish within {max_wall_s:.0f} s of wall time "
                                     f"(sim time {runner.t:.1f} s)")
            due = t_wall0 + (runner.k + 1) * dt / speed
            while True:
                n = bu.poll() + ba.poll()
                left = due - time.monotonic()
                if left <= 0:
                    break
                if n == 0:
                    time.sleep(min(left, 0.001))
            _actuator_watchdog(runner, actuator_timeout_s)
            runner.step()
            publish_clock("RUNNING")
            if progress is not None and runner.t >= next_progress:
                next_progress += 1.0
                progress({"t": runner.t, "usv": runner.usv_mission.state.value,
                          "auv": runner.auv_mission.state.value, "peers": sorted(bu.peers)})
        runner.wall_time_s = time.monotonic() - t_wall0
        # the end: tell the vehicles, collect their reports
        deadline = time.monotonic() + report_wait_s
        next_clock = 0.0
        while len(reports) < 2 and time.monotonic() < deadline:
            if time.monotonic() >= next_clock:
                publish_clock("ENDED", runner.outcome)
                next_clock = time.monotonic() + 0.2
            bu.poll(timeout=0.01)
            ba.poll()
        for name, st in ((USV, runner.usv_stack), (AUV, runner.auv_stack)):
            if name in reports:
                st.apply_report(reports[name])
        result = runner.result()
        s = result.summary
        transport = {WORLD: _merge_totals(bu.totals(), ba.totals())}
        for name in (USV, AUV):
            if name in reports:
                transport[name] = reports[name].get("transport", {})
        s["transport_topics"] = {WORLD: {**bu.stats(), **{f"auv-side {k}": v for k, v in ba.stats().items()}},
                                 **{n: reports[n].get("transport_topics", {}) for n in reports}}
        s["distributed"] = True
        s["transport"] = transport
        s["reports_received"] = sorted(reports)
        s["messages_lost"] = int(sum(v.get("gaps", 0) + v.get("dropped_queue", 0) for v in transport.values()))
        s["messages_stale"] = int(sum(v.get("stale", 0) for v in transport.values()))
        s["messages_malformed"] = int(sum(v.get("malformed", 0) for v in transport.values()))
        s["speed"] = speed
        return s, result
    finally:
        for b in buses:
            b.close()
        with contextlib.suppress(Exception):
            session.close()


def write_outputs(summary: dict, result, out: Path, figures: bool = True) -> None:
    """summary.json, mission.csv, the figures and report.html, as `seatandem run` writes them."""
    from ..cli._common import to_jsonable
    from ..io.csv_export import export_series

    export_series(result.series, out / "mission.csv")
    (out / "summary.json").write_text(json.dumps(to_jsonable(summary), indent=2) + "\n", encoding="utf-8")
    figs: dict = {}
    if figures:
        from ..report import mission_figures

        figs = mission_figures(result, out)
    from ..report import mission_html

    mission_html(summary, figs, out, out / "report.html")


def _actuator_watchdog(runner, timeout_s: float) -> None:
    """Neutral actuators when a vehicle's commands stop (its process died, the link is down).

    As the display computers' joystick priority logic and ArduSub's RC failsafe do on the
    boats (paper Section 4.1): without fresh commands for `timeout_s` [s, simulation time],
    the waterjets go to neutral and the thrusters to 1500 us, instead of the last command
    being held for ever. The neutral commands are published on the world's own bus only.
    """
    from ..messages import JoystickCommand, RcCommand

    t = runner.t
    ub, ab = runner.usv_bus, runner.auv_bus
    j = ub.latest.get("/Joy_u")
    if j is not None and t - j.stamp > timeout_s and (j.joy_u, j.joy_r) != (0.0, 0.0):
        n = JoystickCommand(t, "usv/failsafe", 0.0, 0.0)
        ub.publish("/Joy_u", n)
        ub.publish("/Joy_r", n)
    for c in (3, 4, 5):
        rc = ab.latest.get(f"/rc_channel{c}")
        if rc is not None and t - rc.stamp > timeout_s and getattr(rc, f"ch{c}_pwm_us") != 1500:
            ab.publish(f"/rc_channel{c}", RcCommand(t, "auv/failsafe"))


def _merge_totals(a: dict, b: dict) -> dict:
    out = dict(a)
    for k, v in b.items():
        out[k] = out.get(k, 0) + v
    return out


# --------------------------------------------------------------------------- orchestration
def _scenario_ref(scenario, tmp: Path) -> str:
    """A name or path the child processes can load: a file of the (possibly edited) scenario."""
    if isinstance(scenario, (str, os.PathLike)):
        return str(scenario)
    data = scenario.model_dump(mode="json") if hasattr(scenario, "model_dump") else scenario
    p = tmp / "scenario.yaml"
    p.write_text(json.dumps(data), encoding="utf-8")  # JSON is YAML
    return str(p)


class DistributedRun:
    """The three processes of one distributed run on 127.0.0.1 (start, kill, restart, wait, stop).

    Every process gets its own free port, listens there and connects to the others; with
    ``secure`` a throw-away fleet CA and certificates are made in a temporary directory and the
    links are mutual TLS with the fleet ACL. Always use it as a context manager (or call
    `stop`): every process it started is stopped.
    """

    def __init__(self, scenario, seed: int | None, out_dir: str | os.PathLike, *, speed: float = 1.0,
                 secure: bool = True, lease_s: float = 10.0, python: str | None = None,
                 extra_env: dict | None = None, log_dir: str | os.PathLike | None = None,
                 figures: bool = True, mcap: bool = False, rmw_zenoh: bool = False) -> None:
        from ..stack.zenoh_config import endpoint, free_port

        self._tmp = tempfile.TemporaryDirectory(prefix="seatandem-dist-")
        tmp = Path(self._tmp.name)
        self.scenario_ref = _scenario_ref(scenario, tmp)
        self.seed = seed
        self.out_dir = Path(out_dir)
        self.speed = speed
        self.lease_s = lease_s
        self.figures, self.mcap, self.rmw_zenoh = figures, mcap, rmw_zenoh
        self.python = python or sys.executable
        self.tls_dir = None
        if secure:
            from ..stack.certs import make_fleet

            self.tls_dir = make_fleet(tmp / "fleet", PARTICIPANTS).directory
        self.ports = {n: free_port() for n in (WORLD, USV, AUV)}
        self.endpoints = {n: endpoint(p, tls=secure) for n, p in self.ports.items()}
        self.log_dir = Path(log_dir) if log_dir is not None else tmp / "logs"
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.env = dict(os.environ, **(extra_env or {}))
        self.procs: dict[str, subprocess.Popen] = {}
        self._logs: list = []

    def args(self, name: str) -> list[str]:
        others = [self.endpoints[n] for n in self.endpoints if n != name]
        common = ["--scenario", self.scenario_ref, "--listen", self.endpoints[name], "--lease-s", str(self.lease_s)]
        for e in others:
            common += ["--connect", e]
        if self.tls_dir is not None:
            common += ["--tls-dir", str(self.tls_dir)]
        if self.rmw_zenoh:
            common += ["--rmw-zenoh"]
        if name == WORLD:
            out = ["world", *common, "--speed", str(self.speed), "--out", str(self.out_dir), "--json"]
            out += [] if self.figures else ["--no-figures"]
            out += ["--log"] if self.mcap else []
            if self.seed is not None:
                out += ["--seed", str(self.seed)]
            return out
        return ["vehicle", name, *common, "--json"]

    def start(self, name: str) -> subprocess.Popen:
        if name in self.procs and self.procs[name].poll() is None:
            raise RuntimeError(f"{name} is already running")
        f = open(self.log_dir / f"{name}.log", "ab")
        self._logs.append(f)
        p = subprocess.Popen([self.python, "-m", "seatandem", *self.args(name)], stdout=f, stderr=subprocess.STDOUT,
                             env=self.env, start_new_session=True)
        self.procs[name] = p
        return p

    def start_all(self) -> None:
        for n in (USV, AUV, WORLD):
            self.start(n)

    def kill(self, name: str, sig: int = signal.SIGKILL) -> None:
        p = self.procs.get(name)
        if p is not None and p.poll() is None:
            os.kill(p.pid, sig)
            if sig in (signal.SIGKILL, signal.SIGTERM):
                p.wait(10)

    def wait_world(self, timeout: float) -> int:
        return self.procs[WORLD].wait(timeout)

    def log(self, name: str) -> str:
        try:
            return (self.log_dir / f"{name}.log").read_text(errors="replace")
        except OSError:
            return ""

    def stop(self, grace_s: float = 10.0) -> None:
        """Stop every process this run started: let the vehicles finish, then terminate, then kill."""
        deadline = time.monotonic() + grace_s
        for p in self.procs.values():
            left = max(0.0, deadline - time.monotonic())
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(left)
        for p in self.procs.values():
            if p.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(p.pid, signal.SIGCONT)
                    p.terminate()
        for p in self.procs.values():
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5)
        for f in self._logs:
            f.close()
        self._logs.clear()

    def close(self) -> None:
        self.stop()
        self._tmp.cleanup()

    def __enter__(self) -> "DistributedRun":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def run_distributed(scenario, seed: int | None, out_dir: str | os.PathLike, *, speed: float = 1.0,
                    secure: bool = True, lease_s: float = 10.0, timeout_s: float | None = None,
                    figures: bool = True, mcap: bool = True) -> dict:
    """Run the mission as three processes on loopback; returns (and the world writes) summary.json.

    The world also writes mission.csv, report.html with the figures and (``mcap``) mission.mcap:
    every topic the world's buses carry (sensors, actuators, what the vehicles route to it) and
    the ground truth.

    `scenario` is a `Scenario`, a built-in name or a YAML path. `timeout_s` bounds the wall time
    (default: the scenario's max duration / speed + 120 s). Every process is stopped at the end.
    """
    from .scenario import load_scenario

    sc = load_scenario(scenario) if isinstance(scenario, (str, os.PathLike)) or scenario is None else scenario
    if timeout_s is None:
        timeout_s = sc.time.max_duration_s / speed + 120.0
    out_dir = Path(out_dir)
    with DistributedRun(sc, seed, out_dir, speed=speed, secure=secure, lease_s=lease_s, figures=figures,
                        mcap=mcap) as run:
        run.start_all()
        try:
            rc = run.wait_world(timeout_s)
        except subprocess.TimeoutExpired:
            raise TransportError(f"the distributed run did not finish within {timeout_s:.0f} s") from None
        if rc != 0:
            raise TransportError(f"the world process failed (exit {rc}):\n{run.log(WORLD)[-2000:]}")
        run.stop()
        p = out_dir / "summary.json"
        try:
            return json.loads(p.read_text())
        except (OSError, ValueError) as exc:
            raise TransportError(f"the world wrote no readable {p}: {exc}") from None
