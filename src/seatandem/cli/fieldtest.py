"""`seatandem fieldtest usv --out LOG.csv`: a realistic synthetic field-test log (estimation.fieldtest)."""

from __future__ import annotations

import argparse

from ._common import add_json, emit, parse_speed_dir


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("fieldtest", help="write a realistic synthetic field-test log for the estimator")
    s = p.add_subparsers(dest="fieldtest_command", metavar="VEHICLE")
    s.required = True
    u = s.add_parser("usv", help="the paper's USV driven by random joystick steps (Fig 3), with current, wind, noise",
                     description="Simulate a manoeuvring field test of the paper's USV: random joystick steps as in "
                     "Fig 3, a current and wind (Section 4.3 defaults), noisy GPS-derived velocities over ground "
                     "(body axes), heading, position, engine rpm and nozzle position. Writes the `seatandem simulate "
                     "usv` CSV columns (u, v over ground; see estimation/fieldtest.py) for `seatandem estimate`.")
    u.add_argument("--out", required=True, metavar="LOG.csv", help="output log (written only on success)")
    u.add_argument("--minutes", type=float, default=10.0, help="duration [min] (default 10)")
    u.add_argument("--seed", type=int, default=0, help="seed of the joystick sequence and the noise (default 0)")
    u.add_argument("--rate", type=float, default=10.0, metavar="HZ", help="log rate [Hz]: 20, 10, 5, 4, 2 or 1 (default 10, GPS rate)")
    u.add_argument("--current", metavar="SPEED,DIR_DEG", help="current [m/s] and the direction it flows TOWARD (default 0.15,180)")
    u.add_argument("--wind", metavar="SPEED,DIR_DEG", help="wind [m/s] and the direction it blows FROM (default 3.7,202.5)")
    u.add_argument("--calm", action="store_true", help="no current and no wind (the paper's model with noise only)")
    u.add_argument("--noise-u", type=float, default=0.05, metavar="SIGMA", help="speed noise on u, v [m/s] (default 0.05)")
    u.add_argument("--noise-r", type=float, default=0.005, metavar="SIGMA", help="yaw-rate noise [rad/s] (default 0.005)")
    u.add_argument("--truth", action="store_true", help="add columns u_true, v_true, r_true, u_water, cur_north, cur_east")
    add_json(u)
    u.set_defaults(func=_usv)


def _usv(args: argparse.Namespace) -> int:
    import numpy as np

    from ..errors import ConfigError
    from ..estimation.fieldtest import FieldTestConfig, make_fieldtest_log, write_log_csv

    cur = parse_speed_dir(args.current, "--current")
    wind = parse_speed_dir(args.wind, "--wind")
    if args.calm and (cur or wind):
        raise ConfigError("--calm excludes --current and --wind")
    kw = dict(minutes=args.minutes, rate_hz=args.rate, sigma_u=args.noise_u, sigma_r=args.noise_r, truth=args.truth)
    if args.calm:
        kw.update(current_mps=0.0, wind_mps=0.0)
    if cur:
        kw.update(current_mps=cur[0], current_toward_deg=cur[1])
    if wind:
        kw.update(wind_mps=wind[0], wind_from_deg=wind[1])
    cfg = FieldTestConfig(**kw)
    log = make_fieldtest_log(cfg, np.random.default_rng(args.seed))
    write_log_csv(log, args.out)
    data = {"out": args.out, "rows": log.n, "duration_s": log.duration_s, "rate_hz": cfg.rate_hz,
            "seed": args.seed, "current_mps": cfg.current_mps, "current_toward_deg": cfg.current_toward_deg,
            "wind_mps": cfg.wind_mps, "wind_from_deg": cfg.wind_from_deg, "noise_u_mps": cfg.sigma_u,
            "noise_r_radps": cfg.sigma_r, "columns": list(log.columns())}
    emit(args, data, f"wrote {log.n} rows ({log.duration_s:.0f} s at {cfg.rate_hz:g} Hz) to {args.out}")
    return 0
