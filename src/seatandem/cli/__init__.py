"""The `seatandem` command.

Each module in this package (not starting with ``_``) defines ``register(subparsers)`` that
adds one top-level command; they are found automatically, so an area adds its command without
touching this file. Commands import their heavy dependencies lazily, so ``--help`` is fast.

Exit codes: 0 success, 2 a user error (bad option, file, configuration: one line on stderr,
no output written), 1 an internal error (a bug: please report it).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from ..errors import UserError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="seatandem",
        description="GNC stack and simulator for a co-operative AUV + USV pair (Villa et al. 2020).",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"seatandem {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{__name__}.{info.name}")
        register = getattr(mod, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        rc = args.func(args)
    except UserError as exc:
        print(f"seatandem: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("seatandem: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    return int(rc or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
