"""Parameters of the target detection (paper Section 3.1, Algorithms 1-2), one frozen dataclass.

Paper values (Section 3.1 and 4.3): blanking 1.5 m (Algorithm 1, lines 2-7), intensity
threshold 80 of 255 (Algorithm 1, line 10), sonar detection range 10 m, consecutive non-NaN
beams form one obstacle (Algorithm 2, line 3: gap tolerance 0, no split by distance).
The paper does not give the distance under which "closely spaced obstacles are defined as the
same obstacle origin" (Algorithm 2, line 12): we use 1.0 m.

Beyond the paper (documented choices, defaults chosen on the seeded scenes of
bench/perception.py): split a sonar group where consecutive points jump more than
``split_distance_m`` (1 m; inf = off, as the paper), drop groups with fewer than
``min_points`` points, report a target only when seen in ``confirm_k`` = 3 of the last
``confirm_n`` = 4 sweeps within ``confirm_gate_m`` = 0.5 m, and for the LiDAR: the last echo,
an adaptive breakpoint split (``lidar_split_distance_m`` 0.1 m + range term with
``lidar_split_angle_deg`` 10 deg) and ``lidar_min_points`` = 3.
`DetectionConfig.paper()` switches everything beyond the paper off (the echo stays "last").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from ..errors import ConfigError

__all__ = ["DetectionConfig"]


@dataclass(frozen=True)
class DetectionConfig:
    # --- paper (Algorithm 1, Algorithm 2, Section 4.3)
    blanking_m: float = 1.5
    threshold: float = 80.0
    sonar_max_range_m: float = 10.0
    gap_tolerance: int = 0
    merge_distance_m: float = 1.0  # paper: "closely spaced", value not given
    # --- beyond the paper: grouping
    split_distance_m: float = 1.0
    min_points: int = 1
    # --- beyond the paper: k-of-n confirmation inside a gate (both sensors)
    confirm: bool = True
    confirm_k: int = 3
    confirm_n: int = 4
    confirm_gate_m: float = 0.5
    # --- LiDAR (Section 3.1: 3-D points to 2-D by dropping z, then Algorithm 2)
    lidar_echo: str = "last"  # "first" | "last"
    lidar_max_range_m: float = 64.0
    lidar_min_range_m: float = 0.2
    lidar_rssi_min: float = 0.0
    lidar_split_distance_m: float = 0.1  # 3 sigma of the range noise (+ the adaptive term)
    lidar_split_angle_deg: float = 10.0  # adaptive breakpoint lambda (Borges & Aldon 2004); 0: off
    lidar_min_points: int = 3
    lidar_obstacle_margin_m: float = 0.0

    def __post_init__(self) -> None:
        def bad(name: str, why: str) -> ConfigError:
            return ConfigError(f"DetectionConfig.{name} {why}, got {getattr(self, name)!r}")

        for f in fields(self):
            v = getattr(self, f.name)
            if f.type in ("float",):
                if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(float(v)):
                    raise bad(f.name, "must be a number")
            if f.type in ("int",) and (isinstance(v, bool) or not isinstance(v, int)):
                raise bad(f.name, "must be an integer")
        for name in ("blanking_m", "lidar_min_range_m", "lidar_rssi_min", "lidar_obstacle_margin_m"):
            if not (0 <= getattr(self, name) < math.inf):
                raise bad(name, "must be finite and >= 0")
        if not 0 <= self.threshold <= 255:
            raise bad("threshold", "must be within the 0..255 intensity scale")
        for name in ("sonar_max_range_m", "merge_distance_m", "confirm_gate_m", "lidar_max_range_m"):
            if not (0 < getattr(self, name) < math.inf):
                raise bad(name, "must be finite and > 0")
        for name in ("split_distance_m", "lidar_split_distance_m"):
            if not getattr(self, name) > 0:
                raise bad(name, "must be > 0 (inf switches the split off)")
        if not 0 <= self.lidar_split_angle_deg < 90:
            raise bad("lidar_split_angle_deg", "must be in [0, 90) deg")
        if self.gap_tolerance < 0:
            raise bad("gap_tolerance", "must be >= 0")
        for name in ("min_points", "lidar_min_points", "confirm_k", "confirm_n"):
            if getattr(self, name) < 1:
                raise bad(name, "must be >= 1")
        if self.confirm_k > self.confirm_n:
            raise bad("confirm_k", f"must be <= confirm_n ({self.confirm_n})")
        if not isinstance(self.confirm, bool):
            raise bad("confirm", "must be true or false")
        if self.lidar_echo not in ("first", "last"):
            raise bad("lidar_echo", "must be 'first' or 'last'")
        if self.lidar_min_range_m >= self.lidar_max_range_m:
            raise bad("lidar_min_range_m", f"must be < lidar_max_range_m ({self.lidar_max_range_m})")
        if self.blanking_m >= self.sonar_max_range_m:
            raise bad("blanking_m", f"must be < sonar_max_range_m ({self.sonar_max_range_m})")

    @classmethod
    def paper(cls) -> DetectionConfig:
        """The paper's algorithm only: no confirmation, no split, no point-count filter."""
        return cls(confirm=False, split_distance_m=math.inf, min_points=1,
                   lidar_split_distance_m=math.inf, lidar_split_angle_deg=0.0, lidar_min_points=1)

    def with_(self, **changes) -> DetectionConfig:
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ConfigError(f"DetectionConfig has no field {sorted(unknown)[0]!r}")
        return replace(self, **changes)
