"""Messages <-> JSON objects, for `seatandem decode` / `encode` and recordings.

A message becomes ``{"type": "<ClassName>", <field>: <value>, ...}``; numpy arrays become
lists (NaN -> null), ``bytes`` become hex strings, tuples lists. :func:`from_json` reverses it
using the dataclass field types, and raises :class:`InputError` naming what is wrong.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from typing import Any

import numpy as np

from .. import messages as gnc_messages
from ..errors import InputError
from . import messages as drv_messages

_TYPES: dict[str, type] = {}
for _mod in (gnc_messages, drv_messages):
    for _name in dir(_mod):
        _obj = getattr(_mod, _name)
        if isinstance(_obj, type) and dataclasses.is_dataclass(_obj) and _obj.__module__ == _mod.__name__:
            _TYPES[_name] = _obj


def message_types() -> dict[str, type]:
    return dict(_TYPES)


def _plain(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        if v.dtype.kind == "f":
            return [_plain(x) for x in v.tolist()] if v.ndim > 1 else [None if not math.isfinite(x) else x for x in v.tolist()]
        return v.tolist()
    if isinstance(v, (bytes, bytearray)):
        return bytes(v).hex()
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return {f.name: _plain(getattr(v, f.name)) for f in dataclasses.fields(v)}
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def to_json(msg: Any) -> dict:
    """A message dataclass -> a JSON-ready dict with its ``type``."""
    d = {"type": type(msg).__name__}
    d.update(_plain(msg))
    return d


def _hints(cls: type) -> dict[str, Any]:
    mod = __import__(cls.__module__, fromlist=["_"])
    return typing.get_type_hints(cls, vars(mod))


def _coerce(value: Any, hint: Any, where: str) -> Any:
    origin = typing.get_origin(hint)
    text = str(hint)
    if value is None:
        if "float" in text and "NDArray" not in text:
            return math.nan
        if origin is typing.Union or "None" in text:
            return None
        raise InputError(f"{where}: null is not allowed")
    if "NDArray" in text or "ndarray" in text:
        try:
            arr = np.array(value, dtype=float if "uint8" not in text else None)
        except (TypeError, ValueError):
            raise InputError(f"{where}: not a numeric array") from None
        if "uint8" in text:
            if arr.size and (not np.issubdtype(arr.dtype, np.number) or arr.min() < 0 or arr.max() > 255):
                raise InputError(f"{where}: values must be 0..255")
            return arr.astype(np.uint8)
        if arr.dtype == object:
            arr = np.array([[math.nan if x is None else x for x in row] if isinstance(row, list) else
                            (math.nan if row is None else row) for row in value], dtype=float)
        return arr.astype(float)
    if hint is bytes:
        if not isinstance(value, str):
            raise InputError(f"{where}: bytes are given as a hex string")
        try:
            return bytes.fromhex(value)
        except ValueError:
            raise InputError(f"{where}: {value[:20]!r} is not hex") from None
    if hint is bool:
        if not isinstance(value, bool):
            raise InputError(f"{where}: expected true/false")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{where}: expected an integer")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{where}: expected a number")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise InputError(f"{where}: expected a string")
        return value
    if origin is tuple:
        if not isinstance(value, list):
            raise InputError(f"{where}: expected a list")
        args = typing.get_args(hint)
        item = args[0] if args else Any
        return tuple(_coerce(v, item, f"{where}[{i}]") for i, v in enumerate(value))
    if origin is list:
        args = typing.get_args(hint)
        item = args[0] if args else Any
        if not isinstance(value, list):
            raise InputError(f"{where}: expected a list")
        return [_coerce(v, item, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        if not isinstance(value, dict):
            raise InputError(f"{where}: expected an object")
        return _build(hint, value, where)
    return value


def _build(cls: type, obj: dict, where: str) -> Any:
    hints = _hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = [k for k in obj if k not in names and k != "type"]
    if unknown:
        raise InputError(f"{where}: unknown field {unknown[0]!r} for {cls.__name__}")
    kw = {}
    for f in dataclasses.fields(cls):
        if f.name in obj:
            kw[f.name] = _coerce(obj[f.name], hints[f.name], f"{where}.{f.name}")
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise InputError(f"{where}: missing field {f.name!r} for {cls.__name__}")
    return cls(**kw)


def from_json(obj: Any, where: str = "line") -> Any:
    """A dict with ``type`` -> the message dataclass."""
    if not isinstance(obj, dict) or "type" not in obj:
        raise InputError(f"{where}: expected a JSON object with a \"type\" field")
    cls = _TYPES.get(obj["type"]) if isinstance(obj["type"], str) else None
    if cls is None:
        raise InputError(f"{where}: unknown message type {obj['type']!r}")
    return _build(cls, obj, where)
