"""Mission scenarios: YAML files validated with pydantic v2 (docs/scenarios.md documents every key).

`load_scenario(name_or_path) -> Scenario` reads a built-in scenario (``seatandem/scenarios/
<name>.yaml``) or a file. Every key is checked (``extra="forbid"``); the first mistake becomes
ONE `ConfigError` line naming the key path, e.g. ``scenario.targets[0].radius_m: must be > 0``.
After the per-key checks come the cross-key checks: a target below the bottom, an acceptance
radius >= the waypoint spacing or >= a coverage leg, obstacles on the start poses, ...

Units are in the key names (``_m``, ``_deg``, ``_s``, ``_mps``, ``_us``); positions are in the
mission's local NED frame about ``origin`` [m]. Directions: a current flows TOWARD
``toward_deg``; a wind blows FROM ``from_deg`` (both true, clockwise from north).
"""

from __future__ import annotations

import math
from dataclasses import fields as dc_fields
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from ..errors import ConfigError

__all__ = ["Scenario", "load_scenario", "builtin_names", "builtin_text", "parse_scenario", "OUTCOMES",
           "DEFAULT_SCENARIO"]

DEFAULT_SCENARIO = "pyhajarvi"
OUTCOMES = ("target_reached", "no_target", "aborted", "timeout")

PosFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Prob = Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)]


class _M(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


class Origin(_M):
    lat_deg: Annotated[float, Field(ge=-90, le=90)] = 61.49
    lon_deg: Annotated[float, Field(ge=-180, le=180)] = 23.74


class TimeCfg(_M):
    dt_s: PosFloat = 0.05
    max_duration_s: PosFloat = 600.0
    hold_s: NonNeg = 15.0  # after arrival (or no_target / abort) the run goes on this long

    @field_validator("dt_s")
    @classmethod
    def _dt(cls, v: float) -> float:
        k = 0.25 / v  # the waterjet nozzle dead time (paper Eq 12) must be a whole number of steps
        if abs(k - round(k)) > 1e-9 or v > 0.1:
            raise ValueError("must divide the 0.25 s nozzle dead time exactly and be <= 0.1 (e.g. 0.05, 0.025)")
        return v


class CurrentCfg(_M):
    speed_mps: NonNeg = 0.0
    toward_deg: Finite = 0.0


class WindCfg(_M):
    speed_mps: NonNeg = 0.0
    from_deg: Finite = 0.0


class BottomCfg(_M):
    depth_m: PosFloat = 5.0
    slope_north: Annotated[float, Field(ge=-0.5, le=0.5)] = 0.0
    slope_east: Annotated[float, Field(ge=-0.5, le=0.5)] = 0.0


class EnvironmentCfg(_M):
    current: CurrentCfg = CurrentCfg()
    wind: WindCfg = WindCfg()
    bottom: BottomCfg = BottomCfg()


class TargetCfg(_M):
    """A true target: a moored ``buoy`` (float at the surface, line, sinker) or a ``sphere``
    (centre at ``down_m``)."""

    kind: Literal["buoy", "sphere"] = "buoy"
    north_m: Finite
    east_m: Finite
    down_m: NonNeg = 0.0
    radius_m: PosFloat = 0.15


class ObstacleCfg(_M):
    """An obstacle: ``boat`` (a box: length, width, heading, freeboard), ``pile`` (a vertical
    cylinder from the bottom to ``height_m`` above the water)."""

    kind: Literal["boat", "pile"]
    north_m: Finite
    east_m: Finite
    length_m: PosFloat = 6.0
    width_m: PosFloat = 2.5
    heading_deg: Finite = 0.0
    radius_m: PosFloat = 0.3
    height_m: PosFloat = 1.0


class AuvStart(_M):
    north_m: Finite = 0.0
    east_m: Finite = 0.0
    depth_m: NonNeg = 1.5
    yaw_deg: Finite = 0.0


class Jitter(_M):
    """Random start-pose perturbation (the paper's "random initial pose"), uniform within +-."""

    position_m: NonNeg = 0.0
    yaw_deg: NonNeg = 0.0


class AreaCfg(_M):
    """A rectangle for lawnmower coverage: first corner, length along heading, width to starboard."""

    north_m: Finite
    east_m: Finite
    length_m: PosFloat
    width_m: PosFloat
    heading_deg: Finite = 0.0


class CoverageCfg(_M):
    kind: Literal["waypoints", "lawnmower"] = "waypoints"
    waypoints: list[tuple[Finite, Finite]] | None = None  # (north_m, east_m)
    area: AreaCfg | None = None
    lane_spacing_m: PosFloat = 8.0


class AuvCfg(_M):
    start: AuvStart = AuvStart()
    start_jitter: Jitter = Jitter()
    coverage: CoverageCfg = CoverageCfg(waypoints=[(5.0, 0.0), (25.0, 0.0)])
    depth_m: NonNeg = 1.5
    lookahead_m: PosFloat = 3.0
    acceptance_radius_m: PosFloat = 1.371
    guidance_law: Literal["proportional", "integral", "ilos", "alos"] = "proportional"
    guidance_gain: NonNeg = 0.0  # ki / kappa / gamma of the chosen law (0 for proportional)
    surge_pwm_us: Annotated[int, Field(ge=1500, le=1900)] = 1570
    target_repeat_s: PosFloat = 2.0
    start_s: NonNeg = 0.0


class UsvStart(_M):
    north_m: Finite = 0.0
    east_m: Finite = 0.0
    heading_deg: Finite = 0.0


class UsvCfg(_M):
    start: UsvStart = UsvStart()
    start_jitter: Jitter = Jitter()
    waypoint_spacing_m: PosFloat = 10.0
    acceptance_radius_m: PosFloat = 5.0
    lookahead_m: PosFloat = 8.0
    speed_mps: PosFloat = 2.0
    standoff_m: NonNeg = 5.0
    guidance_law: Literal["proportional", "integral", "ilos", "alos"] = "proportional"
    guidance_gain: NonNeg = 0.0
    safety_margin_m: NonNeg = 3.0
    arrival_tolerance_m: PosFloat = 2.0


class OutageCfg(_M):
    start_s: NonNeg
    end_s: NonNeg


class LinkCfg(_M):
    delay_s: NonNeg = 0.05
    jitter_s: NonNeg = 0.0
    loss: Prob = 0.0
    outages: list[OutageCfg] = []


class SensorsCfg(_M):
    """Device parameters passed to the simulators (field names of their parameter dataclasses)."""

    sonar: dict[str, Any] = {}
    lidar: dict[str, Any] = {}
    gnss: dict[str, Any] = {}
    usbl: dict[str, Any] = {}
    depth: dict[str, Any] = {}
    ahrs: dict[str, Any] = {}


class ManualCfg(_M):
    duration_s: PosFloat
    joy_u: Annotated[float, Field(ge=0, le=1000)] = 0.0
    joy_r: Annotated[float, Field(ge=-1000, le=1000)] = 0.0


class EventCfg(_M):
    """At ``t_s``: a ground-station ``command`` (abort / hold / resume) to ``vehicle``, or a
    period of ``manual`` control of the USV."""

    t_s: NonNeg
    command: Literal["abort", "hold", "resume"] | None = None
    vehicle: Literal["auv", "usv", "all"] = "all"
    manual: ManualCfg | None = None


class ExpectCfg(_M):
    outcome: Literal["target_reached", "no_target", "aborted", "timeout"] = "target_reached"


class Scenario(_M):
    name: str = "custom"
    description: str = ""
    seed: Annotated[int, Field(ge=0)] = 0
    origin: Origin = Origin()
    time: TimeCfg = TimeCfg()
    environment: EnvironmentCfg = EnvironmentCfg()
    targets: list[TargetCfg] = []
    obstacles: list[ObstacleCfg] = []
    auv: AuvCfg = AuvCfg()
    usv: UsvCfg = UsvCfg()
    link: LinkCfg = LinkCfg()
    sensors: SensorsCfg = SensorsCfg()
    detection: dict[str, Any] = {}
    events: list[EventCfg] = []
    expect: ExpectCfg = ExpectCfg()

    def with_(self, **changes) -> "Scenario":
        """A copy with top-level keys replaced (each a model or a dict), validated again."""
        d = self.model_dump()
        d.update({k: (v.model_dump() if isinstance(v, BaseModel) else v) for k, v in changes.items()})
        return parse_scenario(d)


# --------------------------------------------------------------------------- errors
def _path(loc: tuple) -> str:
    out = "scenario"
    for p in loc:
        if isinstance(p, int):
            out += f"[{p}]"
        elif p in ("function-after", "tagged-union") or str(p).startswith(("function-", "literal[", "tuple[")):
            continue
        else:
            out += f".{p}"
    return out


def _num(v: Any) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) else str(v)


def validation_message(err: dict) -> str:
    """One pydantic error (``ValidationError.errors()`` item) in the project's words ("unknown key", ...)."""
    return _message(err)


def _message(err: dict) -> str:
    t, ctx = err["type"], {k: _num(v) for k, v in (err.get("ctx", {}) or {}).items()}
    if t == "extra_forbidden":
        return "unknown key"
    if t == "missing":
        return "required key is missing"
    if t == "greater_than":
        return f"must be > {ctx.get('gt')}"
    if t == "greater_than_equal":
        return f"must be >= {ctx.get('ge')}"
    if t == "less_than":
        return f"must be < {ctx.get('lt')}"
    if t == "less_than_equal":
        return f"must be <= {ctx.get('le')}"
    if t == "finite_number":
        return "must be a finite number"
    if t == "literal_error":
        return f"must be one of {ctx.get('expected')}"
    if t in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        return f"must be a number{' (an integer)' if t.startswith('int') else ''}, got {err.get('input')!r}"
    if t == "value_error":
        return str(err["msg"]).removeprefix("Value error, ")
    return str(err["msg"]).lower()


def parse_scenario(data: Any) -> Scenario:
    """A mapping (from YAML) -> a validated Scenario, or one ConfigError line naming the key."""
    if not isinstance(data, dict):
        raise ConfigError("scenario: the file must be a YAML mapping of keys (name, targets, auv, usv, ...)")
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        raise ConfigError(f"{_path(err['loc'])}: {_message(err)}") from None
    _cross_checks(sc)
    return sc


def _bad(path: str, why: str) -> ConfigError:
    return ConfigError(f"scenario.{path}: {why}")


def _check_fields(path: str, d: dict, cls) -> None:
    names = {f.name for f in dc_fields(cls)}
    for k in d:
        if k not in names:
            raise _bad(f"{path}.{k}", f"unknown key (known: {', '.join(sorted(names))})")


def _cross_checks(sc: Scenario) -> None:
    from .. import frames

    b = sc.environment.bottom

    def depth_at(n: float, e: float) -> float:
        return b.depth_m + b.slope_north * n + b.slope_east * e

    for i, t in enumerate(sc.targets):
        d = depth_at(t.north_m, t.east_m)
        if d <= 0.5:
            raise _bad(f"targets[{i}]", f"the water at ({t.north_m}, {t.east_m}) is only {d:.2f} m deep")
        if t.kind == "sphere" and t.down_m + t.radius_m > d:
            raise _bad(f"targets[{i}].down_m", f"the target ({t.down_m} m + radius {t.radius_m} m) is below the "
                       f"bottom ({d:.2f} m deep there)")
        if t.kind == "buoy" and t.down_m != 0.0:
            raise _bad(f"targets[{i}].down_m", "a buoy floats at the surface: leave down_m out (0)")
    a = sc.auv
    if a.start.depth_m >= depth_at(a.start.north_m, a.start.east_m):
        raise _bad("auv.start.depth_m", "the AUV would start below the bottom")
    cov = a.coverage
    if cov.kind == "waypoints":
        if not cov.waypoints or len(cov.waypoints) < 2:
            raise _bad("auv.coverage.waypoints", "needs at least two (north_m, east_m) waypoints")
        if cov.area is not None:
            raise _bad("auv.coverage.area", "only for kind: lawnmower")
        wps = list(cov.waypoints)
        for i, (n, e) in enumerate(wps):
            if a.depth_m >= depth_at(n, e) - 0.3:
                raise _bad(f"auv.coverage.waypoints[{i}]", f"the path depth {a.depth_m} m is at or below the bottom")
        for i in range(len(wps) - 1):
            L = math.hypot(wps[i + 1][0] - wps[i][0], wps[i + 1][1] - wps[i][1])
            if a.acceptance_radius_m >= L:
                raise _bad("auv.acceptance_radius_m", f"{a.acceptance_radius_m} m must be smaller than the coverage "
                           f"leg {i} -> {i + 1} ({L:.2f} m): switches would cascade (paper Eq 23)")
    else:
        if cov.area is None:
            raise _bad("auv.coverage.area", "required for kind: lawnmower")
        if cov.waypoints is not None:
            raise _bad("auv.coverage.waypoints", "only for kind: waypoints")
        if a.acceptance_radius_m >= min(cov.lane_spacing_m, cov.area.length_m):
            raise _bad("auv.acceptance_radius_m", f"{a.acceptance_radius_m} m must be smaller than the lane spacing "
                       f"and the lane length (paper Eq 23)")
        if cov.lane_spacing_m > cov.area.width_m:
            raise _bad("auv.coverage.lane_spacing_m", f"must be <= the area width ({cov.area.width_m} m)")
    u = sc.usv
    if u.acceptance_radius_m >= u.waypoint_spacing_m:
        raise _bad("usv.acceptance_radius_m", f"{u.acceptance_radius_m} m must be smaller than "
                   f"usv.waypoint_spacing_m ({u.waypoint_spacing_m} m): switches would cascade and the stop "
                   "criterion would fire early (paper Eq 24, Section 3.2.3; PAPER_NOTES)")
    if u.arrival_tolerance_m > u.acceptance_radius_m + 5:
        raise _bad("usv.arrival_tolerance_m", "is implausibly larger than the acceptance radius")
    for i, o in enumerate(sc.link.outages):
        if o.end_s <= o.start_s:
            raise _bad(f"link.outages[{i}].end_s", f"must be > start_s ({o.start_s})")
    for i, ev in enumerate(sc.events):
        if (ev.command is None) == (ev.manual is None):
            raise _bad(f"events[{i}]", "give exactly one of command or manual")
        if ev.manual is not None and ev.vehicle not in ("usv", "all"):
            raise _bad(f"events[{i}].vehicle", "manual control is the USV's (steering wheel / joystick)")
        if ev.t_s >= sc.time.max_duration_s:
            raise _bad(f"events[{i}].t_s", f"is after the end of the run ({sc.time.max_duration_s} s)")
    # obstacles must not sit on the start poses
    for i, o in enumerate(sc.obstacles):
        reach = (math.hypot(o.length_m, o.width_m) / 2 if o.kind == "boat" else o.radius_m) + 1.0
        for who, n, e in (("usv", u.start.north_m, u.start.east_m), ("auv", a.start.north_m, a.start.east_m)):
            if math.hypot(o.north_m - n, o.east_m - e) < reach + (4.0 if who == "usv" else 0.5):
                raise _bad(f"obstacles[{i}]", f"overlaps the {who}'s start position")
    # device parameter dictionaries: only the simulators' field names
    from ..sensors.lidar import Mrs1000Params
    from ..sensors.sonar import MicronParams

    _check_fields("sensors.sonar", sc.sensors.sonar, MicronParams)
    _check_fields("sensors.lidar", sc.sensors.lidar, Mrs1000Params)
    for name, mod, cls in (("gnss", "gnss", "GnssParams"), ("usbl", "usbl", "UsblParams"),
                           ("depth", "depth", "DepthParams"), ("ahrs", "ahrs", "AhrsParams")):
        d = getattr(sc.sensors, name)
        if d:
            import importlib

            try:
                c = getattr(importlib.import_module(f"seatandem.sensors.{mod}"), cls)
            except (ImportError, AttributeError):
                raise _bad(f"sensors.{name}", "this simulator is not available") from None
            _check_fields(f"sensors.{name}", d, c)
    from ..perception.config import DetectionConfig

    _check_fields("detection", sc.detection, DetectionConfig)
    _ = frames  # (directions are converted where the environment is built)


# --------------------------------------------------------------------------- files
def builtin_names() -> list[str]:
    base = resources.files("seatandem") / "scenarios"
    return sorted(p.name[:-5] for p in base.iterdir() if p.name.endswith(".yaml"))


def builtin_text(name: str) -> str:
    base = resources.files("seatandem") / "scenarios"
    f = base / f"{name}.yaml"
    if not f.is_file():
        raise ConfigError(f"no built-in scenario {name!r} (built-ins: {', '.join(builtin_names())})")
    return f.read_text(encoding="utf-8")


def _load_yaml(text: str, where: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        pos = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        raise ConfigError(f"{where}: not valid YAML{pos}: {getattr(exc, 'problem', None) or exc}") from None


def load_scenario(name_or_path: str | Path | None = None) -> Scenario:
    """A built-in scenario by name, or a YAML file by path (default: pyhajarvi)."""
    ref = str(name_or_path) if name_or_path is not None else DEFAULT_SCENARIO
    p = Path(ref)
    if ref in builtin_names() and not p.is_file():  # a built-in name, unless a file of that name is here
        return parse_scenario(_load_yaml(builtin_text(ref), f"scenario {ref}"))
    if not p.exists():
        raise ConfigError(f"scenario {ref!r}: no such file and no such built-in ({', '.join(builtin_names())})")
    if p.is_dir():
        raise ConfigError(f"scenario {ref!r} is a directory, not a YAML file")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"scenario {ref!r}: cannot read ({exc})") from None
    return parse_scenario(_load_yaml(text, str(p)))
