"""Estimated models as YAML a scenario can load as the boat's model.

USV hull file (`write_usv_params_yaml`, read back by `load_usv_params`): a flat mapping whose keys
are `vehicles.usv.UsvParams` field names in Fossen's sign (every hydrodynamic derivative <= 0):

    m, m_pt, m_hull, l_usv, l_pivot, l_pt, kappa, c_g, i_cor, x_g      (Table 3, as given)
    X_u, X_udot, X_uu, N_r, N_rdot, N_rr                               (estimated)

Mapping to the paper's Table 4 names and signs (the JSON of `seatandem estimate` uses those):
X_u -> X_u, X_udot -> X_udot, N_rdot -> N_rdot unchanged; X_uu -> X_|u|u, N_r -> N_r,
N_rr -> N_|r|r with the sign flipped (Table 4 prints those three as positive magnitudes).
The waterjet and windage sub-models are not in the file: they are the paper's (`WaterjetParams`).

Waterjet file (`write_waterjet_params_yaml`, `load_waterjet_params`): `WaterjetParams` field names
rpm_num (b2, b1, b0), rpm_den (a1, a0) (Eq 10), nozzle_tau_s, nozzle_delay_s (Eq 12).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import yaml

from ..errors import ConfigError
from ..vehicles.usv import UsvParams
from ..vehicles.waterjet import WaterjetParams

USV_SCALAR_FIELDS = ("m", "m_pt", "m_hull", "l_usv", "l_pivot", "l_pt", "kappa", "c_g", "i_cor", "x_g",
                     "X_u", "X_udot", "X_uu", "N_r", "N_rdot", "N_rr")
WATERJET_FIELDS = ("rpm_num", "rpm_den", "nozzle_tau_s", "nozzle_delay_s")


def usv_params_yaml(params: UsvParams, header: str = "") -> str:
    lines = ["# seatandem USV hull model (UsvParams field names, Fossen's sign: derivatives <= 0).",
             "# Paper Table 4 names/signs: X_uu = -X_|u|u, N_r = -N_r(paper), N_rr = -N_|r|r; X_u, X_udot, N_rdot as printed.",
             "# Load with seatandem.estimation.load_usv_params(path)."]
    lines += [f"# {h}" for h in header.splitlines() if h.strip()]
    body = {k: float(getattr(params, k)) for k in USV_SCALAR_FIELDS}
    return "\n".join(lines) + "\n" + yaml.safe_dump(body, sort_keys=False)


def write_usv_params_yaml(params: UsvParams, path: str | os.PathLike, header: str = "") -> None:
    from ..io.atomic import atomic_file

    with atomic_file(path) as f:
        f.write(usv_params_yaml(params, header))


def _load_mapping(path: str | os.PathLike) -> dict:
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: no such file")
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{p}: not valid YAML ({exc})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: expected a mapping of parameter names to numbers")
    return data


def load_usv_params(path: str | os.PathLike) -> UsvParams:
    """Read a USV hull YAML (module docstring): unknown keys, non-numbers and unphysical signs are
    ConfigErrors naming the key; missing keys keep the paper's value."""
    data = _load_mapping(path)
    vals = {}
    for k, v in data.items():
        if k not in USV_SCALAR_FIELDS:
            raise ConfigError(f"{path}: unknown key {k!r} (allowed: {', '.join(USV_SCALAR_FIELDS)})")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            raise ConfigError(f"{path}: {k} must be a finite number, got {v!r}")
        vals[k] = float(v)
    return UsvParams(**vals)


def write_waterjet_params_yaml(values: dict, path: str | os.PathLike, header: str = "") -> None:
    from ..io.atomic import atomic_file

    lines = ["# seatandem waterjet model (WaterjetParams field names; Eq 10 rpm_num/rpm_den, Eq 12 nozzle).",
             "# Load with seatandem.estimation.load_waterjet_params(path)."]
    lines += [f"# {h}" for h in header.splitlines() if h.strip()]
    body = {k: (list(map(float, v)) if isinstance(v, (list, tuple)) else float(v)) for k, v in values.items()}
    with atomic_file(path) as f:
        f.write("\n".join(lines) + "\n" + yaml.safe_dump(body, sort_keys=False, default_flow_style=None))


def load_waterjet_params(path: str | os.PathLike) -> WaterjetParams:
    """Read a waterjet YAML (rpm_num, rpm_den, nozzle_tau_s, nozzle_delay_s), validating keys."""
    data = _load_mapping(path)
    vals = {}
    for k, v in data.items():
        if k not in WATERJET_FIELDS:
            raise ConfigError(f"{path}: unknown key {k!r} (allowed: {', '.join(WATERJET_FIELDS)})")
        want = {"rpm_num": 3, "rpm_den": 2}.get(k)
        if want:
            if not (isinstance(v, list) and len(v) == want and all(isinstance(x, (int, float)) for x in v)):
                raise ConfigError(f"{path}: {k} must be a list of {want} numbers, got {v!r}")
            vals[k] = tuple(float(x) for x in v)
        else:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ConfigError(f"{path}: {k} must be a number, got {v!r}")
            vals[k] = float(v)
    return WaterjetParams(**vals)
