"""`seatandem estimate LOG --model usv3dof|tf --out DIR`: models from a log (paper Sections 2.2-2.3).

--model usv3dof: the hull coefficients of Table 4 (estimation.hull) -> DIR/usv_params.yaml
  (UsvParams names, Fossen sign; `estimation.load_usv_params`), DIR/estimate.json (paper names
  and signs, 95 % intervals, fits, correlations, identifiability), DIR/fig5_velocities.png.
--model tf: transfer functions with a dead time (estimation.transfer). Without --output, both of
  the paper's (Eq 10: f(joy_u) -> n_rpm, 2 poles 2 zeros; Eq 12: f(joy_r) -> p_nozzle, 1 pole)
  -> DIR/waterjet_params.yaml (when the structures are the paper's), DIR/estimate.json,
  DIR/fig3_transfer.png. With --output COL [--input COL --order N --zeros M], that one.
"""

from __future__ import annotations

import argparse

from ._common import add_json, emit, parse_speed_dir


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("estimate", help="estimate the USV hull coefficients or transfer functions from a log",
                       description="Estimate the paper's USV hull coefficients (Table 4, --model usv3dof) or "
                       "transfer functions with a dead time (Eqs 10 and 12, --model tf) from a `seatandem simulate "
                       "usv` CSV log or an MCAP log (topics /Joy_u, /Joy_r and the USV odometry). Writes a YAML "
                       "model, a JSON report and Fig 3/Fig 5 analogues into DIR; nothing on error.")
    p.add_argument("log", metavar="LOG", help="CSV log (simulate-usv format) or MCAP log")
    p.add_argument("--model", required=True, choices=("usv3dof", "tf"), help="what to estimate")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (written only on success)")
    p.add_argument("--input", metavar="COL", help="tf: input column (default: joy_u for n_rpm, joy_r for p_nozzle)")
    p.add_argument("--output", metavar="COL", help="tf: output column (default: both n_rpm and p_nozzle)")
    p.add_argument("--order", type=int, metavar="N", help="tf: number of poles (default 2 for n_rpm, 1 for p_nozzle)")
    p.add_argument("--zeros", type=int, metavar="M", help="tf: number of zeros, 0..N (N = biproper; default "
                   "2 for n_rpm as Eq 10, 0 for p_nozzle, else 0)")
    p.add_argument("--raw-input", action="store_true", help="tf: identify from the raw joystick column instead of "
                   "its Table 2 lookup f(Joy_u), f(Joy_r) (what Eqs 10 and 12 act on)")
    p.add_argument("--max-delay", type=float, default=1.0, metavar="S", help="tf: largest dead time searched [s] (default 1)")
    p.add_argument("--offset", action="store_true", help="tf: also estimate a constant output offset")
    p.add_argument("--current", metavar="SPEED,DIR_DEG", help="usv3dof: known current (speed, toward); default: "
                   "estimated from v over ground (zero when v is identically 0)")
    p.add_argument("--thrust", choices=("joystick", "measured"), default="joystick",
                   help="usv3dof: thrust from the joystick through the paper's waterjet model (default) or from the "
                   "logged n_rpm and p_nozzle")
    p.add_argument("--no-wind", action="store_true", help="usv3dof: do not estimate a constant wind (its yaw "
                   "moment, known windage); by default it is estimated (identifiable up to its sense)")
    p.add_argument("--starts", type=int, default=4, metavar="K", help="usv3dof: optimisation starts per axis (default 4)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random extra starts (default 0)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import math

    import numpy as np

    from ..errors import ConfigError
    from ..estimation.logs import read_log
    from ..io.atomic import atomic_dir
    from ._common import dumps

    if args.order is not None and not 1 <= args.order <= 6:
        raise ConfigError(f"--order must be 1..6, got {args.order}")
    if args.zeros is not None and args.zeros < 0:
        raise ConfigError(f"--zeros must be >= 0, got {args.zeros}")
    if not (math.isfinite(args.max_delay) and args.max_delay >= 0):
        raise ConfigError(f"--max-delay must be >= 0, got {args.max_delay}")
    if args.starts < 1:
        raise ConfigError(f"--starts must be >= 1, got {args.starts}")
    log = read_log(args.log)
    if args.model == "usv3dof":
        data, write = _usv3dof(args, log, np)
    else:
        data, write = _tf(args, log, np)
    with atomic_dir(args.out) as tmp:
        write(tmp)
        (tmp / "estimate.json").write_text(dumps(data) + "\n")
        files = sorted(p.name for p in tmp.iterdir())
    data["out"] = str(args.out)
    data["files"] = files
    emit(args, data, _text(args.model, data))
    return 0


def _usv3dof(args, log, np):
    from ..estimation.hull import estimate_hull
    from ..estimation.params_io import write_usv_params_yaml
    from ..vehicles.environment import Current

    cur = parse_speed_dir(args.current, "--current")
    current = "auto" if cur is None else tuple(float(v) for v in Current(*cur).ned[:2])
    fit = estimate_hull(log, current=current, thrust=args.thrust, n_starts=args.starts,
                        rng=np.random.default_rng(args.seed), wind="none" if args.no_wind else "estimate")
    data = {"model": "usv3dof", "log": str(args.log), "n_samples": log.n, "dt_s": log.dt,
            "duration_s": log.duration_s} | fit.summary()

    def write(tmp):
        write_usv_params_yaml(fit.params, tmp / "usv_params.yaml",
                              header=f"estimated by `seatandem estimate {args.log} --model usv3dof`\n"
                                     f"fit_u {fit.fit_u_pct:.1f} %, fit_r {fit.fit_r_pct:.1f} %")
        if not args.no_figures:
            from ..report.estimation import plot_hull_fit

            plot_hull_fit(log, fit, tmp / "fig5_velocities.png")

    return data, write


def _tf(args, log, np):
    from ..estimation.params_io import write_waterjet_params_yaml
    from ..estimation.transfer import identify_from_log

    imap = "none" if args.raw_input else "table2"
    if args.output is None:
        if args.input is not None or args.order is not None or args.zeros is not None:
            from ..errors import ConfigError

            raise ConfigError("--input/--order/--zeros need --output COL (without it both paper transfer functions "
                              "are identified with the paper's structures)")
        outputs = ["n_rpm", "p_nozzle"]
    else:
        outputs = [args.output]
    fits = [identify_from_log(log, o, args.input, args.order, args.zeros, imap, args.max_delay, args.offset)
            for o in outputs]
    data = {"model": "tf", "log": str(args.log), "n_samples": log.n, "dt_s": log.dt,
            "transfer_functions": {f.output_name: f.summary() for f in fits}}
    for f in fits:
        data[f"fit_{f.output_name}_pct"] = f.fit_pct
        data[f"delay_{f.output_name}_s"] = f.delay_s
    wj = {}
    for f in fits:
        if imap != "table2" or f.offset:
            continue
        if f.output_name == "n_rpm" and (f.n_poles, f.n_zeros) == (2, 2):
            wj["rpm_num"] = list(f.num)
            wj["rpm_den"] = list(f.den[1:])
        if f.output_name == "p_nozzle" and (f.n_poles, f.n_zeros) == (1, 0):
            wj["nozzle_tau_s"] = 1.0 / f.den[1]
            wj["nozzle_delay_s"] = f.delay_s
            data["nozzle_gain"] = f.dc_gain  # Eq 12: -1 (the model's NOZZLE_SIGN is fixed, not written)

    def write(tmp):
        if wj:
            write_waterjet_params_yaml(wj, tmp / "waterjet_params.yaml",
                                       header=f"estimated by `seatandem estimate {args.log} --model tf`")
        if not args.no_figures:
            from ..report.estimation import plot_tf_fits

            plot_tf_fits(log.t, fits, [log.column(f.output_name) for f in fits], tmp / "fig3_transfer.png")

    return data, write


def _text(model: str, d: dict) -> str:
    if model == "usv3dof":
        ci = d["ci95"]
        lines = [f"USV hull from {d['log']} ({d['n_samples']} samples, {d['duration_s']:.0f} s); paper names and signs:"]
        for k in ("X_u", "X_udot", "X_uu", "N_r", "N_rdot", "N_rr"):
            lines.append(f"  {k:7s} {d[k]:12.4g}   95 % [{ci[k][0]:.4g}, {ci[k][1]:.4g}]")
        lines.append(f"  m - X_udot = {d['m_minus_X_udot']:.1f} kg, I_z - N_rdot = {d['I_z_minus_N_rdot']:.1f} kg m^2")
        lines.append(f"  fit u {d['fit_u_pct']:.1f} % (filtered {d['fit_u_filtered_pct']:.1f} %), r {d['fit_r_pct']:.1f} % "
                     f"(filtered {d['fit_r_filtered_pct']:.1f} %); SI first order: u {d['si_fit_u_pct']:.1f} %, "
                     f"r {d['si_fit_r_pct']:.1f} %")
        lines += [f"  - {s}" for s in d["identifiability"]]
        if d["at_bound"]:
            lines.append(f"  - at a sign bound (the data push past the physical sign; the interval is one-sided): "
                         f"{', '.join(d['at_bound'])}")
        if d["wind"] is not None:
            w = d["wind"]
            lines.append(f"  wind estimated from the yaw moment: {w['speed_mps']:.2f} m/s, axis {w['from_deg_mod_180']:.0f} deg "
                         f"(from that direction or its opposite; the moment cannot tell)")
        if any(d["current_ned_mps"]):
            lines.append(f"  current estimated from v: north {d['current_ned_mps'][0]:+.3f}, east {d['current_ned_mps'][1]:+.3f} m/s")
        lines.append(f"wrote {d['out']}/: {', '.join(d['files'])}")
        return "\n".join(lines)
    lines = []
    for name, tf in d["transfer_functions"].items():
        lines.append(f"{tf['input']} -> {name}: num {['%.4g' % v for v in tf['num']]} den {['%.4g' % v for v in tf['den']]} "
                     f"delay {tf['delay_s']:.3f} s, fit {tf['fit_pct']:.1f} %")
    lines.append(f"wrote {d['out']}/: {', '.join(d['files'])}")
    return "\n".join(lines)
