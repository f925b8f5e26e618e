"""`seatandem gcs`: the ground station (paper Figs 10, 12) on the Zenoh network, shown in Foxglove.

Joins the fleet as participant ``gcs`` (its certificate's name with ``--tls-dir``: the access
control lets it put only /command), listens to what the routes send a ground station (both
vehicles' odometry and mission states, /target and /target_ack, the USV's GPS, LiDAR obstacles,
sonar detections, the paths, the world's /clock in software in the loop) and serves them on a
foxglove-sdk WebSocket server on 127.0.0.1 (``--foxglove-port``, default 8765; open
``ws://127.0.0.1:8765`` in Foxglove):

- ``/scene`` (foxglove.SceneUpdate, frame ``map``: x east, y north, z up, converted from NED
  here): both vehicles, the target, sonar detections, obstacles, the coverage and USV paths;
- ``/map/usv``, ``/map/auv``, ``/map/target`` (foxglove.LocationFix) for the Map panel;
- ``/plot/states`` (JSON) for the Plot and State Transitions panels: time, both mission states
  (name and code), both positions, headings, the target and the transport counters.

Commands: a Foxglove client may publish JSON ``{"vehicle": "usv"|"auv"|"all", "command":
"abort"|"hold"|"resume"}`` on ``/gcs/command`` (Publish panel); ``--send CMD --vehicle V`` sends
one from the command line. Either way it goes out as /command (reliable, BLOCK), stamped with
the world's clock when there is one (software in the loop), else UTC, which is what the
vehicles' mission state machines compare.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import threading
import time
from typing import Any

from ._common import add_json, to_jsonable
from .vehicle import add_network_options, key_scheme, network_settings

COMMANDS = ("abort", "hold", "resume")
VEHICLES = ("usv", "auv", "all")
STATE_CODES = {"DP_WAIT": 0, "TRANSIT": 1, "DP_STANDOFF": 2, "MANUAL": 3, "IDLE": 0, "COVERAGE": 1,
               "TARGET_FOUND": 2, "NO_TARGET": 3, "HOLD": 4, "ABORTED": 5}


def _enu(north: float, east: float, down: float = 0.0) -> tuple[float, float, float]:
    """NED -> the ``map`` frame shown in Foxglove (ENU, REP-103)."""
    return float(east), float(north), float(-down)


class GroundStation:
    """The ground station's state, its Foxglove channels and its command path."""

    def __init__(self, bus, origin=None, foxglove_port: int | None = 8765) -> None:
        from .. import messages as m

        self.bus = bus
        self.origin = origin
        self.lock = threading.Lock()
        self.clock = math.nan
        self.poses: dict[str, Any] = {}
        self.states: dict[str, str] = {}
        self.target = None
        self.acks = 0
        self.detections: list[tuple[float, float]] = []
        self.obstacles: list = []
        self.paths: dict[str, Any] = {}
        self.usv_fix = None
        self.commands_sent: list[dict] = []
        self.updates = 0
        subs = {
            "/clock": (m.MissionState, self._on_clock),
            "/usv/odometry": (m.Odometry, lambda t, x: self._pose("usv", x)),
            "/odometry": (m.Odometry, lambda t, x: self._pose("auv", x)),
            "/usv/mission_state": (m.MissionState, lambda t, x: self._state("usv", x)),
            "/auv/mission_state": (m.MissionState, lambda t, x: self._state("auv", x)),
            "/target": (m.Target, self._on_target),
            "/target_ack": (m.TargetAck, self._on_ack),
            "/sonar_detections": (m.Target, self._on_detection),
            "/obstacles": (m.ObstacleList, self._on_obstacles),
            "/usv_gps": (m.GnssFix, self._on_fix),
            "/usv/path": (m.Path, lambda t, x: self._path("usv_path", x)),
            "/usv/active_path": (m.Path, lambda t, x: self._path("usv_active_path", x)),
            "/path_coverage": (m.Path, lambda t, x: self._path("coverage", x)),
        }
        for topic, (ty, cb) in subs.items():
            bus.subscribe(topic, ty, cb)
        bus.set_clock(self.now)  # ages by the world's clock in software in the loop, else UTC
        self.server = None
        self.channels: dict[str, Any] = {}
        if foxglove_port is not None:
            self._start_foxglove(foxglove_port)

    # ------------------------------------------------------------------ inputs
    def _on_clock(self, topic, msg) -> None:
        self.clock = msg.stamp

    def _pose(self, who, odo) -> None:
        self.poses[who] = odo
        self._changed()

    def _state(self, who, ms) -> None:
        self.states[who] = ms.state
        self._changed()

    def _on_target(self, topic, t) -> None:
        self.target = t
        self._changed()

    def _on_ack(self, topic, a) -> None:
        self.acks += 1

    def _on_detection(self, topic, d) -> None:
        self.detections.append((d.north, d.east))
        del self.detections[:-500]

    def _on_obstacles(self, topic, ol) -> None:
        self.obstacles = list(ol.obstacles)

    def _on_fix(self, topic, fix) -> None:
        self.usv_fix = fix

    def _path(self, name, p) -> None:
        self.paths[name] = p

    # ------------------------------------------------------------------ commands
    def now(self) -> float:
        return self.clock if math.isfinite(self.clock) else time.time()

    def send(self, command: str, vehicle: str = "all") -> dict:
        """Publish a /command to the vehicles (abort, hold, resume)."""
        from .. import messages as m
        from ..errors import ConfigError

        if command not in COMMANDS:
            raise ConfigError(f"command must be one of {COMMANDS}, got {command!r}")
        if vehicle not in VEHICLES:
            raise ConfigError(f"vehicle must be one of {VEHICLES}, got {vehicle!r}")
        stamp = self.now()
        if self.commands_sent and stamp <= self.commands_sent[-1]["stamp"]:
            stamp = self.commands_sent[-1]["stamp"] + 1e-3  # strictly increasing: the missions ignore older
        self.bus.publish("/command", m.Command(stamp, "gcs", vehicle, command))
        rec = {"stamp": stamp, "vehicle": vehicle, "command": command}
        self.commands_sent.append(rec)
        return rec

    def on_client_command(self, data: bytes) -> None:
        """A Foxglove client's message on /gcs/command: JSON {vehicle, command}. Bad input is ignored."""
        try:
            d = json.loads(bytes(data).decode("utf-8"))
            self.send(str(d.get("command")), str(d.get("vehicle", "all")))
        except Exception as exc:  # a client's typo must not stop the ground station
            print(f"gcs: ignored a client command: {exc}", file=sys.stderr)

    # ------------------------------------------------------------------ Foxglove
    def _start_foxglove(self, port: int) -> None:
        import foxglove
        from foxglove.channels import LocationFixChannel, SceneUpdateChannel
        from foxglove.websocket import Capability

        gs = self

        class Listener:
            def __init__(self) -> None:
                self.client_topics: dict[int, str] = {}

            def on_client_advertise(self, client, channel) -> None:
                self.client_topics[channel.id] = channel.topic

            def on_client_unadvertise(self, client, client_channel_id) -> None:
                self.client_topics.pop(client_channel_id, None)

            def on_message_data(self, client, client_channel_id, data) -> None:
                if self.client_topics.get(client_channel_id) == "/gcs/command":
                    gs.on_client_command(data)

        self.listener = Listener()
        self.server = foxglove.start_server(name="seatandem gcs", host="127.0.0.1", port=port,
                                            capabilities=[Capability.ClientPublish], supported_encodings=["json"],
                                            server_listener=self.listener)
        self.channels = {
            "scene": SceneUpdateChannel("/scene"),
            "usv": LocationFixChannel("/map/usv"),
            "auv": LocationFixChannel("/map/auv"),
            "target": LocationFixChannel("/map/target"),
            "states": foxglove.Channel("/plot/states", message_encoding="json"),
        }

    @property
    def port(self) -> int | None:
        return self.server.port if self.server is not None else None

    def _changed(self) -> None:
        self.updates += 1

    def _latlon(self, north, east):
        if self.origin is None:
            return math.nan, math.nan
        la, lo, _ = self.origin.to_wgs84(north, east, 0.0)
        return float(la), float(lo)

    def snapshot(self) -> dict:
        """The current picture: states, poses, target (what /plot/states carries)."""
        s: dict[str, Any] = {"t": self.now(), "acks": self.acks, "commands": len(self.commands_sent)}
        for who in ("usv", "auv"):
            st = self.states.get(who)
            s[f"{who}_state"] = st
            s[f"{who}_state_code"] = STATE_CODES.get(st, -1) if st else -1
            o = self.poses.get(who)
            if o is not None:
                s[f"{who}_north"], s[f"{who}_east"], s[f"{who}_down"], s[f"{who}_yaw"] = o.north, o.east, o.down, o.yaw
        if self.target is not None:
            s["target_north"], s["target_east"], s["target_id"] = self.target.north, self.target.east, \
                self.target.target_id
        s["transport"] = self.bus.totals()
        return to_jsonable(s)

    def publish_foxglove(self) -> None:
        """Log the current picture on the Foxglove channels."""
        if self.server is None:
            return
        from foxglove.messages import (Color, CubePrimitive, LinePrimitive, LocationFix, Point3, Pose, Quaternion,
                                       SceneEntity, SceneUpdate, SpherePrimitive, Vector3)

        def pose(n, e, d=0.0, yaw=0.0):
            x, y, z = _enu(n, e, d)
            h = math.pi / 2 - yaw  # NED yaw (from north, clockwise) -> ENU yaw
            return Pose(position=Vector3(x=x, y=y, z=z),
                        orientation=Quaternion(x=0.0, y=0.0, z=math.sin(h / 2), w=math.cos(h / 2)))

        ents = []
        colors = {"usv": Color(r=1.0, g=0.5, b=0.0, a=1.0), "auv": Color(r=0.0, g=0.6, b=1.0, a=1.0)}
        for who, o in self.poses.items():
            size = (8.0, 2.5, 1.0) if who == "usv" else (0.5, 0.34, 0.25)
            ents.append(SceneEntity(frame_id="map", id=who, cubes=[CubePrimitive(
                pose=pose(o.north, o.east, o.down, o.yaw), size=Vector3(x=size[0], y=size[1], z=size[2]),
                color=colors.get(who))]))
        if self.target is not None:
            t = self.target
            ents.append(SceneEntity(frame_id="map", id="target", spheres=[SpherePrimitive(
                pose=pose(t.north, t.east, t.down), size=Vector3(x=1.0, y=1.0, z=1.0),
                color=Color(r=1.0, g=0.0, b=0.0, a=1.0))]))
        if self.detections:
            ents.append(SceneEntity(frame_id="map", id="detections", spheres=[SpherePrimitive(
                pose=pose(n, e), size=Vector3(x=0.3, y=0.3, z=0.3), color=Color(r=1.0, g=1.0, b=0.0, a=0.8))
                for n, e in self.detections[-200:]]))
        if self.obstacles:
            ents.append(SceneEntity(frame_id="map", id="obstacles", cubes=[CubePrimitive(
                pose=pose(o.north, o.east), size=Vector3(x=2 * o.half_east_m, y=2 * o.half_north_m, z=1.0),
                color=Color(r=0.5, g=0.5, b=0.5, a=0.7)) for o in self.obstacles]))
        for name, p in self.paths.items():
            w = getattr(p, "waypoints", None)
            if w is None or len(w) < 2:
                continue
            pts = [Point3(x=float(r[1]), y=float(r[0]), z=-float(r[2]) if len(r) > 2 else 0.0) for r in w]
            ents.append(SceneEntity(frame_id="map", id=name, lines=[LinePrimitive(
                points=pts, thickness=0.2, color=Color(r=0.2, g=0.9, b=0.2, a=1.0))]))
        self.channels["scene"].log(SceneUpdate(entities=ents))
        for who, o in self.poses.items():
            if who == "usv" and self.usv_fix is not None:
                la, lo = self.usv_fix.lat_deg, self.usv_fix.lon_deg
            else:
                la, lo = self._latlon(o.north, o.east)
            if math.isfinite(la) and math.isfinite(lo):
                self.channels[who].log(LocationFix(frame_id=who, latitude=la, longitude=lo, altitude=-o.down))
        if self.target is not None:
            la, lo = self.target.lat_deg, self.target.lon_deg
            if not (math.isfinite(la) and math.isfinite(lo)):
                la, lo = self._latlon(self.target.north, self.target.east)
            if math.isfinite(la) and math.isfinite(lo):
                self.channels["target"].log(LocationFix(frame_id="target", latitude=la, longitude=lo, altitude=0.0))
        self.channels["states"].log(self.snapshot())

    def close(self) -> None:
        if self.server is not None:
            self.server.stop()
            self.server = None


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("gcs", help="ground station: join the vehicles' network, show them in Foxglove, send commands",
                       description="Join the Zenoh network as the ground station, serve both vehicles live to "
                       "Foxglove (WebSocket on 127.0.0.1) and send abort / hold / resume commands "
                       "(--send, or a Foxglove client publishing JSON {vehicle, command} on /gcs/command).")
    add_network_options(p)
    p.add_argument("--scenario", default="pyhajarvi",
                   help="scenario whose origin maps NED to latitude/longitude (default %(default)s)")
    p.add_argument("--foxglove-port", type=int, default=8765, help="Foxglove WebSocket port on 127.0.0.1 "
                   "(0: any free port; -1: no server) (default %(default)s)")
    p.add_argument("--send", choices=COMMANDS, help="send this command once the vehicles are reachable")
    p.add_argument("--vehicle", choices=VEHICLES, default="all", help="who --send addresses (default %(default)s)")
    p.add_argument("--duration", type=float, default=None, help="stop after this many seconds (default: run until "
                   "interrupted; with --send and no --duration: exit once sent)")
    p.add_argument("--rate-hz", type=float, default=10.0, help="Foxglove update rate (default %(default)s)")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..errors import ConfigError
    from ..geodesy import LocalNed
    from ..sim.distributed import AUV, USV, WORLD, fleet_routes
    from ..sim.scenario import load_scenario
    from ..stack.zenoh_bus import ZenohBus

    if not args.rate_hz > 0:
        raise ConfigError(f"--rate-hz must be > 0, got {args.rate_hz}")
    if args.duration is not None and not args.duration > 0:
        raise ConfigError(f"--duration must be > 0, got {args.duration}")
    sc = load_scenario(args.scenario)
    settings = network_settings("gcs", args)
    bus = ZenohBus("gcs", fleet_routes(), settings=settings, scheme=key_scheme(args))
    gs = None
    try:
        gs = GroundStation(bus, LocalNed(sc.origin.lat_deg, sc.origin.lon_deg),
                           None if args.foxglove_port < 0 else args.foxglove_port)
        out: dict[str, Any] = {"foxglove_port": gs.port}
        if not args.json and gs.port is not None:
            print(f"gcs: Foxglove at ws://127.0.0.1:{gs.port}", file=sys.stderr)
        t0 = time.monotonic()
        end = t0 + args.duration if args.duration is not None else math.inf
        sent = False
        period = 1.0 / args.rate_hz
        next_pub = t0
        while time.monotonic() < end:
            bus.poll(timeout=0.01)
            if args.send and not sent:
                want = [USV, AUV] if args.vehicle == "all" else [args.vehicle]
                if set(want) <= set(bus.peers):
                    time.sleep(0.3)  # their subscriptions reach us
                    bus.poll()
                    # software in the loop: stamp with the world's clock, so wait for its first /clock
                    # (a UTC stamp would make the missions ignore every later world-clock command)
                    t_clock = time.monotonic() + 5.0
                    while WORLD in bus.peers and not math.isfinite(gs.clock) and time.monotonic() < t_clock:
                        bus.poll(timeout=0.05)
                    out["sent"] = gs.send(args.send, args.vehicle)
                    bus.flush(5.0)
                    sent = True
                    if args.duration is None:
                        break
            if time.monotonic() >= next_pub:
                next_pub += period
                gs.publish_foxglove()
        if args.send and not sent:
            raise ConfigError(f"--send {args.send}: {args.vehicle} never became reachable (peers: {sorted(bus.peers)})")
        out["snapshot"] = gs.snapshot()
        print(json.dumps(to_jsonable(out)) if args.json else
              "\n".join(f"{k:16s} {v}" for k, v in to_jsonable(out).items()))
        return 0
    finally:
        if gs is not None:
            gs.close()
        bus.close()
