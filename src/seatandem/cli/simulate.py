"""`seatandem simulate usv`: drive the USV model with a joystick time series, write a CSV log."""

from __future__ import annotations

import argparse

from ._common import add_json, emit, parse_speed_dir


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="open-loop simulation of a vehicle model from an input file")
    s = p.add_subparsers(dest="simulate_command", metavar="VEHICLE")
    s.required = True
    u = s.add_parser("usv", help="drive the USV with a joystick CSV (columns t, joy_u, joy_r)",
                     description="Drive the paper's USV model with a joystick time series (each row holds "
                     "until the next) and write a log with columns t, joy_u, joy_r, n_rpm, p_nozzle, u, v, "
                     "r, north, east, yaw (see the README for units). The format is what `seatandem "
                     "estimate` reads.")
    u.add_argument("--joystick", required=True, metavar="FILE.csv", help="input series: t [s], joy_u [0..1000], joy_r [-1000..1000]")
    u.add_argument("--out", required=True, metavar="LOG.csv", help="output log (written only on success)")
    u.add_argument("--current", metavar="SPEED,DIR_DEG", help="current speed [m/s] and the direction it flows TOWARD [deg]")
    u.add_argument("--wind", metavar="SPEED,DIR_DEG", help="wind speed [m/s] and the direction it blows FROM [deg]")
    u.add_argument("--dt", type=float, default=0.05, help="integration step and log interval [s] (must divide 0.25; default 0.05 = 20 Hz)")
    u.add_argument("--noise-u", type=float, default=0.0, metavar="SIGMA", help="white noise added to the logged u, v [m/s]")
    u.add_argument("--noise-r", type=float, default=0.0, metavar="SIGMA", help="white noise added to the logged r [rad/s]")
    u.add_argument("--seed", type=int, default=0, help="seed of the noise generator (default 0)")
    add_json(u)
    u.set_defaults(func=_usv)


def _usv(args: argparse.Namespace) -> int:
    import numpy as np

    from ..errors import ConfigError
    from ..frames import ssa
    from ..io.atomic import atomic_file
    from ..io.csvlog import USV_LOG_COLUMNS, read_joystick_csv, write_table
    from ..vehicles.environment import Current, Wind
    from ..vehicles.usv import IX_E, IX_N, IX_PSI, IX_R, IX_U, IX_V, Usv, UsvParams

    cur = parse_speed_dir(args.current, "--current")
    wind = parse_speed_dir(args.wind, "--wind")
    if args.noise_u < 0 or args.noise_r < 0:
        raise ConfigError("--noise-u and --noise-r must be >= 0")
    table = read_joystick_csv(args.joystick)
    t_in, ju_in, jr_in = table["t"], table["joy_u"], table["joy_r"]
    boat = Usv(UsvParams.paper(), dt=args.dt,
               current=Current(*cur) if cur else None, wind=Wind(*wind) if wind else None)
    n = int(np.floor((t_in[-1] - t_in[0]) / args.dt + 1e-9)) + 1
    t = t_in[0] + np.arange(n) * args.dt
    k = np.searchsorted(t_in, t + 1e-9, side="right") - 1  # zero-order hold of the input rows
    ju, jr = ju_in[k], jr_in[k]
    boat.reset(joy_u=0.0)
    out = np.empty((n, len(USV_LOG_COLUMNS)))
    for i in range(n):
        x = boat.state
        out[i] = (t[i], ju[i], jr[i], boat.rpm[0], boat.nozzle[0], x[IX_U], x[IX_V], x[IX_R],
                  x[IX_N], x[IX_E], ssa(x[IX_PSI]))
        if i + 1 < n:
            boat.step(ju[i], jr[i])
    rng = np.random.default_rng(args.seed)
    if args.noise_u > 0:
        out[:, 5] += rng.normal(0.0, args.noise_u, n)
        out[:, 6] += rng.normal(0.0, args.noise_u, n) * 0  # sway is not modelled: v stays 0
    if args.noise_r > 0:
        out[:, 7] += rng.normal(0.0, args.noise_r, n)
    with atomic_file(args.out) as f:
        write_table(f, dict(zip(USV_LOG_COLUMNS, out.T)), fmt="%.6g")
    summary = {"out": args.out, "rows": n, "duration_s": float(t[-1] - t[0]), "dt_s": args.dt,
               "final_north_m": float(out[-1, 8]), "final_east_m": float(out[-1, 9]),
               "final_u_mps": float(out[-1, 5])}
    emit(args, summary, f"wrote {n} rows ({summary['duration_s']:.1f} s at {1 / args.dt:g} Hz) to {args.out}")
    return 0
