"""`seatandem detect sonar|lidar`: run a simulated sensor in a scene, detect, write Fig 7/8 and a JSON.

Scene file (YAML, validated; unknown keys and bad values are errors naming the key path).
All keys are optional; units are in the names (SI, degrees only where it says ``_deg``)::

    world:                      # sensors.world.World
      depth_m: 4.0              # bottom depth at the origin [m, positive down]
      slope_north: 0.0          # bottom slope [m/m] (depth grows by slope * metres north)
      slope_east: 0.0
      bottom_db: -33.0          # Lambert backscatter strength of the bottom [dB]
      surface_db: -45.0
      solids:                   # each with a `type`: buoy | cylinder | box | sphere
        - {type: buoy, north: 6.0, east: 0.5}          # + float_radius_m, freeboard_m, draft_m, ...
        - {type: cylinder, north: 20, east: -5, radius_m: 0.3, z_top_m: -2.0, z_bottom_m: 4.0}
        - {type: box, north: 25, east: 5, down: -0.5, half_length_m: 3, half_width_m: 1.2,
           half_height_m: 1.0, yaw_deg: 30, optical: 0.8}
        - {type: sphere, north: 10, east: 10, down: -0.3, radius_m: 0.5}
    vehicle:                    # start pose and a straight pass
      north: 0.0                # [m]
      east: 0.0
      depth_m: 1.5              # sonar: AUV depth [m]; LiDAR: ignored (USV at the surface)
      heading_deg: 0.0          # NED heading, from north clockwise
      speed_mps: 0.0            # straight pass along the heading (0: static)
    sonar: {sweeps: 5, ...}     # + any sensors.sonar.MicronParams field (range_m, step_deg, ...)
    lidar: {frames: 5, ...}     # + any sensors.lidar.Mrs1000Params field (rain_prob, ...)
    detection: {...}            # any perception.config.DetectionConfig field

Outputs in --out DIR (written atomically): ``fig7_sonar.png`` or ``fig8_lidar.png`` and
``detections.json`` (per sweep/frame: raw Algorithm 2 targets, reported targets; truth; the
errors of the last reported targets to the nearest truth solid).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from ._common import add_json, emit


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("detect", help="target detection with the simulated sonar or LiDAR (paper Figs 7-8)",
                       description="Run the simulated Micron sonar or MRS1000 LiDAR in a scene (a static "
                       "vehicle or a straight pass), detect targets with Algorithms 1-2 (+ confirmation) "
                       "and write the Fig 7 / Fig 8 analogue and a JSON of detections, truth and errors.")
    s = p.add_subparsers(dest="detect_command", metavar="SENSOR")
    s.required = True
    for name, helptext in (("sonar", "AUV + Tritech Micron, Algorithm 1 + 2 (Fig 7)"),
                           ("lidar", "USV + SICK MRS1000, 3-D -> 2-D + Algorithm 2 (Fig 8)")):
        q = s.add_parser(name, help=helptext, description=helptext + ". The scene YAML keys are in "
                         "`seatandem.cli.detect`'s docstring; without --scenario a built-in scene is used.")
        q.add_argument("--scenario", metavar="FILE.yaml", help="scene file (default: a built-in scene)")
        q.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
        q.add_argument("--out", required=True, metavar="DIR", help="output directory (written only on success)")
        add_json(q)
        q.set_defaults(func=_run, sensor=name)


# ----------------------------------------------------------------------------------- scene model
def _models():
    from typing import Annotated, Literal

    from pydantic import BaseModel, ConfigDict, Field

    class _M(BaseModel):
        model_config = ConfigDict(extra="forbid")

    class BuoyM(_M):
        type: Literal["buoy"]
        north: float
        east: float
        float_radius_m: float = 0.15
        freeboard_m: float = 0.3
        draft_m: float = 0.3
        line_radius_m: float = 0.01
        sinker_half_m: float = 0.15
        acoustic_db: float = -5.0
        line_acoustic_db: float = -12.0
        sinker_acoustic_db: float = -10.0
        optical: float = 0.8

    class CylM(_M):
        type: Literal["cylinder"]
        north: float
        east: float
        radius_m: float
        z_top_m: float
        z_bottom_m: float
        acoustic_db: float = -10.0
        optical: float = 0.3

    class BoxM(_M):
        type: Literal["box"]
        north: float
        east: float
        down: float
        half_length_m: float
        half_width_m: float
        half_height_m: float
        yaw_deg: float = 0.0
        acoustic_db: float = -10.0
        optical: float = 0.5

    class SphM(_M):
        type: Literal["sphere"]
        north: float
        east: float
        down: float
        radius_m: float
        acoustic_db: float = -10.0
        optical: float = 0.3

    Solid = Annotated[BuoyM | CylM | BoxM | SphM, Field(discriminator="type")]

    class WorldM(_M):
        depth_m: float = 4.0
        slope_north: float = 0.0
        slope_east: float = 0.0
        bottom_db: float = -33.0
        surface_db: float = -45.0
        solids: list[Solid] = Field(default_factory=list)

    class VehicleM(_M):
        north: float = 0.0
        east: float = 0.0
        depth_m: float = 1.5
        heading_deg: float = 0.0
        speed_mps: float = 0.0

    class SceneM(_M):
        world: WorldM | None = None
        vehicle: VehicleM = Field(default_factory=VehicleM)
        sonar: dict[str, Any] = Field(default_factory=dict)
        lidar: dict[str, Any] = Field(default_factory=dict)
        detection: dict[str, Any] = Field(default_factory=dict)

    return SceneM


def _dataclass_from(cls, values: dict, where: str, skip: tuple = ()):
    """Build a frozen params dataclass from a YAML mapping, naming unknown keys and bad values."""
    import dataclasses

    from pydantic import TypeAdapter, ValidationError

    from ..errors import ConfigError

    fields = {f.name: f for f in dataclasses.fields(cls)}
    kw = {}
    types = {"float": float, "int": int, "bool": bool, "str": str}
    for k, v in values.items():
        if k in skip:
            continue
        if k not in fields:
            raise ConfigError(f"{where}.{k}: unknown key (allowed: {', '.join(sorted(set(fields) | set(skip)))})")
        t = fields[k].type
        py = types.get(t if isinstance(t, str) else getattr(t, "__name__", ""), None)
        try:
            if py is not None:
                kw[k] = TypeAdapter(py).validate_python(v, strict=py in (bool, int))
            elif "tuple" in str(t):
                kw[k] = tuple(TypeAdapter(list[float]).validate_python(v))
            else:
                kw[k] = v
        except ValidationError as exc:
            raise ConfigError(f"{where}.{k}: {exc.errors()[0]['msg']}, got {v!r}") from None
    try:
        return cls(**kw)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def load_scene(path: str | None, sensor: str) -> dict:
    """The validated scene as built objects: world, vehicle dict, sensor params, detection config."""
    import yaml
    from pydantic import ValidationError

    from ..errors import ConfigError
    from ..perception.config import DetectionConfig
    from ..sensors.lidar import Mrs1000Params
    from ..sensors.sonar import MicronParams
    from ..sensors.world import Box, Buoy, Cylinder, Sphere, World

    raw: dict = {}
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise ConfigError(f"--scenario: no such file {path!r}")
        try:
            raw = yaml.safe_load(p.read_text()) or {}
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
            raise ConfigError(f"{path}: not valid YAML{where} ({getattr(exc, 'problem', None) or 'parse error'})") from None
        if not isinstance(raw, dict):
            raise ConfigError(f"{path}: the scene must be a mapping of keys, got {type(raw).__name__}")
    try:
        scene = _models().model_validate(raw)
    except ValidationError as exc:
        from ..sim.scenario import validation_message

        e = exc.errors()[0]
        loc = ".".join(str(x) for x in e["loc"])
        raise ConfigError(f"{path or 'scene'}: {loc}: {validation_message(e)}") from None
    if scene.world is None:
        scene = _models().model_validate({**raw, "world": _default_world(sensor)})
    solids = []
    for i, s in enumerate(scene.world.solids):
        d = s.model_dump()
        kind = d.pop("type")
        try:
            if kind == "buoy":
                solids.append(Buoy(**d, name=f"buoy{i}"))
            elif kind == "cylinder":
                solids.append(Cylinder(**d, name=f"cylinder{i}"))
            elif kind == "box":
                yaw = math.radians(d.pop("yaw_deg"))
                solids.append(Box(**d, yaw=yaw, name=f"box{i}"))
            else:
                solids.append(Sphere(**d, name=f"sphere{i}"))
        except ConfigError as exc:
            raise ConfigError(f"world.solids.{i}: {exc}") from None
    w = scene.world.model_dump(exclude={"solids"})
    try:
        world = World(**w, solids=tuple(solids))
    except ConfigError as exc:
        raise ConfigError(f"world: {exc}") from None
    sonar_cfg = dict(scene.sonar)
    lidar_cfg = dict(scene.lidar)
    sweeps = sonar_cfg.get("sweeps", 5)
    frames_ = lidar_cfg.get("frames", 5)
    for name, v in (("sonar.sweeps", sweeps), ("lidar.frames", frames_)):
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 1000:
            raise ConfigError(f"{name}: must be an integer in 1..1000, got {v!r}")
    out = {"world": world, "vehicle": scene.vehicle.model_dump(), "sweeps": sweeps, "frames": frames_,
           "sonar": _dataclass_from(MicronParams, sonar_cfg, "sonar", skip=("sweeps",)),
           "lidar": _dataclass_from(Mrs1000Params, lidar_cfg, "lidar", skip=("frames",)),
           "detection": _dataclass_from(DetectionConfig, scene.detection, "detection")}
    v = out["vehicle"]
    for k, val in v.items():
        if not math.isfinite(val):
            raise ConfigError(f"vehicle.{k}: must be finite, got {val!r}")
    if v["speed_mps"] < 0 or v["speed_mps"] > 10:
        raise ConfigError(f"vehicle.speed_mps: must be in 0..10 m/s, got {v['speed_mps']!r}")
    return out


def _default_world(sensor: str) -> dict:
    if sensor == "sonar":  # the field test (Section 4.3): a buoy ahead in a 4 m deep lake
        return {"depth_m": 4.0, "slope_north": 0.02, "bottom_db": -33.0,
                "solids": [{"type": "buoy", "north": 6.5, "east": 1.0}]}
    return {"depth_m": 5.0, "solids": [
        {"type": "box", "north": 25.0, "east": 6.0, "down": -0.5, "half_length_m": 3.0, "half_width_m": 1.2,
         "half_height_m": 1.0, "yaw_deg": 30.0, "optical": 0.8},
        {"type": "box", "north": 5.0, "east": -22.0, "down": -0.2, "half_length_m": 15.0, "half_width_m": 1.5,
         "half_height_m": 0.7, "yaw_deg": 0.0, "optical": 0.4},
        {"type": "cylinder", "north": 12.0, "east": 15.0, "radius_m": 0.3, "z_top_m": -2.5, "z_bottom_m": 5.0},
        {"type": "buoy", "north": 18.0, "east": -6.0, "float_radius_m": 0.4, "freeboard_m": 0.8}]}


# ----------------------------------------------------------------------------------- runs
def _truth(world) -> list[dict]:
    from ..sensors.world import Box

    out = []
    for s in world.solids:
        d = {"name": s.name, "type": type(s).__name__.lower(), "north": s.centre_ne[0], "east": s.centre_ne[1]}
        if isinstance(s, Box):
            d["corners"] = s.corners_ne().tolist()
        out.append(d)
    return out


def _tdict(t) -> dict:
    return {"north": t.north, "east": t.east, "extent_m": t.extent_m, "hits": t.hits,
            "confirmations": t.confirmations, "target_id": t.target_id, "stamp": t.stamp}


def _errors(targets: list[dict], truth: list[dict], world) -> list[dict]:
    from ..bench.perception import box_distance
    from ..sensors.world import Box

    out = []
    for t in targets:
        best = None
        for s, tr in zip(world.solids, truth):
            d_c = math.hypot(t["north"] - tr["north"], t["east"] - tr["east"])
            d = box_distance(s, (t["north"], t["east"])) if isinstance(s, Box) else d_c
            if best is None or d < best["error_m"]:
                best = {"target_id": t["target_id"], "truth": tr["name"], "error_m": d, "to_centre_m": d_c}
        out.append(best or {"target_id": t["target_id"], "truth": None, "error_m": math.nan, "to_centre_m": math.nan})
    return out


def _run_sonar(sc: dict, rng) -> tuple[dict, dict]:
    import numpy as np

    from ..perception.sonar import SonarDetector
    from ..sensors.sonar import MicronSonar, run_sonar

    p = sc["sonar"]
    v = sc["vehicle"]
    yaw = math.radians(v["heading_deg"])
    c, s = math.cos(yaw), math.sin(yaw)

    def pose_at(t: float):
        return (v["north"] + v["speed_mps"] * t * c, v["east"] + v["speed_mps"] * t * s, v["depth_m"], yaw)

    sonar = MicronSonar(p)
    det = SonarDetector(sc["detection"], mount_xy_frd=p.mount_xyz_frd[:2], mount_yaw=p.mount_yaw)
    n_pass = len(p.bearings)
    n_pings = n_pass + (sc["sweeps"] - 1) * (n_pass - 1) if not p.continuous else sc["sweeps"] * n_pass
    pings = run_sonar(sonar, sc["world"], pose_at, (n_pings - 0.5) * p.ping_period_s, rng)
    sweeps, beams_of = [], []
    cur = []
    for beam, pose in pings:
        out = det.add(beam, pose)
        if out is not None:
            sweeps.append(out)
            beams_of.append(cur)
            cur = []
        cur.append(beam)
    last = det.flush()
    if last is not None:
        sweeps.append(last)
        beams_of.append(cur)
    truth = _truth(sc["world"])
    final = [_tdict(t) for t in sweeps[-1].targets] if sweeps else []
    data = {"sensor": "sonar", "sweeps": [{"stamp": sw.stamp, "beams": len(sw.bearings), "skipped": sw.skipped,
                                           "raw": [_tdict(t) for t in sw.raw],
                                           "targets": [_tdict(t) for t in sw.targets]} for sw in sweeps],
            "targets": final, "truth": truth, "errors": _errors(final, truth, sc["world"])}
    sw = sweeps[-1]
    beams = beams_of[-1]
    from ..perception.detection import scan_to_ned

    fig = dict(bearings=sw.bearings, ranges_m=beams[0].ranges_m, intensities=np.stack([b.intensities for b in beams]),
               peaks=sw.peaks, points_ned=scan_to_ned(sw.points_flu, sw.poses), poses=sw.poses,
               raw_targets=[_tdict(t) for t in sw.raw], targets=final, truth=truth,
               track=np.array([pose_at(b.stamp)[:2] for b, _ in pings]),
               blanking_m=sc["detection"].blanking_m, threshold=sc["detection"].threshold)
    return data, fig


def _run_lidar(sc: dict, rng) -> tuple[dict, dict]:
    from ..perception.lidar import LidarDetector, scan_points_3d, stack_layers
    from ..sensors.lidar import Mrs1000

    p = sc["lidar"]
    v = sc["vehicle"]
    yaw = math.radians(v["heading_deg"])
    c, s = math.cos(yaw), math.sin(yaw)
    lidar = Mrs1000(p)
    mount = (p.mount_xyz_frd[0], p.mount_xyz_frd[1], p.mount_yaw)
    det = LidarDetector(sc["detection"], mount=mount)
    n_layers = len(p.layers_deg)
    frames_ = []
    t = 0.0
    k = 0
    while len(frames_) < sc["frames"]:
        pose4 = (v["north"] + v["speed_mps"] * t * c, v["east"] + v["speed_mps"] * t * s, 0.0, yaw)
        tel = lidar.sample(t, pose4, sc["world"], rng)
        if tel is not None:
            out = det.add(tel, (pose4[0], pose4[1], yaw))
            if out is not None:
                frames_.append(out)
            k += 1
        t = lidar.next_time
    last = frames_[-1]
    truth = _truth(sc["world"])
    final = [_tdict(x) for x in last.targets]
    obs = [{"north": o.north, "east": o.east, "half_north_m": o.half_north_m, "half_east_m": o.half_east_m,
            "obstacle_id": o.obstacle_id} for o in last.obstacles.obstacles]
    data = {"sensor": "lidar", "frames": [{"stamp": f.stamp, "telegrams": len(f.scans),
                                           "raw": [_tdict(x) for x in f.raw],
                                           "targets": [_tdict(x) for x in f.targets]} for f in frames_],
            "targets": final, "obstacles": obs, "truth": truth, "errors": _errors(final, truth, sc["world"]),
            "skipped_telegrams": det.skipped, "layers": n_layers}
    cfg = sc["detection"]
    pts2d, _ = stack_layers(last.scans, last.poses, cfg, mount)
    fig = dict(points_3d=[scan_points_3d(s_, cfg) for s_ in last.scans], points_2d=pts2d, pose=last.poses[-1],
               targets=final, obstacles=obs, truth=truth, aperture_deg=p.aperture_deg, range_max_m=p.range_max_m,
               sensor_xy=(mount[0], -mount[1]))
    return data, fig


def _run(args: argparse.Namespace) -> int:
    import json

    import numpy as np

    from ..io.atomic import atomic_dir
    from ..report.detection import fig7_sonar, fig8_lidar
    from ._common import to_jsonable

    sc = load_scene(args.scenario, args.sensor)
    rng = np.random.default_rng(args.seed)
    if args.sensor == "sonar":
        data, fig = _run_sonar(sc, rng)
    else:
        data, fig = _run_lidar(sc, rng)
    data["seed"] = args.seed
    data["scenario"] = args.scenario
    with atomic_dir(args.out) as tmp:
        if args.sensor == "sonar":
            fig7_sonar(tmp / "fig7_sonar.png", **fig)
            name = "fig7_sonar.png"
        else:
            fig8_lidar(tmp / "fig8_lidar.png", **fig)
            name = "fig8_lidar.png"
        (tmp / "detections.json").write_text(json.dumps(to_jsonable(data), indent=2))
    errs = [e["error_m"] for e in data["errors"] if e.get("error_m") is not None]
    summary = {"sensor": args.sensor, "seed": args.seed, "out": str(args.out), "figure": name,
               "targets": len(data["targets"]), "truth": len(data["truth"]),
               "max_error_m": max(errs) if errs else None,
               "targets_ned": [(round(t["north"], 2), round(t["east"], 2)) for t in data["targets"]]}
    emit(args, summary)
    return 0
