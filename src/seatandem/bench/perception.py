"""Benchmarks of the target detection (issue 3): speed of Algorithms 1-2 and of the LiDAR ray
casting, and the detection quality over seeded random scenes, with and without the k-of-n
confirmation. The scene generators and the scoring live here so that the tests, the
benchmarks and the CLI measure the same thing.

Sonar scene ("a shallow lake", paper Section 4.3): bottom 3-5 m deep with a slope up to 5 %,
lake-mud backscatter mu_b uniform in [-36, -30] dB, the AUV at 1.5 m depth moving straight
ahead at 0-0.3 m/s, one moored buoy 2.5-8.5 m away at a bearing within +-40 deg of the bow
(inside the 90 deg sector), Micron at the paper's settings (10 m, 90 deg, 1.8 deg). Each
scene runs ``n_sweeps`` sector passes; each pass is one Algorithm 2 scan. A buoy counts as
detected in a sweep when a reported target lies within ``match_m`` (1 m) of it; every other
reported target is a false target. With confirmation, the first k-1 sweeps of a scene cannot
confirm anything and are not scored (the latency is the price of the confirmation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import benchmark, median_time_us

MATCH_M = 1.0


# ----------------------------------------------------------------------------------- scenes
def random_sonar_scene(rng: np.random.Generator):
    """A random shallow-lake scene: (world, buoy, pose_at(t), sonar params)."""
    from ..sensors.sonar import MicronParams
    from ..sensors.world import Buoy, World

    yaw = rng.uniform(-math.pi, math.pi)
    speed = rng.uniform(0.0, 0.3)
    rng_b = rng.uniform(2.5, 8.5)
    brg = math.radians(rng.uniform(-40, 40))
    bn, be = rng_b * math.cos(yaw + brg), rng_b * math.sin(yaw + brg)
    buoy = Buoy(bn, be, float_radius_m=rng.uniform(0.1, 0.2), draft_m=rng.uniform(0.2, 0.4))
    world = World(depth_m=rng.uniform(3.0, 5.0), slope_north=rng.uniform(-0.05, 0.05),
                  slope_east=rng.uniform(-0.05, 0.05), bottom_db=rng.uniform(-36, -30), solids=(buoy,))
    c, s = math.cos(yaw), math.sin(yaw)

    def pose_at(t: float) -> tuple[float, float, float, float]:
        return (speed * t * c, speed * t * s, 1.5, yaw)

    return world, buoy, pose_at, MicronParams.paper()


@dataclass
class Quality:
    sweeps: int = 0  # scored sweeps (false targets are counted in all of them)
    detected: int = 0
    errors: list = None
    false_targets: int = 0
    eligible: int = 0  # sweeps where the target was inside the stated envelope

    def __post_init__(self) -> None:
        self.errors = [] if self.errors is None else self.errors

    @property
    def detect_rate_pct(self) -> float:
        return 100.0 * self.detected / max(self.eligible, 1)

    @property
    def median_error_m(self) -> float:
        return float(np.median(self.errors)) if self.errors else math.nan

    @property
    def false_per_sweep(self) -> float:
        return self.false_targets / max(self.sweeps, 1)

    def as_dict(self) -> dict:
        return {"sweeps": self.sweeps, "eligible_sweeps": self.eligible, "detect_rate_pct": self.detect_rate_pct,
                "median_error_m": self.median_error_m, "false_targets_per_sweep": self.false_per_sweep}


def _score(targets, truth_ne, q: Quality, eligible: bool = True) -> None:
    """Score one sweep: detection (if the target is inside the envelope) and false targets."""
    q.sweeps += 1
    d = [math.hypot(t.north - truth_ne[0], t.east - truth_ne[1]) for t in targets]
    hit = [x for x in d if x <= MATCH_M]
    if eligible:
        q.eligible += 1
        if hit:
            q.detected += 1
            q.errors.append(min(hit))
    q.false_targets += sum(x > MATCH_M for x in d) + max(len(hit) - 1, 0)


def sonar_envelope(pose, buoy_ne, half_sector: float = math.radians(45 - 1.5)) -> bool:
    """The Must-show envelope: buoy 2-9 m from the vehicle and inside the sector (less half a beam)."""
    dn, de = buoy_ne[0] - pose[0], buoy_ne[1] - pose[1]
    rel = (math.atan2(de, dn) - pose[3] + math.pi) % (2 * math.pi) - math.pi
    return 2.0 <= math.hypot(dn, de) <= 9.0 and abs(rel) <= half_sector


def evaluate_sonar(n_scenes: int = 200, seed: int = 0, n_sweeps: int = 3, cfg=None) -> tuple[Quality, Quality]:
    """Detection quality over random scenes: (without confirmation, with confirmation)."""
    from ..perception.config import DetectionConfig
    from ..perception.sonar import SonarDetector
    from ..sensors.sonar import MicronSonar, run_sonar

    cfg = cfg or DetectionConfig()
    paper = DetectionConfig.paper()
    rng = np.random.default_rng(seed)
    raw_q, conf_q = Quality(), Quality()
    for _ in range(n_scenes):
        world, buoy, pose_at, params = random_sonar_scene(rng)
        sonar = MicronSonar(params)
        mount = dict(mount_xy_frd=params.mount_xyz_frd[:2], mount_yaw=params.mount_yaw)
        det = SonarDetector(cfg.with_(confirm=True), **mount)
        det0 = SonarDetector(paper, **mount)
        n_pings = len(params.bearings) + (n_sweeps - 1) * (len(params.bearings) - 1)  # passes share the edge beam
        pings = run_sonar(sonar, world, pose_at, (n_pings - 0.5) * params.ping_period_s, rng)
        for d, q, skip in ((det0, raw_q, 0), (det, conf_q, cfg.confirm_k - 1)):
            sweeps = [sw for sw in (d.add(b, p) for b, p in pings) if sw is not None]
            sweeps.append(d.flush())
            for sw in sweeps[skip:]:
                tm = 0.5 * (sw.stamps[0] + sw.stamps[-1])
                _score(sw.targets, buoy.centre_ne, q, sonar_envelope(pose_at(tm), buoy.centre_ne))
    return raw_q, conf_q


# ----------------------------------------------------------------------------------- benchmarks
def _synthetic_sweep(rng: np.random.Generator, n_beams: int = 50, n_bins: int = 1333):
    r = (np.arange(n_bins) + 0.5) * 10.0 / n_bins
    inten = rng.integers(0, 60, (n_beams, n_bins), dtype=np.uint8)
    inten[:, :150] = 200  # ringing inside the blanking
    inten[20:24, 700:710] = 180  # a target at ~5.3 m
    inten[35, 1100] = 120
    bearings = np.radians(-45 + 1.8 * np.arange(n_beams))
    return r, inten, bearings


@benchmark("sonar_sweep_detect_us", "us", 500, "lower")
def bench_sonar_sweep(quick: bool) -> float:
    """Algorithms 1+2 on one 50-beam x 1333-bin sweep (uint8), one pose."""
    from ..perception.detection import localize_targets, sonar_points_flu, sweep_peaks

    r, inten, bearings = _synthetic_sweep(np.random.default_rng(0))
    pose = np.array([10.0, 5.0, 0.3])

    def run():
        peaks = sweep_peaks(r, inten, 1.5, 80)
        return localize_targets(sonar_points_flu(bearings, peaks), pose, 1.0)

    return median_time_us(run, 20 if quick else 300, 3 if quick else 7)


# ----------------------------------------------------------------------------------- LiDAR quality
def random_lidar_scene(rng: np.random.Generator, rain_prob: float = 0.0):
    """A boat-sized box 5-50 m from a static USV, within +-120 deg of the bow: (world, box, pose, params).

    Boat: length 4-8 m, beam 1.8-2.8 m, 1.5-2.5 m above the water (cabin), draft 0.5 m, white
    hull (remission 0.7-0.9), any heading. LiDAR 1.2 m above the waterline.
    """
    from ..sensors.lidar import Mrs1000Params
    from ..sensors.world import Box, World

    yaw = rng.uniform(-math.pi, math.pi)
    dist = rng.uniform(5.0, 50.0)
    brg = math.radians(rng.uniform(-120, 120))
    free, draft = rng.uniform(1.5, 2.5), 0.5
    box = Box(north=dist * math.cos(yaw + brg), east=dist * math.sin(yaw + brg), down=(draft - free) / 2,
              half_length_m=rng.uniform(2.0, 4.0), half_width_m=rng.uniform(0.9, 1.4),
              half_height_m=(free + draft) / 2, yaw=rng.uniform(-math.pi, math.pi), optical=rng.uniform(0.7, 0.9))
    world = World(depth_m=5.0, solids=(box,))
    return world, box, (0.0, 0.0, 0.0, yaw), Mrs1000Params(rain_prob=rain_prob)


def box_distance(box, ne) -> float:
    """Distance [m] of a point (north, east) from a box's footprint (0 inside)."""
    dn, de = ne[0] - box.north, ne[1] - box.east
    c, s = math.cos(box.yaw), math.sin(box.yaw)
    lx, ly = c * dn + s * de, -s * dn + c * de
    return math.hypot(max(abs(lx) - box.half_length_m, 0.0), max(abs(ly) - box.half_width_m, 0.0))


def evaluate_lidar(n_scenes: int = 100, seed: int = 0, n_frames: int = 5, rain_prob: float = 0.0,
                   cfg=None) -> tuple[Quality, Quality]:
    """LiDAR localization quality, (paper's algorithm, our pipeline ``cfg``).

    A frame (the 4 layers) counts as localized when a reported target lies within 0.5 m of the
    boat's footprint (the Eq 17 origin is the midpoint of the visible outline, so it lies on the
    hull, not at its centre); targets farther than that are false. ``errors`` holds each
    localized frame's distance from that target to the box centre (informational). With
    confirmation the first k-1 frames of a scene are not scored.
    """
    from ..perception.config import DetectionConfig
    from ..perception.lidar import LidarDetector
    from ..sensors.lidar import Mrs1000

    cfg = cfg or DetectionConfig()
    rng = np.random.default_rng(seed)
    qs = (Quality(), Quality())
    for _ in range(n_scenes):
        world, box, pose, params = random_lidar_scene(rng, rain_prob)
        lidar = Mrs1000(params)
        mount = (params.mount_xyz_frd[0], params.mount_xyz_frd[1], params.mount_yaw)
        dets = (LidarDetector(DetectionConfig.paper().with_(lidar_echo=cfg.lidar_echo), mount=mount),
                LidarDetector(cfg, mount=mount))
        frames_ = [lidar.frame(pose, world, rng, stamp=0.08 * f) for f in range(n_frames)]
        for det, q in zip(dets, qs):
            skip = det.cfg.confirm_k - 1 if det.cfg.confirm else 0
            for f, scans in enumerate(frames_):
                for sc in scans:
                    det.add(sc, pose)
                fr = det.flush()
                if f < skip:
                    continue
                d = [box_distance(box, (t.north, t.east)) for t in fr.targets]
                q.sweeps += 1
                q.eligible += 1
                ok = [i for i, x in enumerate(d) if x <= 0.5]
                if ok:
                    q.detected += 1
                    best = min(ok, key=lambda i: d[i])
                    q.errors.append(math.hypot(fr.targets[best].north - box.north, fr.targets[best].east - box.east))
                q.false_targets += len(d) - len(ok)
    return qs


# ----------------------------------------------------------------------------------- LiDAR speed
def _lidar_world(n_solids: int = 20, seed: int = 0):
    from ..sensors.world import Box, Buoy, Cylinder, Sphere, World

    rng = np.random.default_rng(seed)
    solids = []
    for i in range(n_solids):
        d, b = rng.uniform(5, 50), rng.uniform(-math.pi, math.pi)
        n, e = d * math.cos(b), d * math.sin(b)
        k = i % 4
        if k == 0:
            solids.append(Box(n, e, -0.5, rng.uniform(2, 4), rng.uniform(0.9, 1.4), 1.0, rng.uniform(-3, 3), optical=0.8))
        elif k == 1:
            solids.append(Buoy(n, e))
        elif k == 2:
            solids.append(Cylinder(n, e, rng.uniform(0.2, 0.5), -3.0, 5.0))
        else:
            solids.append(Sphere(n, e, -0.5, rng.uniform(0.3, 1.0)))
    return World(depth_m=5.0, solids=tuple(solids))


@benchmark("lidar_scan_sim_us", "us", 2000, "lower")
def bench_lidar_sim(quick: bool) -> float:
    """Ray casting one 4-layer MRS1000 scan (4 x 1101 rays, 3 echoes) against 20 solids."""
    from ..sensors.lidar import Mrs1000, Mrs1000Params

    world = _lidar_world()
    lidar = Mrs1000(Mrs1000Params(rain_prob=0.02))
    rng = np.random.default_rng(0)
    return median_time_us(lambda: lidar.frame((0.0, 0.0, 0.0, 0.3), world, rng), 5 if quick else 50, 3 if quick else 7)


@benchmark("lidar_scan_detect_us", "us", 300, "lower")
def bench_lidar_detect(quick: bool) -> float:
    """3-D -> 2-D + Algorithm 2 on one 4 x 1101-point scan (last echo, 20 solids in view)."""
    from ..perception.config import DetectionConfig
    from ..perception.lidar import lidar_targets
    from ..sensors.lidar import Mrs1000, Mrs1000Params

    lidar = Mrs1000(Mrs1000Params(rain_prob=0.02))
    scans = lidar.frame((0.0, 0.0, 0.0, 0.3), _lidar_world(), np.random.default_rng(0))
    poses = [(0.0, 0.0, 0.3)] * 4
    cfg = DetectionConfig()
    return median_time_us(lambda: lidar_targets(scans, poses, cfg), 20 if quick else 300, 3 if quick else 7)


# ----------------------------------------------------------------------------------- quality
_CACHE: dict = {}


def _sonar_quality(quick: bool) -> tuple[Quality, Quality]:
    key = ("sonar", quick)
    if key not in _CACHE:
        _CACHE[key] = evaluate_sonar(n_scenes=3 if quick else 200, seed=2020, n_sweeps=5)
    return _CACHE[key]


def _lidar_quality(quick: bool, rain: bool) -> tuple[Quality, Quality]:
    key = ("lidar", quick, rain)
    if key not in _CACHE:
        _CACHE[key] = evaluate_lidar(n_scenes=2 if quick else 100, seed=2021, n_frames=5,
                                     rain_prob=0.1 if rain else 0.0)
    return _CACHE[key]


_INF = float("inf")


@benchmark("sonar_detect_rate_pct", "%", 95, "higher")
def bench_sonar_rate(quick: bool) -> float:
    """Buoy 2-9 m away in the sector: % of sweeps with a confirmed target within 1 m (200 lake scenes)."""
    return _sonar_quality(quick)[1].detect_rate_pct


@benchmark("sonar_median_error_m", "m", 0.3, "lower")
def bench_sonar_err(quick: bool) -> float:
    """Median distance of the confirmed target from the buoy [m]."""
    return _sonar_quality(quick)[1].median_error_m


@benchmark("sonar_false_targets_per_sweep", "1/sweep", 0.05, "lower")
def bench_sonar_false(quick: bool) -> float:
    """Confirmed targets farther than 1 m from the buoy, per sweep (bottom speckle false alarms)."""
    return _sonar_quality(quick)[1].false_per_sweep


@benchmark("sonar_detect_rate_pct_noconfirm", "%", 0, "higher")
def bench_sonar_rate0(quick: bool) -> float:
    """The paper's algorithm alone (no confirmation, no split), same scenes: informational."""
    return _sonar_quality(quick)[0].detect_rate_pct


@benchmark("sonar_median_error_m_noconfirm", "m", _INF, "lower")
def bench_sonar_err0(quick: bool) -> float:
    """The paper's algorithm alone: median localization error [m], informational."""
    return _sonar_quality(quick)[0].median_error_m


@benchmark("sonar_false_targets_per_sweep_noconfirm", "1/sweep", _INF, "lower")
def bench_sonar_false0(quick: bool) -> float:
    """The paper's algorithm alone: false targets per sweep, informational."""
    return _sonar_quality(quick)[0].false_per_sweep


@benchmark("lidar_localized_pct", "%", 95, "higher")
def bench_lidar_rate(quick: bool) -> float:
    """Boat-sized box 5-50 m away: % of scans with a target within 0.5 m of its hull (100 scenes)."""
    return _lidar_quality(quick, False)[1].detect_rate_pct


@benchmark("lidar_rain_localized_pct", "%", 95, "higher")
def bench_lidar_rain_rate(quick: bool) -> float:
    """As lidar_localized_pct with rain clutter on 10 % of the beams, last echo."""
    return _lidar_quality(quick, True)[1].detect_rate_pct


@benchmark("lidar_rain_false_targets_per_scan", "1/scan", 0.05, "lower")
def bench_lidar_rain_false(quick: bool) -> float:
    """Targets farther than 0.5 m from the boat per scan, rain on 10 % of the beams, last echo."""
    return _lidar_quality(quick, True)[1].false_per_sweep


@benchmark("lidar_rain_false_targets_per_scan_noconfirm", "1/scan", _INF, "lower")
def bench_lidar_rain_false0(quick: bool) -> float:
    """The paper's algorithm alone (last echo, no split/min-points/confirmation) in rain: informational."""
    return _lidar_quality(quick, True)[0].false_per_sweep
