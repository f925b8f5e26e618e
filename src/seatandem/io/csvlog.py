"""CSV logs of the USV: the joystick input series and the `seatandem simulate usv` log.

Joystick input (`seatandem simulate usv --joystick FILE.csv`): a header row, then one row per
command with columns ``t, joy_u, joy_r`` (extra columns are ignored): t [s] strictly
increasing, joy_u in [0, 1000], joy_r in [-1000, 1000] (device units of the three-axis
joystick, paper Section 4.2 and Table 2). Each command holds until the next row.

USV log (written by `seatandem simulate usv`, read by `seatandem estimate`): columns
``t, joy_u, joy_r, n_rpm, p_nozzle, u, v, r, north, east, yaw`` with t [s], the joystick in
device units, n_rpm the port engine speed [rpm] (Eq 10 output), p_nozzle the port nozzle
position (-10000..10000, Eq 12 output: negative for a starboard command), u, v [m/s] and
r [rad/s] the velocities relative to the water (body frame FRD), north, east [m] in the
local NED frame, yaw [rad] true heading wrapped to [-pi, pi). Extra columns are allowed.

Every error names the file, the line (1 = the header) and the column.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

JOYSTICK_COLUMNS = ("t", "joy_u", "joy_r")
USV_LOG_COLUMNS = ("t", "joy_u", "joy_r", "n_rpm", "p_nozzle", "u", "v", "r", "north", "east", "yaw")
JOY_U_RANGE = (0.0, 1000.0)
JOY_R_RANGE = (-1000.0, 1000.0)


@dataclass(frozen=True)
class Table:
    """Named float columns read from a CSV file."""

    path: str
    columns: dict[str, NDArray[np.float64]]

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.columns[name]

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0


def read_table(path: str | os.PathLike, required: tuple[str, ...], *, strict_time: bool = True) -> Table:
    """Read a CSV with a header; every required column must be present and every value a finite number.

    With ``strict_time``, column ``t`` must be strictly increasing.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    try:
        with open(p, newline="") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read as CSV text ({exc})") from None
    if not rows:
        raise InputError(f"{p}: empty file (expected a header with columns {', '.join(required)})")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(f"{p}: line 1: missing column(s) {', '.join(missing)} (header has {', '.join(header)})")
    if len(rows) < 2:
        raise InputError(f"{p}: no data rows after the header")
    idx = {c: header.index(c) for c in header}
    cols: dict[str, list[float]] = {c: [] for c in header}
    for lineno, row in enumerate(rows[1:], start=2):
        if not row or all(not x.strip() for x in row):
            continue
        if len(row) < len(header):
            raise InputError(f"{p}: line {lineno}: {len(row)} values for {len(header)} columns")
        for c in header:
            text = row[idx[c]].strip()
            try:
                v = float(text)
            except ValueError:
                if c in required:
                    raise InputError(f"{p}: line {lineno}, column {c}: not a number: {text!r}") from None
                v = math.nan
            if c in required and not math.isfinite(v):
                raise InputError(f"{p}: line {lineno}, column {c}: {text!r} is not a finite number")
            cols[c].append(v)
    arrays = {c: np.asarray(v, dtype=float) for c, v in cols.items()}
    if strict_time and "t" in arrays:
        t = arrays["t"]
        bad = np.nonzero(np.diff(t) <= 0)[0]
        if bad.size:
            k = int(bad[0])
            raise InputError(f"{p}: line {k + 3}, column t: time {t[k + 1]} does not increase "
                             f"(previous row has {t[k]})")
    return Table(str(p), arrays)


def _check_range(table: Table, col: str, lo: float, hi: float) -> None:
    v = table[col]
    bad = np.nonzero((v < lo) | (v > hi))[0]
    if bad.size:
        k = int(bad[0])
        raise InputError(f"{table.path}: line {k + 2}, column {col}: {v[k]} outside the joystick range [{lo:g}, {hi:g}]")


def read_joystick_csv(path: str | os.PathLike) -> Table:
    """Read and validate a joystick series (columns t, joy_u, joy_r)."""
    table = read_table(path, JOYSTICK_COLUMNS)
    _check_range(table, "joy_u", *JOY_U_RANGE)
    _check_range(table, "joy_r", *JOY_R_RANGE)
    return table


def read_usv_log(path: str | os.PathLike) -> Table:
    """Read and validate a USV log in the `seatandem simulate usv` format."""
    table = read_table(path, USV_LOG_COLUMNS)
    _check_range(table, "joy_u", *JOY_U_RANGE)
    _check_range(table, "joy_r", *JOY_R_RANGE)
    return table


def write_table(f, columns: dict[str, NDArray], fmt: str = "%.6f") -> None:
    """Write named columns (equal lengths) as CSV with a header to an open text file."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    f.write(",".join(names) + "\n")
    np.savetxt(f, data, delimiter=",", fmt=fmt)
