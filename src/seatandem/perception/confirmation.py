"""Sweep-to-sweep confirmation of targets (beyond the paper).

A single sonar sweep in a shallow lake gives false alarms where the vertical beam meets the
bottom (speckle peaks above the threshold of Algorithm 1). They fall at random places from
sweep to sweep, a real target does not: a target is reported only when it has been seen in at
least ``k`` of the last ``n`` sweeps inside a gate of radius ``gate_m`` (M-of-N track
confirmation). The same logic confirms LiDAR targets scan to scan.

Association: each new detection goes to the nearest track within the gate (greedy, one
detection per track per sweep, nearest pairs first); the others start new tracks. A track's
position is the hit-weighted mean of its detections over the window. A track with no detection
in the last ``n`` sweeps is dropped.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..messages import Target

__all__ = ["TargetConfirmer"]


@dataclass
class _Track:
    track_id: int
    history: deque  # one entry per sweep: None or (north, east, hits, extent)
    north: float = 0.0
    east: float = 0.0

    def refresh(self) -> None:
        seen = [h for h in self.history if h is not None]
        w = np.array([h[2] for h in seen], dtype=float)
        self.north = float(np.dot(w, [h[0] for h in seen]) / w.sum())
        self.east = float(np.dot(w, [h[1] for h in seen]) / w.sum())

    @property
    def count(self) -> int:
        return sum(h is not None for h in self.history)


@dataclass
class TargetConfirmer:
    """k-of-n confirmation over sweeps; `update(targets, stamp)` returns the confirmed targets."""

    k: int = 2
    n: int = 3
    gate_m: float = 0.75
    _tracks: list = field(default_factory=list, repr=False)
    _next_id: int = field(default=1, repr=False)
    sweeps: int = 0

    def __post_init__(self) -> None:
        if not (isinstance(self.n, int) and self.n >= 1):
            raise ConfigError(f"TargetConfirmer.n must be an integer >= 1, got {self.n!r}")
        if not (isinstance(self.k, int) and 1 <= self.k <= self.n):
            raise ConfigError(f"TargetConfirmer.k must be an integer in 1..n ({self.n}), got {self.k!r}")
        if not (self.gate_m > 0 and np.isfinite(self.gate_m)):
            raise ConfigError(f"TargetConfirmer.gate_m must be finite and > 0, got {self.gate_m!r}")

    @classmethod
    def from_config(cls, cfg) -> TargetConfirmer:
        return cls(k=cfg.confirm_k, n=cfg.confirm_n, gate_m=cfg.confirm_gate_m)

    def reset(self) -> None:
        self._tracks.clear()
        self.sweeps = 0

    def update(self, targets: list[Target], stamp: float) -> list[Target]:
        """Add one sweep's detections; return the tracks seen in >= k of the last n sweeps."""
        self.sweeps += 1
        for tr in self._tracks:
            tr.history.append(None)
        if targets and self._tracks:
            tp = np.array([[t.north, t.east] for t in targets])
            kp = np.array([[tr.north, tr.east] for tr in self._tracks])
            d = np.hypot(tp[:, None, 0] - kp[None, :, 0], tp[:, None, 1] - kp[None, :, 1])
            pairs = np.argwhere(d <= self.gate_m)
            order = np.argsort(d[pairs[:, 0], pairs[:, 1]], kind="stable")
            used_t, used_k = set(), set()
            for i, j in pairs[order]:
                if i in used_t or j in used_k:
                    continue
                used_t.add(int(i))
                used_k.add(int(j))
                t = targets[i]
                self._tracks[j].history[-1] = (t.north, t.east, max(t.hits, 1), t.extent_m)
                self._tracks[j].refresh()
        else:
            used_t = set()
        for i, t in enumerate(targets):
            if i in used_t:
                continue
            h = deque([None] * (self.n - 1), maxlen=self.n)
            h.append((t.north, t.east, max(t.hits, 1), t.extent_m))
            tr = _Track(self._next_id, h, t.north, t.east)
            self._next_id += 1
            self._tracks.append(tr)
        self._tracks = [tr for tr in self._tracks if tr.count > 0]
        out = []
        for tr in self._tracks:
            c = tr.count
            if c >= self.k:
                seen = [h for h in tr.history if h is not None]
                out.append(Target(stamp=float(stamp), frame_id="ned", north=tr.north, east=tr.east,
                                  extent_m=float(max(h[3] for h in seen)), hits=int(sum(h[2] for h in seen)),
                                  confirmations=c, target_id=tr.track_id))
        return out
