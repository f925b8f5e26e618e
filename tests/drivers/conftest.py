"""Shared fixtures for the driver tests: the real recordings in ../shared/data (third party,
see its README for sources and licences). Tests that need them skip cleanly when absent."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import pytest

DATA = Path(__file__).parents[2].parent / "shared" / "data"
SICK_DIR = DATA / "sick_mrs1104"
NMEA_DIR = DATA / "nmea_gpsd"


def need(path: Path) -> Path:
    if not path.exists():
        pytest.skip(f"recording {path} not available")
    return path


@pytest.fixture(scope="session")
def sick_payloads() -> list[bytes]:
    """The 210 TCP payloads (CoLa B telegrams) of the real MRS1104 recording, in order."""
    f = need(SICK_DIR / "mrs1xxx_test01_tcp_data.json.gz")
    entries = json.loads(gzip.decompress(f.read_bytes()))
    return [bytes.fromhex(e["_source"]["layers"]["tcp"]["tcp.payload"].replace(":", "")) for e in entries]


@pytest.fixture(scope="session")
def sick_reference() -> dict:
    """sick_scan_xd's decoded output for that recording (RefLaserscanMsg, RefImuMsg, ...)."""
    f = need(SICK_DIR / "mrs1xxx_test01_ref_messages.json.gz")
    return json.loads(gzip.decompress(f.read_bytes()))
