"""`seatandem scenario list` and `seatandem scenario show NAME`: the built-in mission scenarios.

``show`` prints the YAML exactly as shipped, so a user can copy it, edit it and run it with
``seatandem run FILE`` (docs/scenarios.md documents every key).
"""

from __future__ import annotations

import argparse

from ._common import add_json, emit


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scenario", help="list or show the built-in mission scenarios",
                       description="List the built-in mission scenarios or print one as YAML (copy it, edit it, "
                       "then `seatandem run FILE`).")
    s = p.add_subparsers(dest="scenario_command", metavar="SUBCOMMAND")
    s.required = True
    lp = s.add_parser("list", help="list the built-in scenarios", description="List the built-in scenarios.")
    add_json(lp)
    lp.set_defaults(func=run_list)
    sp = s.add_parser("show", help="print a scenario as YAML",
                      description="Print a built-in scenario (or a scenario file, validated) as YAML.")
    sp.add_argument("name", metavar="NAME", help="a built-in scenario name or a YAML file")
    sp.add_argument("--resolved", action="store_true",
                    help="print the scenario with every default filled in (not just the file)")
    add_json(sp)
    sp.set_defaults(func=run_show)


def run_list(args: argparse.Namespace) -> int:
    from ..sim.scenario import DEFAULT_SCENARIO, builtin_names, load_scenario

    rows = []
    for n in builtin_names():
        sc = load_scenario(n)
        rows.append({"name": n, "default": n == DEFAULT_SCENARIO, "expected_outcome": sc.expect.outcome,
                     "description": sc.description})
    text = "\n".join(f"{r['name']:18s}{'*' if r['default'] else ' '} {r['expected_outcome']:15s} {r['description']}"
                     for r in rows)
    emit(args, {"scenarios": rows}, text + "\n(* the default of `seatandem run`)")
    return 0


def run_show(args: argparse.Namespace) -> int:
    import yaml

    from ..sim.scenario import builtin_names, builtin_text, load_scenario

    sc = load_scenario(args.name)  # validates files too
    if args.json:
        emit(args, sc.model_dump(mode="json"))
        return 0
    if args.resolved or args.name not in builtin_names():
        print(yaml.safe_dump(sc.model_dump(mode="json"), sort_keys=False), end="")
    else:
        print(builtin_text(args.name), end="")
    return 0
