"""Simulated Tritech Micron mechanical scanning imaging sonar (MSIS), paper Section 3.1.

Device (Tritech Micron datasheet, as the paper quotes it): 700 kHz chirp, beam 3 deg horizontal
x 35 deg vertical, range 0.3-75 m (the paper uses 10 m), mechanical step 0.45/0.9/1.8/3.6 deg,
an 80 dB dynamic range mapped to 0..255 through ADLow/ADSpan. The head either sweeps a sector
(90 deg forward by default, reversing at the edges) or rotates continuously. The ping period is
the two-way travel time to the set range at c = 1500 m/s plus a processing time. One
`messages.SonarBeam` per ping (as mtHeadData: bearing, bin ranges, uint8 intensities, stamp).

Echo model, per ping (vectorized over bins and over the solids' surface patches):

- Beam pattern: two-way power Gaussian, -3 dB at half the beam widths:
  g(th_h, th_v) = 10^(-0.3 ((2 th_h / 3 deg)^2 + (2 th_v / 35 deg)^2)); no side lobes.
- Solids: every patch of `World.scatterers` in range with its normal facing the head returns
  sigma_i cos^2(incidence) g (Lambert's law, mu re 1 m^2/m^2) into the bin of its slant range.
  No occlusion between solids.
- Bottom and surface: where the vertical beam meets the planes. A bin at slant range r sees the
  bottom at grazing angle beta = asin(h / (r sqrt(1 + s^2))) (h: height of the head above the
  bottom, s: bottom slope along the beam), footprint r * 1.066 * 3 deg * dr / cos(beta),
  Lambert mu_b sin^2(beta), weighted by the vertical pattern at the depression angle; the calm
  surface likewise from below with mu_s.
- Time-varying gain compensates spreading and absorption, so the echo level of a bin is
  ``gain_db + 10 log10(sigma per bin)``.
- Speckle: the diffuse returns (bottom, surface), noise and ringing have an exponential power
  (Rayleigh amplitude); the solids' returns a Gamma(m) power (Nakagami-m amplitude, m = 4:
  a few strong facets rather than many random scatterers).
- Near-field ringing of the transducer and the AUV's own frame inside ``ring_range_m`` (1.5 m):
  a level falling linearly from ``ring_level_db`` to the noise floor.
- Levels clip to the 80 dB dynamic range, then intensity = 255 (L - ADLow) / ADSpan, clipped.

Calibration (our choice, see the issue report): with the defaults a moored buoy (float, line,
sinker) 2-9 m away maps well above the paper's threshold 80 while a lake bottom of mu = -33 dB
stays below it except for speckle peaks: the single-sweep false alarms the paper's algorithm
has in a shallow lake.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..messages import SonarBeam
from .world import World

__all__ = ["MicronParams", "MicronSonar", "run_sonar", "STEPS_DEG", "pose4"]

STEPS_DEG = (0.45, 0.9, 1.8, 3.6)
_EMPTY = np.zeros(0)


def pose4(truth) -> tuple[float, float, float, float]:
    """(north, east, down, yaw) from an Odometry-like object or a sequence (n, e, d, yaw) / (n, e, yaw)."""
    if type(truth) is tuple and len(truth) == 4:  # the runner's interpolated poses: no numpy round trip
        try:
            return (float(truth[0]), float(truth[1]), float(truth[2]), float(truth[3]))
        except (TypeError, ValueError):
            pass
    if hasattr(truth, "north"):
        return (float(truth.north), float(truth.east), float(getattr(truth, "down", 0.0)), float(truth.yaw))
    a = np.asarray(truth, dtype=float).reshape(-1)
    if a.size == 4:
        return (float(a[0]), float(a[1]), float(a[2]), float(a[3]))
    if a.size == 3:
        return (float(a[0]), float(a[1]), 0.0, float(a[2]))
    raise ConfigError(f"truth pose must be (north, east, down, yaw), got {a.size} values")


@dataclass(frozen=True)
class MicronParams:
    range_m: float = 10.0
    step_deg: float = 1.8
    sector_deg: float = 90.0
    sector_centre_deg: float = 0.0
    continuous: bool = False
    n_bins: int = 400
    frequency_hz: float = 700e3
    beam_h_deg: float = 3.0
    beam_v_deg: float = 35.0
    tilt_deg: float = 0.0  # head tilt, positive down
    sound_speed_mps: float = 1500.0
    processing_time_s: float = 0.025
    gain_db: float = 102.0
    noise_floor_db: float = 25.0
    ad_low_db: float = 35.5
    ad_span_db: float = 40.0
    ring_level_db: float = 85.0
    ring_range_m: float = 1.5
    nakagami_m: float = 4.0
    mount_xyz_frd: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mount_yaw: float = 0.0
    frame_id: str = "auv/sonar"

    def __post_init__(self) -> None:
        def need(ok: bool, name: str, why: str) -> None:
            if not ok:
                raise ConfigError(f"MicronParams.{name} {why}, got {getattr(self, name)!r}")

        for name in ("range_m", "step_deg", "sector_deg", "sector_centre_deg", "frequency_hz", "beam_h_deg",
                     "beam_v_deg", "tilt_deg", "sound_speed_mps", "processing_time_s", "gain_db",
                     "noise_floor_db", "ad_low_db", "ad_span_db", "ring_level_db", "ring_range_m",
                     "nakagami_m", "mount_yaw"):
            v = getattr(self, name)
            need(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v), name, "must be a finite number")
        need(0.3 <= self.range_m <= 75.0, "range_m", "must be within the Micron's 0.3..75 m")
        need(any(abs(self.step_deg - s) < 1e-9 for s in STEPS_DEG), "step_deg", f"must be one of {STEPS_DEG}")
        need(0 < self.sector_deg <= 360, "sector_deg", "must be in (0, 360]")
        need(isinstance(self.n_bins, int) and not isinstance(self.n_bins, bool) and 10 <= self.n_bins <= 2000,
             "n_bins", "must be an integer in 10..2000")
        need(self.beam_h_deg > 0 and self.beam_v_deg > 0, "beam_h_deg", "and beam_v_deg must be > 0")
        need(self.sound_speed_mps > 0, "sound_speed_mps", "must be > 0")
        need(self.processing_time_s >= 0, "processing_time_s", "must be >= 0")
        need(0 <= self.ad_low_db < 80, "ad_low_db", "must be within the 80 dB dynamic range [0, 80)")
        need(0 < self.ad_span_db and self.ad_low_db + self.ad_span_db <= 80, "ad_span_db",
             "must be > 0 with ad_low_db + ad_span_db <= 80")
        need(self.ring_range_m >= 0, "ring_range_m", "must be >= 0")
        need(self.nakagami_m >= 0.5, "nakagami_m", "must be >= 0.5")
        need(isinstance(self.continuous, bool), "continuous", "must be true or false")
        need(len(self.mount_xyz_frd) == 3 and all(math.isfinite(float(v)) for v in self.mount_xyz_frd),
             "mount_xyz_frd", "must be three finite numbers")

    @classmethod
    def paper(cls) -> MicronParams:
        """The paper's field-test settings: 10 m range, 90 deg forward sector, 1.8 deg steps."""
        return cls()

    @property
    def ping_period_s(self) -> float:
        """Two-way travel time to the set range plus the processing time [s]."""
        return 2.0 * self.range_m / self.sound_speed_mps + self.processing_time_s

    @property
    def bin_ranges_m(self) -> NDArray[np.float64]:
        dr = self.range_m / self.n_bins
        return (np.arange(self.n_bins) + 0.5) * dr

    @property
    def bearings(self) -> NDArray[np.float64]:
        """The head positions of one sector pass (left edge to right edge) [rad], or one turn."""
        step = math.radians(self.step_deg)
        if self.continuous:
            n = int(round(2 * math.pi / step))
            return np.arange(n) * step
        n = int(math.floor(math.radians(self.sector_deg) / step + 1e-9))
        c = math.radians(self.sector_centre_deg)
        return c - n * step / 2 + np.arange(n + 1) * step


@dataclass
class MicronSonar:
    """The simulated head. `sample(t, truth, world, rng)` returns a `SonarBeam` when a ping is due."""

    params: MicronParams = field(default_factory=MicronParams)
    t_start: float = 0.0

    def __post_init__(self) -> None:
        self._pos = self.params.bearings
        self._k = 0
        self._dir = 1
        self.next_time = float(self.t_start)
        p = self.params
        self._r = p.bin_ranges_m
        dr = p.range_m / p.n_bins
        self._foot = self._r * 1.066 * math.radians(p.beam_h_deg) * dr  # footprint at normal incidence
        self._cos_floor = np.sqrt(2 * dr / self._r)
        noise = 10 ** ((p.noise_floor_db - p.gain_db) / 10)
        ring = np.zeros(p.n_bins)
        if p.ring_range_m > 0:
            lvl = p.ring_level_db - (p.ring_level_db - p.noise_floor_db) * self._r / p.ring_range_m
            ring = np.where(self._r < p.ring_range_m, 10 ** ((lvl - p.gain_db) / 10), 0.0)
        self._floor = noise + ring  # noise floor + near-field ringing, diffuse
        self._wh, self._wv = math.radians(p.beam_h_deg), math.radians(p.beam_v_deg)
        self._tilt = math.radians(p.tilt_deg)
        self._tan_cull = math.tan(1.5 * self._wh)

    @property
    def bearing(self) -> float:
        """The head bearing of the next ping [rad, head FRD, clockwise]."""
        return float(self._pos[self._k])

    def _advance(self) -> None:
        n = self._pos.size
        if self.params.continuous:
            self._k = (self._k + 1) % n
            return
        if n == 1:
            return
        if not 0 <= self._k + self._dir < n:
            self._dir = -self._dir
        self._k += self._dir

    def sample(self, t: float, truth, world: World, rng: np.random.Generator) -> SonarBeam | None:
        """A ping at time t with the vehicle pose ``truth`` at t (north, east, down, yaw), if one is due."""
        if t + 1e-9 < self.next_time:
            return None
        b = self.bearing
        inten = self.ping(pose4(truth), b, world, rng)
        self._advance()
        self.next_time += self.params.ping_period_s
        if self.next_time <= t:
            self.next_time = t + self.params.ping_period_s
        p = self.params
        return SonarBeam(stamp=float(t), frame_id=p.frame_id, bearing=b, ranges_m=self._r.copy(),
                         intensities=inten, range_max_m=p.range_m)

    # ------------------------------------------------------------------ physics
    def head_position(self, pose: tuple[float, float, float, float]) -> NDArray[np.float64]:
        n, e, d, yaw = pose
        mx, my, mz = self.params.mount_xyz_frd
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([n + c * mx - s * my, e + s * mx + c * my, d + mz])

    def mean_power(self, pose, bearing: float, world: World) -> tuple[NDArray, NDArray]:
        """Expected per-bin (solid, diffuse) backscatter cross-sections [m^2] before speckle and noise."""
        P, D, _ = self._mean_power(pose, bearing, world)
        return P, D

    def _mean_power(self, pose, bearing: float, world: World) -> tuple[NDArray, NDArray, bool]:
        from ._sonar_fast import mean_power_kernel

        p = self.params
        nb = p.n_bins
        ps = self.head_position(pose)
        az = pose[3] + p.mount_yaw + bearing
        ca, sa = math.cos(az), math.sin(az)
        sc = world.scatterers
        # solids: cheap cull to the horizontal beam (|th_h| < 1.5 beam widths), then exact
        h = max(world.depth_at(ps[0], ps[1]) - ps[2], 0.05)
        s = world.slope_north * ca + world.slope_east * sa
        return mean_power_kernel(sc.points, sc.normals, sc.sigma, ps, ca, sa, float(p.range_m), nb,
                                 p.range_m / nb, self._tan_cull, self._tilt, self._wh, self._wv, self._r,
                                 self._foot, self._cos_floor, float(h), float(s),
                                 float(10 ** (world.bottom_db / 10)), float(10 ** (world.surface_db / 10)))

    def ping(self, pose, bearing: float, world: World, rng: np.random.Generator) -> NDArray[np.uint8]:
        """Intensities (n_bins,) uint8 of one ping at head bearing ``bearing`` [rad] from ``pose``."""
        from ._sonar_fast import intensities_kernel

        p = self.params
        P, D, anyp = self._mean_power(pose, bearing, world)
        mshape = p.nakagami_m
        expo = rng.standard_exponential(P.size)
        gam = rng.gamma(mshape, 1.0 / mshape, P.size) if anyp else _EMPTY
        return intensities_kernel(P, D, self._floor, expo, gam, float(p.gain_db), float(p.ad_low_db),
                                  float(p.ad_span_db))


def run_sonar(sonar: MicronSonar, world: World, pose_at: Callable[[float], tuple], t_end: float,
              rng: np.random.Generator) -> list[tuple[SonarBeam, tuple]]:
    """Ping from ``sonar.next_time`` until ``t_end``, each ping with the pose at its own time.

    Returns (beam, pose) pairs; ``pose_at(t)`` gives (north, east, down, yaw) at time t.
    """
    out = []
    while sonar.next_time <= t_end + 1e-9:
        t = sonar.next_time
        pose = pose4(pose_at(t))
        beam = sonar.sample(t, pose, world, rng)
        if beam is not None:
            out.append((beam, pose))
    return out
