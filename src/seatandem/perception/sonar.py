"""Stream use of Algorithms 1-2 on a mechanical scanning sonar: beams in, targets per sweep out.

`SonarDetector.add(beam, pose)` takes one `messages.SonarBeam` (one ping) and the vehicle pose
at that ping's time; it runs Algorithm 1 on the beam, keeps the point and its pose, and when a
sweep ends (the head reverses at a sector edge, or has turned a full circle in continuous
mode) it runs Algorithm 2 over the sweep with one pose per beam and, when enabled, the k-of-n
confirmation. Bad beams (mismatched lengths, empty, NaN or out-of-range intensities, NaN
bearing) are skipped and counted in ``skipped``; they never raise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..messages import SonarBeam, Target
from .config import DetectionConfig
from .confirmation import TargetConfirmer
from .detection import beam_peak, localize_targets, sonar_points_flu

__all__ = ["SonarDetector", "SonarSweep", "pose_tuple"]


def pose_tuple(pose) -> tuple[float, float, float]:
    """(north, east, yaw) from an `Odometry`-like object (attributes) or a sequence of 3 (or 4: n, e, d, yaw)."""
    if type(pose) is tuple and len(pose) == 3:  # the common case (the stacks' poses), no numpy
        try:
            out = (float(pose[0]), float(pose[1]), float(pose[2]))
        except (TypeError, ValueError):
            out = None
        if out is not None and math.isfinite(out[0]) and math.isfinite(out[1]) and math.isfinite(out[2]):
            return out
    if hasattr(pose, "north") and hasattr(pose, "yaw"):
        out = (float(pose.north), float(pose.east), float(pose.yaw))
    else:
        a = np.asarray(pose, dtype=float).reshape(-1)
        if a.size == 3:
            out = (float(a[0]), float(a[1]), float(a[2]))
        elif a.size == 4:
            out = (float(a[0]), float(a[1]), float(a[3]))
        else:
            raise InputError(f"pose must be (north, east, yaw) or an Odometry, got {a.size} values")
    if not all(math.isfinite(v) for v in out):
        raise InputError(f"pose contains NaN or inf: {out}")
    return out


@dataclass
class SonarSweep:
    """One sweep: per beam stamp, bearing [rad, head FRD], Algorithm 1 range (NaN: none),
    points in the scan frame FLU (n, 2), poses (n, 3); raw Algorithm 2 targets; reported targets
    (confirmed, or the raw ones when confirmation is off)."""

    stamps: NDArray[np.float64]
    bearings: NDArray[np.float64]
    peaks: NDArray[np.float64]
    points_flu: NDArray[np.float64]
    poses: NDArray[np.float64]
    raw: list[Target]
    targets: list[Target]
    skipped: int = 0

    @property
    def stamp(self) -> float:
        return float(self.stamps[-1]) if self.stamps.size else math.nan


@dataclass
class SonarDetector:
    cfg: DetectionConfig = field(default_factory=DetectionConfig)
    mount_xy_frd: tuple[float, float] = (0.0, 0.0)
    mount_yaw: float = 0.0
    skipped: int = 0
    last_error: str = ""

    def __post_init__(self) -> None:
        self.confirmer = TargetConfirmer.from_config(self.cfg)
        self._clear()
        self._skipped_in_sweep = 0

    def _clear(self) -> None:
        self._st: list[float] = []
        self._b: list[float] = []
        self._r: list[float] = []
        self._p: list[tuple] = []
        self._dir = 0.0
        self._turned = 0.0

    def add(self, beam: SonarBeam, pose) -> SonarSweep | None:
        """Add one ping; returns the finished sweep when this beam starts a new one, else None."""
        try:
            b = float(beam.bearing)
            if not math.isfinite(b):
                raise InputError("sonar beam: bearing is NaN")
            rng = beam_peak(beam.ranges_m, beam.intensities, self.cfg.blanking_m, self.cfg.threshold)
            if rng > self.cfg.sonar_max_range_m:
                rng = math.nan
            p = pose_tuple(pose)
        except (InputError, AttributeError, TypeError) as exc:
            self.skipped += 1
            self._skipped_in_sweep += 1
            self.last_error = str(exc)
            return None
        done = None
        if self._b:
            step = (b - self._b[-1] + math.pi) % (2 * math.pi) - math.pi
            if step != 0.0:
                s = math.copysign(1.0, step)
                reversed_ = self._dir != 0.0 and s != self._dir
                full = self._turned + abs(step) > 2 * math.pi - 1e-9
                if reversed_ or full:
                    done = self._finish()
                else:
                    self._dir = s
                    self._turned += abs(step)
        self._st.append(float(beam.stamp))
        self._b.append(b)
        self._r.append(rng)
        self._p.append(p)
        return done

    def flush(self) -> SonarSweep | None:
        """Finish the current sweep now (end of data)."""
        return self._finish() if self._b else None

    def _finish(self) -> SonarSweep:
        st, b, r, p = np.array(self._st), np.array(self._b), np.array(self._r), np.array(self._p, dtype=float)
        self._clear()
        pts = sonar_points_flu(b, r, self.mount_xy_frd, self.mount_yaw)
        c = self.cfg
        raw = localize_targets(pts, p, c.merge_distance_m, gap_tolerance=c.gap_tolerance,
                               split_distance_m=c.split_distance_m, min_points=c.min_points,
                               stamp=float(st[-1]))
        out = self.confirmer.update(raw, float(st[-1])) if c.confirm else raw
        sk, self._skipped_in_sweep = self._skipped_in_sweep, 0
        return SonarSweep(st, b, r, pts, p, raw, out, sk)
