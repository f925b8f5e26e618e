"""Helpers shared by the CLI commands: JSON output, option parsing at the edge."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np

from ..errors import ConfigError


def add_json(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON instead of text")


def to_jsonable(obj: Any) -> Any:
    """Numpy scalars/arrays and NaN -> plain JSON (NaN and inf become null)."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def dumps(data: Any) -> str:
    return json.dumps(to_jsonable(data), indent=2, sort_keys=False)


def emit(args: argparse.Namespace, data: dict, text: str | None = None) -> None:
    """Print `data` as JSON with --json, else `text` (or a key: value listing)."""
    if getattr(args, "json", False):
        print(dumps(data))
        return
    if text is None:
        lines = []
        for k, v in to_jsonable(data).items():
            lines.append(f"{k:32s} {v}")
        text = "\n".join(lines)
    print(text)
    sys.stdout.flush()


def parse_speed_dir(text: str | None, option: str) -> tuple[float, float] | None:
    """Parse 'SPEED,DIR_DEG' (m/s, degrees) from an option; None when not given."""
    if text is None:
        return None
    parts = text.split(",")
    if len(parts) != 2:
        raise ConfigError(f"{option} takes SPEED,DIR_DEG (e.g. 0.2,180), got {text!r}")
    try:
        speed, direction = float(parts[0]), float(parts[1])
    except ValueError:
        raise ConfigError(f"{option} takes two numbers SPEED,DIR_DEG, got {text!r}") from None
    if not (math.isfinite(speed) and math.isfinite(direction)) or speed < 0:
        raise ConfigError(f"{option}: speed must be finite and >= 0 and the direction finite, got {text!r}")
    return speed, direction


def parse_latlon(text: str, option: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise ConfigError(f"{option} takes LAT,LON in degrees, got {text!r}")
    try:
        return float(parts[0]), float(parts[1])
    except ValueError:
        raise ConfigError(f"{option} takes two numbers LAT,LON, got {text!r}") from None
