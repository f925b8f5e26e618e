"""`seatandem bench`: run every registered benchmark and print value, unit, target, met."""

from __future__ import annotations

import argparse
import fnmatch
import sys

from ._common import add_json, dumps


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="run the benchmark suite (exits 0 whatever the figures)",
                       description="Run the project's benchmarks and compare each with its target. "
                       "Figures are medians over repeats; exits 0 whatever they are.")
    p.add_argument("--quick", action="store_true", help="tiny sizes: checks the benchmarks run, not the speed")
    p.add_argument("-k", "--select", metavar="GLOB", action="append",
                   help="only benchmarks whose name matches GLOB (repeatable)")
    p.add_argument("--list", action="store_true", help="list the benchmarks and their targets, run nothing")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..bench import IMPORT_ERRORS, discover
    from ..errors import ConfigError

    reg = discover()
    for mod, err in IMPORT_ERRORS.items():
        print(f"seatandem bench: benchmarks of {mod!r} could not load: {err}", file=sys.stderr)
    names = sorted(reg)
    if args.select:
        names = [n for n in names if any(fnmatch.fnmatch(n, g) for g in args.select)]
        if not names:
            raise ConfigError(f"no benchmark matches {args.select}; `seatandem bench --list` lists them")
    rows = []
    for name in names:
        b = reg[name]
        if args.list:
            rows.append({"name": name, "unit": b.unit, "target": b.target, "better": b.better})
            continue
        try:
            value = float(b.func(args.quick))
            err = None
        except Exception as exc:  # a broken benchmark is reported, the others still run
            value, err = float("nan"), f"{type(exc).__name__}: {exc}"
        rows.append({"name": name, "value": value, "unit": b.unit, "target": b.target,
                     "better": b.better, "met": b.met(value), "quick": args.quick, "error": err})
        if not args.json:
            op = "<=" if b.better == "lower" else ">="
            mark = "yes" if b.met(value) else "NO"
            extra = f"  ({err})" if err else ""
            print(f"{name:32s} {value:14.4g} {b.unit:14s} target {op} {b.target:<10g} met: {mark}{extra}")
            sys.stdout.flush()
    if args.json:
        print(dumps({"quick": args.quick, "benchmarks": rows, "import_errors": IMPORT_ERRORS}))
    elif args.list:
        for r in rows:
            op = "<=" if r["better"] == "lower" else ">="
            print(f"{r['name']:32s} {r['unit']:14s} target {op} {r['target']}")
    return 0
