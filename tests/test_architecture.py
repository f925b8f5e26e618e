"""The house rule (DESIGN.md): GNC code never imports the simulator, the sensors, the vehicle
models, the drivers or a transport. Checked on the source of every GNC module, imports inside
functions included."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "src" / "seatandem"
GNC = ("guidance", "control", "navigation", "perception", "mission")
FORBIDDEN = ("sim", "sensors", "vehicles", "drivers", "stack", "cli", "report", "bench")
FORBIDDEN_LIBS = ("zenoh", "serial", "can", "pymavlink", "mcap", "foxglove")


def _imports(path: Path):
    tree = ast.parse(path.read_text(), str(path))
    pkg = path.relative_to(PKG.parent).with_suffix("").parts[:-1]  # ('seatandem', 'guidance', ...)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(pkg[: len(pkg) - node.level + 1])
                mod = ".".join(base + ([node.module] if node.module else []))
                if node.module is None:  # from .. import x
                    for a in node.names:
                        yield f"{mod}.{a.name}"
                    continue
                yield mod
            else:
                yield node.module or ""


@pytest.mark.parametrize("sub", GNC)
def test_gnc_never_imports_simulator_sensors_drivers_or_transport(sub):
    bad = []
    files = sorted((PKG / sub).rglob("*.py"))
    assert files, sub
    for f in files:
        for mod in _imports(f):
            parts = mod.split(".")
            if parts[0] == "seatandem" and len(parts) > 1 and parts[1] in FORBIDDEN:
                bad.append((f.name, mod))
            if parts[0] in FORBIDDEN_LIBS:
                bad.append((f.name, mod))
    assert not bad, bad
