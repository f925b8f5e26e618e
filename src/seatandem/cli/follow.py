"""`seatandem follow usv|auv`: one vehicle along a path in current and wind (paper Figs 15-19).

Path files (``--path FILE``), waypoints in the mission's local NED frame [m]:

- CSV (``.csv``): one waypoint per line, ``north_m,east_m`` or ``north_m,east_m,down_m``; an
  optional header line naming those columns; blank lines and lines starting with ``#`` ignored.
- YAML (``.yaml``/``.yml``): ``waypoints:`` a list whose items are ``[north, east]``,
  ``[north, east, down]`` or mappings ``{north_m: .., east_m: .., down_m: ..}`` (down optional).
  No other top-level keys.

Defaults: the USV a 200 m straight leg north with 10 m spacing (Section 3.2.3), the AUV the
three-waypoint survey path of `sim.auv_follow` (Section 4.3). Writes into ``--out DIR``
(atomically): ``metrics.json``, ``trajectory.csv`` and the figures of `report.follow`.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

from ..errors import ConfigError, InputError, UserError
from ._common import add_json, dumps, emit, parse_speed_dir

LAWS = ("proportional", "integral", "ilos", "alos")
COLUMNS = ("north_m", "east_m", "down_m")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("follow", help="run one vehicle along a path with LOS guidance (Figs 15-19)",
                       description="Simulate the USV (paper model, Table 2 joystick autopilot) or the AUV "
                       "(6-DOF BlueROV2, Table 5 autopilot) following waypoints with a LOS law in a "
                       "current and wind; write the trajectory, heading, depth (AUV) and cross-track "
                       "figures and the metrics cte_rms_m, cte_max_m, cte_last50m_max_m, time_s, reached.")
    p.add_argument("vehicle", choices=("usv", "auv"), help="which vehicle")
    p.add_argument("--path", metavar="FILE", help="waypoints: CSV (north_m,east_m[,down_m]) or YAML "
                   "(waypoints: [[n, e], ...]); default: USV 200 m leg north, AUV the three-waypoint path")
    p.add_argument("--current", metavar="SPEED,DIR_DEG", help="current speed [m/s] and the direction it flows "
                   "TOWARD [deg true], e.g. 0.2,90")
    p.add_argument("--wind", metavar="SPEED,DIR_DEG", help="wind speed [m/s] and the direction it blows FROM "
                   "[deg true], e.g. 6,225 (the AUV ignores wind)")
    p.add_argument("--law", choices=LAWS, default="proportional", help="LOS law (default: proportional, "
                   "the paper's Table 5 Ki = 0)")
    p.add_argument("--seed", type=int, default=0, help="seed of the run's random generator (default 0)")
    p.add_argument("--dp-hold", type=float, default=0.0, metavar="S",
                   help="USV only: after the last waypoint hold position in DP for S seconds (Section 3.2.3)")
    p.add_argument("--gnss-sigma", type=float, default=0.0, metavar="M",
                   help="USV only: GNSS position noise standard deviation per axis [m] (default 0: truth)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (written atomically)")
    add_json(p)
    p.set_defaults(func=_run)


def _number(text: str, where: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"{where}: {text!r} is not a number") from None
    if not math.isfinite(v):
        raise InputError(f"{where}: {text!r} is not finite")
    return v


def read_path_file(path: str | Path) -> list[list[float]]:
    """Waypoints from a CSV or YAML file (module docstring); InputError naming file and row."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"--path {path}: no such file")
    suffix = path.suffix.lower()
    rows: list[list[float]] = []
    if suffix == ".csv":
        with open(path, newline="") as f:
            for lineno, rec in enumerate(csv.reader(f), start=1):
                if not rec or not "".join(rec).strip() or rec[0].strip().startswith("#"):
                    continue
                cells = [c.strip() for c in rec]
                if not rows and cells[0].lower() in ("north_m", "north"):
                    if len(cells) not in (2, 3) or any(c.lower().rstrip("_m") not in ("north", "east", "down")
                                                       for c in cells):
                        raise InputError(f"{path}:{lineno}: header must be north_m,east_m[,down_m], got {rec}")
                    continue
                if len(cells) not in (2, 3):
                    raise InputError(f"{path}:{lineno}: expected 2 or 3 columns (north_m,east_m[,down_m]), "
                                     f"got {len(cells)}")
                rows.append([_number(c, f"{path}:{lineno} column {COLUMNS[i]}") for i, c in enumerate(cells)])
    elif suffix in (".yaml", ".yml"):
        import yaml

        try:
            doc = yaml.safe_load(path.read_text())
        except yaml.YAMLError as exc:
            raise InputError(f"{path}: not valid YAML ({exc})") from None
        if not isinstance(doc, dict) or "waypoints" not in doc:
            raise InputError(f"{path}: expected a mapping with a 'waypoints' list")
        unknown = set(doc) - {"waypoints"}
        if unknown:
            raise InputError(f"{path}: unknown key(s) {sorted(unknown)}; only 'waypoints' is allowed")
        items = doc["waypoints"]
        if not isinstance(items, list):
            raise InputError(f"{path}: 'waypoints' must be a list")
        for i, item in enumerate(items):
            where = f"{path}: waypoint {i}"
            if isinstance(item, dict):
                bad = set(item) - set(COLUMNS)
                if bad or "north_m" not in item or "east_m" not in item:
                    raise InputError(f"{where}: needs north_m and east_m (down_m optional), got keys {sorted(item)}")
                vals = [item["north_m"], item["east_m"]] + ([item["down_m"]] if "down_m" in item else [])
            elif isinstance(item, list) and len(item) in (2, 3):
                vals = item
            else:
                raise InputError(f"{where}: must be [north, east], [north, east, down] or a mapping, got {item!r}")
            rows.append([_number(str(v), f"{where} {COLUMNS[k]}") for k, v in enumerate(vals)])
    else:
        raise InputError(f"--path {path}: unknown file type {suffix!r} (use .csv, .yaml or .yml)")
    if len(rows) < 2:
        raise InputError(f"{path}: needs at least two waypoints, got {len(rows)}")
    if len({len(r) for r in rows}) != 1:
        raise InputError(f"{path}: all waypoints must have the same number of columns")
    return rows


def _run(args: argparse.Namespace) -> int:
    from ..vehicles.environment import Current, Wind

    cur = parse_speed_dir(args.current, "--current")
    wnd = parse_speed_dir(args.wind, "--wind")
    current = Current(*cur) if cur else Current()
    wind = Wind(*wnd) if wnd else Wind()
    waypoints = read_path_file(args.path) if args.path else None
    if not (math.isfinite(args.dp_hold) and args.dp_hold >= 0):
        raise ConfigError(f"--dp-hold must be >= 0 seconds, got {args.dp_hold}")
    if not (math.isfinite(args.gnss_sigma) and args.gnss_sigma >= 0):
        raise ConfigError(f"--gnss-sigma must be >= 0, got {args.gnss_sigma}")
    extras = {}
    if args.vehicle == "usv":
        from ..guidance.los import USV_ACCEPTANCE_RADIUS_M
        from ..sim.usv_follow import run_usv_follow

        result = run_usv_follow(waypoints, current, wind, args.law, args.seed, dp_hold_s=args.dp_hold,
                                gnss_sigma_m=args.gnss_sigma)
        radius = USV_ACCEPTANCE_RADIUS_M
        extras["active_path"] = getattr(result, "extra_series", {}).get("active_path")
    else:
        if args.dp_hold or args.gnss_sigma:
            raise ConfigError("--dp-hold and --gnss-sigma apply to the USV only (the AUV STOPs at the end)")
        try:
            from ..sim.auv_follow import run_auv_follow
        except ImportError:
            raise UserError("AUV model not available (seatandem.sim.auv_follow is missing)") from None
        from ..guidance.los import AUV_ACCEPTANCE_RADIUS_M

        result = run_auv_follow(waypoints=waypoints, current=current, law=args.law, seed=args.seed, wind=wind)
        radius = AUV_ACCEPTANCE_RADIUS_M
    metrics = result.metrics()
    metrics.update({"seed": args.seed, "current": list(cur) if cur else [0.0, 0.0],
                    "wind": list(wnd) if wnd else [0.0, 0.0]})
    from ..io.atomic import atomic_dir
    from ..report.follow import write_follow_figures

    out = Path(args.out)
    with atomic_dir(out) as tmp:
        figs = write_follow_figures(result, tmp, acceptance_radius_m=radius, active_path=extras.get("active_path"))
        _write_csv(result, tmp / "trajectory.csv")
        files = sorted([f.name for f in figs] + ["trajectory.csv", "metrics.json"])
        metrics["files"] = files
        (tmp / "metrics.json").write_text(dumps(metrics) + "\n")
    metrics["out"] = str(out)
    text = "\n".join([f"{args.vehicle} follow ({args.law} LOS): reached={metrics['reached']} "
                      f"time={metrics['time_s']:.1f} s",
                      f"cross-track error: rms {metrics['cte_rms_m']:.3f} m, max {metrics['cte_max_m']:.3f} m, "
                      f"last 50 m max {metrics['cte_last50m_max_m']:.3f} m",
                      f"wrote {', '.join(files)} to {out}"])
    emit(args, json.loads(dumps(metrics)), text)
    return 0


def _write_csv(result, path: Path) -> None:
    cols = ["t_s", "north_m", "east_m", "yaw_rad", "yaw_cmd_rad", "cte_m", "along_m"]
    series = [result.t, result.north, result.east, result.yaw, result.yaw_cmd, result.cte, result.along]
    if result.down is not None:
        cols += ["down_m"]
        series += [result.down]
    if result.depth_cmd is not None:
        cols += ["depth_cmd_m"]
        series += [result.depth_cmd]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for row in zip(*series):
            w.writerow([f"{float(v):.6g}" for v in row])
