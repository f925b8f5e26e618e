"""Driver benchmarks: SICK LMDscandata decoding and NMEA line throughput.

Inputs are real device data when ``../shared/data`` is present (the MRS1104 recording, the
gpsd SkyTraq GPS-compass capture), else equivalent telegrams/sentences built by the encoders.
"""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np

from . import benchmark, median_time_us

_DATA = Path(__file__).resolve().parents[3].parent / "shared" / "data"


def _sick_telegram() -> bytes:
    f = _DATA / "sick_mrs1104" / "mrs1xxx_test01_tcp_data.json.gz"
    if f.exists():
        for e in json.loads(gzip.decompress(f.read_bytes())):
            p = bytes.fromhex(e["_source"]["layers"]["tcp"].get("tcp.payload", "").replace(":", ""))
            if p[8:24] == b"sSN LMDscandata ":
                return p
    from ..drivers import sick
    from ..messages import LidarScan

    rng = np.random.default_rng(0)
    r = rng.uniform(0.2, 60.0, (3, 1101))
    scan = LidarScan(0.0, "lidar", 0, math.radians(-2.5), math.radians(-137.5), math.radians(0.25), r,
                     np.full((3, 1101), 200.0))
    return sick.encode(scan)


def _nmea_text() -> str:
    f = _DATA / "nmea_gpsd" / "skytraq-PX1172RH_DS.log"
    if f.exists():
        lines = [ln for ln in f.read_text(errors="replace").splitlines() if ln[:1] in "$!"]
    else:
        lines = ["$GNGGA,003832.000,4404.1271062,N,12118.8438377,W,5,14,0.8,1127.630,M,-20.300,M,1.000,0000*6A",
                 "$GNRMC,003832.000,A,4404.1271062,N,12118.8438377,W,000.0,171.0,290322,,,F,V*10",
                 "$GNHDT,244.28,T*13", "$GNTHS,244.28,A*11"]
    return "\r\n".join(lines * max(1, 2000 // len(lines))) + "\r\n"


@benchmark("sick_decode_us", "us/telegram", 200.0, "lower",
           "decode one real MRS1104 LMDscandata CoLa B telegram (3 echoes x 1101 points) into a LidarScan")
def sick_decode_us(quick: bool) -> float:
    from ..drivers import sick

    tel = _sick_telegram()
    return median_time_us(lambda: sick.decode(tel), number=200 if quick else 2000, repeat=3 if quick else 7)


@benchmark("nmea_lines_per_s", "lines/s", 200000.0, "higher",
           "NMEA lines decoded per second (strict decode with checksums) over a real GPS-compass capture")
def nmea_lines_per_s(quick: bool) -> float:
    from ..drivers import nmea

    text = _nmea_text()
    n_lines = text.count("\n")
    t_us = median_time_us(lambda: nmea.decode(text), number=3 if quick else 20, repeat=3 if quick else 7)
    return n_lines / (t_us * 1e-6)
