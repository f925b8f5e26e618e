"""USV logs for estimation: the `seatandem simulate usv` CSV or an MCAP log, checked for estimation.

The CSV format (columns ``t, joy_u, joy_r, n_rpm, p_nozzle, u, v, r, north, east, yaw``) is
defined and parsed by `seatandem.io.csvlog`; this module adds what estimation needs on top:
a uniform sample grid (no gaps, no duplicated or decreasing time stamps), finite values, and
clear messages naming the file, the row (line) and the column.

Sample convention (the one `seatandem simulate usv` writes): row k holds the measurements at
t_k and the joystick command applied from t_k to t_k+1 (a zero-order hold); n_rpm at row k is
the engine speed sampled just before the command of row k acts (the left limit, as a device
sampled when the command is sent reads it).

Velocities: u, v may be through the water (the simulator's state) or over ground in body axes
(a GPS-derived log, as `seatandem fieldtest usv` writes). The paper's model has no sway, so a
non-zero v over ground is the current: `hull.estimate_hull` estimates a constant current from it.

MCAP adapter (`read_mcap_log`): the paper's topics /Joy_u and /Joy_r (std_msgs/Float64, stamped
by the MCAP log time) and the USV's odometry (nav_msgs/Odometry, decoded to NED/FRD by
`seatandem.io.ros2`) on one of `ODOMETRY_TOPICS`; optional /n_rpm and /p_nozzle scalars. ROS 2 CDR
(`ros2msg` schemas) and JSON-encoded channels (objects with the seatandem field names, or
{"data": x} for the scalars) are read. The odometry stamps are the time base: they may jitter
(up to +-50 % of the median period; longer steps are gaps, an error), and are resampled onto the
uniform grid of the median period; the joystick is held (ZOH) from its last message.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

USV_LOG_COLUMNS = ("t", "joy_u", "joy_r", "n_rpm", "p_nozzle", "u", "v", "r", "north", "east", "yaw")
ODOMETRY_TOPICS = ("/usv/odometry", "/usv/odom", "/usv/state", "/usv_odometry", "/odometry", "/odom")
JOY_TOPICS = ("/Joy_u", "/Joy_r")
RPM_TOPICS = ("/usv/n_rpm", "/n_rpm")
NOZZLE_TOPICS = ("/usv/p_nozzle", "/p_nozzle")
GAP_FACTOR = 1.5  # a step longer than 1.5 median steps is a gap
JITTER_TOL = 0.05  # CSV: every step within +-5 % of the median (the simulate-usv log is uniform)


@dataclass(frozen=True)
class UsvLog:
    """A uniformly sampled USV log (SI units; the joystick in device units). Columns as USV_LOG_COLUMNS."""

    path: str
    t: NDArray
    joy_u: NDArray
    joy_r: NDArray
    n_rpm: NDArray
    p_nozzle: NDArray
    u: NDArray
    v: NDArray
    r: NDArray
    north: NDArray
    east: NDArray
    yaw: NDArray
    extra: dict[str, NDArray] = field(default_factory=dict)

    @property
    def dt(self) -> float:
        return float((self.t[-1] - self.t[0]) / (self.t.size - 1))

    @property
    def n(self) -> int:
        return int(self.t.size)

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0])

    def column(self, name: str) -> NDArray:
        """A column by name (the standard ones or an extra column), InputError if absent."""
        if name in USV_LOG_COLUMNS:
            return getattr(self, name)
        if name in self.extra:
            return self.extra[name]
        raise InputError(f"{self.path}: no column {name!r} (columns: {', '.join(USV_LOG_COLUMNS + tuple(self.extra))})")

    def columns(self) -> dict[str, NDArray]:
        return {c: getattr(self, c) for c in USV_LOG_COLUMNS} | dict(self.extra)

    def slice(self, start: int, stop: int) -> "UsvLog":
        return UsvLog(self.path, *(getattr(self, c)[start:stop] for c in USV_LOG_COLUMNS),
                      extra={k: v[start:stop] for k, v in self.extra.items()})


def check_time_grid(t: NDArray, path: str, line_offset: int = 2, jitter_tol: float = JITTER_TOL) -> None:
    """Uniform sampling: strictly increasing, no duplicated stamps, no gaps (InputError naming the line)."""
    if t.size < 3:
        raise InputError(f"{path}: only {t.size} rows: a log for estimation needs many more")
    d = np.diff(t)
    dup = np.nonzero(d == 0)[0]
    if dup.size:
        k = int(dup[0])
        raise InputError(f"{path}: line {k + 1 + line_offset}, column t: duplicated timestamp t = {t[k + 1]:g} s "
                         f"(same as line {k + line_offset}); remove the repeated rows")
    back = np.nonzero(d < 0)[0]
    if back.size:
        k = int(back[0])
        raise InputError(f"{path}: line {k + 1 + line_offset}, column t: time goes backwards "
                         f"({t[k + 1]:g} s after {t[k]:g} s)")
    med = float(np.median(d))
    gaps = np.nonzero(d > GAP_FACTOR * med)[0]
    if gaps.size:
        k = int(gaps[0])
        raise InputError(f"{path}: line {k + 1 + line_offset}, column t: gap of {d[k]:g} s in the log "
                         f"(from t = {t[k]:g} s to {t[k + 1]:g} s; the sample period is {med:g} s). "
                         f"Estimation needs a gap-free log: cut the log at the gap")
    if np.any(np.abs(d - med) > jitter_tol * med):
        k = int(np.nonzero(np.abs(d - med) > jitter_tol * med)[0][0])
        raise InputError(f"{path}: line {k + 1 + line_offset}, column t: irregular sampling ({d[k]:g} s step, "
                         f"the sample period is {med:g} s); resample the log to a uniform grid first")


def read_csv_log(path: str | os.PathLike) -> UsvLog:
    """Read a `seatandem simulate usv` CSV log and check it for estimation."""
    from ..io.csvlog import JOY_R_RANGE, JOY_U_RANGE, read_table

    table = read_table(path, USV_LOG_COLUMNS, strict_time=False)
    p = str(path)
    cols = table.columns
    check_time_grid(cols["t"], p)
    for c, (lo, hi) in (("joy_u", JOY_U_RANGE), ("joy_r", JOY_R_RANGE)):
        bad = np.nonzero((cols[c] < lo) | (cols[c] > hi))[0]
        if bad.size:
            k = int(bad[0])
            raise InputError(f"{p}: line {k + 2}, column {c}: {cols[c][k]:g} outside the joystick range [{lo:g}, {hi:g}]")
    extra = {k: v for k, v in cols.items() if k not in USV_LOG_COLUMNS}
    return UsvLog(p, *(cols[c] for c in USV_LOG_COLUMNS), extra=extra)


def _decode_mcap_message(schema, channel, message):
    enc = (channel.message_encoding or "").lower()
    if enc == "json":
        try:
            return json.loads(bytes(message.data).decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise InputError(f"topic {channel.topic}: a JSON message does not decode ({exc})") from None
    if enc == "cdr" and schema is not None:
        from ..errors import ProtocolError
        from ..io import ros2

        try:
            return ros2.decode(schema.name, bytes(message.data), channel.topic)
        except ProtocolError as exc:
            raise InputError(f"topic {channel.topic}: a {schema.name} message does not decode ({exc})") from None
    return None


def _get(obj, *names) -> float:
    for n in names:
        v = obj.get(n) if isinstance(obj, dict) else getattr(obj, n, None)
        if v is not None:
            try:
                return float(v)
            except (TypeError, ValueError):
                continue
    if isinstance(obj, (int, float)):
        return float(obj)
    return math.nan


def read_mcap_log(path: str | os.PathLike) -> UsvLog:
    """Read the joystick, odometry and (optionally) rpm/nozzle topics of an MCAP log (module docstring)."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    series: dict[str, list] = {}
    topics_seen: set[str] = set()
    wanted = set(JOY_TOPICS + tuple("/usv" + tp for tp in JOY_TOPICS) + ODOMETRY_TOPICS + RPM_TOPICS + NOZZLE_TOPICS)
    try:
        with open(p, "rb") as f:
            for schema, channel, message in make_reader(f).iter_messages():
                topics_seen.add(channel.topic)
                if channel.topic not in wanted:
                    continue
                obj = _decode_mcap_message(schema, channel, message)
                if obj is None:
                    continue
                log_t = message.log_time * 1e-9
                series.setdefault(channel.topic, []).append((log_t, obj))
    except (McapError, OSError, ValueError, EOFError) as exc:
        raise InputError(f"{p}: not a readable MCAP file ({type(exc).__name__}: {exc})") from None
    seen = ", ".join(sorted(topics_seen)) or "none"
    for tp in JOY_TOPICS:  # seatandem's own mission logs namespace them per vehicle (/usv/Joy_u)
        if tp not in series and "/usv" + tp in series:
            series[tp] = series.pop("/usv" + tp)
    for tp in JOY_TOPICS:
        if tp not in series:
            raise InputError(f"{p}: no {tp} messages (the joystick input is needed for estimation); topics in the log: {seen}")
    odom_topic = next((tp for tp in ODOMETRY_TOPICS if tp in series), None)
    if odom_topic is None:
        raise InputError(f"{p}: no USV odometry/state topic (one of {', '.join(ODOMETRY_TOPICS)}); topics in the log: {seen}")

    def scalar(tp: str, fieldname: str) -> tuple[NDArray, NDArray]:
        rows = series[tp]
        t = np.array([lt for lt, _ in rows])
        v = np.array([_get(o, fieldname, "data") for _, o in rows])
        order = np.argsort(t, kind="stable")
        return t[order], v[order]

    odo = series[odom_topic]
    t = np.array([(_get(o, "stamp") if math.isfinite(_get(o, "stamp")) else lt) for lt, o in odo])
    cols = {name: np.array([_get(o, name) for _, o in odo]) for name in ("u", "v", "r", "north", "east", "yaw")}
    order = np.argsort(t, kind="stable")  # header stamps, not necessarily in log-time order
    t = t[order]
    cols = {k: v[order] for k, v in cols.items()}
    tju, ju = scalar("/Joy_u", "joy_u")
    tjr, jr = scalar("/Joy_r", "joy_r")
    start = max(tju[0], tjr[0])
    keep = t >= start - 1e-9
    if not np.any(keep):
        raise InputError(f"{p}: no odometry after the first joystick messages")
    t = t[keep]
    cols = {k: v[keep] for k, v in cols.items()}
    # a navigation source needs a message or two before its rates exist: drop leading NaN rows only
    ok = np.isfinite(cols["u"]) & np.isfinite(cols["r"]) & np.isfinite(cols["yaw"])
    first = int(np.argmax(ok)) if ok.any() else 0
    if 0 < first <= 10:
        t = t[first:]
        cols = {k: v[first:] for k, v in cols.items()}

    def hold(ts: NDArray, vs: NDArray) -> NDArray:
        k = np.searchsorted(ts, t + 1e-9, side="right") - 1
        return vs[np.clip(k, 0, None)]

    rpm_topic = next((tp for tp in RPM_TOPICS if tp in series), None)
    noz_topic = next((tp for tp in NOZZLE_TOPICS if tp in series), None)
    n_rpm = np.interp(t, *scalar(rpm_topic, "data")) if rpm_topic else np.full(t.size, np.nan)
    p_noz = np.interp(t, *scalar(noz_topic, "data")) if noz_topic else np.full(t.size, np.nan)
    for name in ("u", "r", "yaw"):
        bad = np.nonzero(~np.isfinite(cols[name]))[0]
        if bad.size:
            raise InputError(f"{p}: topic {odom_topic}, message {int(bad[0]) + 1}: field {name} is NaN "
                             f"(the odometry must carry the body velocities u, r and the heading)")
    # Recorded stamps jitter: no gaps (> 1.5 periods) or repeats allowed, then resample onto the
    # uniform grid of the median period (linear in the velocities and the unwrapped heading).
    check_time_grid(t, f"{p} ({odom_topic})", line_offset=1, jitter_tol=0.5)
    for name in ("v", "north", "east"):
        cols[name] = np.where(np.isfinite(cols[name]), cols[name], 0.0)
    dt = float(np.median(np.diff(t)))
    tu = t[0] + np.arange(int(np.floor((t[-1] - t[0]) / dt + 1e-6)) + 1) * dt
    res = {k: np.interp(tu, t, np.unwrap(v) if k == "yaw" else v) for k, v in cols.items()}
    res["yaw"] = (res["yaw"] + np.pi) % (2 * np.pi) - np.pi
    t_raw, t = t, tu
    n_rpm = np.interp(tu, t_raw, n_rpm)
    p_noz = np.interp(tu, t_raw, p_noz)
    return UsvLog(str(p), t, hold(tju, ju), hold(tjr, jr), n_rpm, p_noz, res["u"], res["v"], res["r"],
                  res["north"], res["east"], res["yaw"])


def read_log(path: str | os.PathLike) -> UsvLog:
    """Read a CSV (simulate-usv format) or an MCAP log, by content (MCAP magic) or extension."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    with open(p, "rb") as f:
        head = f.read(8)
    if head.startswith(b"\x89MCAP") or p.suffix.lower() == ".mcap":
        return read_mcap_log(p)
    return read_csv_log(p)
