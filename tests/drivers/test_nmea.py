"""NMEA 0183 driver against gpsd's regression captures and their decoded ``.chk`` JSON.

Reference: ../shared/data/nmea_gpsd (gpsd test/daemon, BSD-2-Clause): each ``.chk`` interleaves
the input sentences with gpsd's JSON reports; a report printed right after a sentence is what
gpsd decoded from it. rst39 (OxTS): its time fields are not trusted (two-digit year, README).
"""

from __future__ import annotations

import calendar
import json
import math

import numpy as np
import pytest

from seatandem.drivers import nmea
from seatandem.drivers.stream import StreamReader, open_serial
from seatandem.errors import ProtocolError
from seatandem.messages import Attitude, GnssFix, Heading

from .conftest import NMEA_DIR, need


def _gps_time(text: str) -> float:
    t = calendar.timegm((int(text[0:4]), int(text[5:7]), int(text[8:10]), int(text[11:13]), int(text[14:16]), 0))
    return t + float(text[17:].rstrip("Z"))


def _compare_with_chk(name: str, check_time: bool) -> dict[str, int]:
    """gpsd reports at the end of a cycle: each TPV / ATT report must match the latest decoded
    fix / RMC / heading of the sentences since the previous report of that class."""
    chk = need(NMEA_DIR / f"{name}.chk").read_text(errors="replace").splitlines()
    counts = {"pos": 0, "alt": 0, "rmc": 0, "hdg": 0}
    fix = gga = rmc = hdg = None
    for line in chk:
        if line[:1] in "$!":
            for m in nmea.decode(line):
                if isinstance(m, GnssFix):
                    fix = m
                    if line[3:6] == "GGA":
                        gga = m
                    else:
                        rmc = m
                elif isinstance(m, Heading):
                    hdg = m
            continue
        if not line.startswith("{"):
            continue
        rep = json.loads(line)
        if rep.get("class") == "TPV":
            if fix is not None and "lat" in rep:
                assert fix.lat_deg == pytest.approx(rep["lat"], abs=1e-8)
                assert fix.lon_deg == pytest.approx(rep["lon"], abs=1e-8)
                counts["pos"] += 1
            if gga is not None and "altMSL" in rep:
                assert gga.alt_m == pytest.approx(rep["altMSL"], abs=1e-3)
                counts["alt"] += 1
            if rmc is not None and "speed" in rep:
                assert rmc.speed_mps == pytest.approx(rep["speed"], abs=1e-3)  # gpsd: m/s
                assert math.degrees(rmc.course) == pytest.approx(rep["track"], abs=1e-3)
                if check_time:
                    assert rmc.stamp == pytest.approx(_gps_time(rep["time"]), abs=1e-3)
                counts["rmc"] += 1
            fix = gga = rmc = None
        elif rep.get("class") == "ATT" and "heading" in rep:
            if hdg is not None:
                assert hdg.valid
                assert math.degrees(hdg.heading) == pytest.approx(rep["heading"], abs=1e-3)
                counts["hdg"] += 1
            hdg = None
    return counts


def test_skytraq_gps_compass_matches_gpsd():
    c = _compare_with_chk("skytraq-PX1172RH_DS.log", check_time=True)
    assert c["pos"] >= 9 and c["rmc"] >= 9 and c["hdg"] >= 9 and c["alt"] >= 5, c


def test_oxts_rst39_matches_gpsd():
    c = _compare_with_chk("rst39.log", check_time=False)
    assert c["pos"] >= 40 and c["alt"] >= 30 and c["rmc"] >= 3 and c["hdg"] >= 4, c


def test_every_sentence_of_the_captures_decodes():
    for name in ("skytraq-PX1172RH_DS.log", "rst39.log"):
        lines = [ln for ln in need(NMEA_DIR / name).read_text(errors="replace").splitlines() if ln[:1] in "$!"]
        msgs = nmea.decode("\n".join(lines))
        assert msgs
        assert [m for ln in lines for m in nmea.decode_sentence(ln)] == msgs


def test_pashr_agrees_with_hdt_at_the_same_time():
    """rst39: PASHR at 20:41:33.000 gives heading 25.50 deg, as the HDT of that epoch (.chk ATT 25.5)."""
    text = need(NMEA_DIR / "rst39.log").read_text()
    pashr = [m for m in nmea.decode("\n".join(ln for ln in text.splitlines() if ln.startswith("$PASHR")))]
    (att,) = [m for m in pashr if m.stamp == pytest.approx(20 * 3600 + 41 * 60 + 33.0, abs=1e-6)]
    assert isinstance(att, Attitude)
    assert math.degrees(att.yaw) == pytest.approx(25.50)
    assert math.degrees(att.roll) == pytest.approx(0.19) and math.degrees(att.pitch) == pytest.approx(-0.74)


def test_checksum_definition_and_rejection():
    # NMEA 0183: XOR of the characters between $ and *; gpsd capture line with *37
    assert nmea.checksum("GPHDT,25.50,T") == 0x37
    with pytest.raises(ProtocolError, match="checksum"):
        nmea.decode("$GPHDT,25.50,T*38")
    with pytest.raises(ProtocolError, match="without checksum"):
        nmea.decode("$GPHDT,25.50,T")
    assert nmea.decode("$GPHDT,25.50,T", require_checksum=False)[0].heading == pytest.approx(math.radians(25.5))
    for bad in ("$GPGGA,1,2*00", "GPHDT,1,T*00", "$GPHDT,abc,T*" + f"{nmea.checksum('GPHDT,abc,T'):02X}",
                "$GPGGA,123519,4807.038,X,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*" +
                f"{nmea.checksum('GPGGA,123519,4807.038,X,01131.000,E,1,08,0.9,545.4,M,46.9,M,,'):02X}"):
        with pytest.raises(ProtocolError):
            nmea.decode(bad)


def test_encode_round_trip():
    fix = GnssFix(1392842493.25, "gnss", 60.1699, 24.9384, 12.5, 4, 14, 0.8)
    (g,) = nmea.decode(nmea.encode(fix))
    assert g.lat_deg == pytest.approx(fix.lat_deg, abs=1e-9) and g.lon_deg == pytest.approx(fix.lon_deg, abs=1e-9)
    assert g.alt_m == pytest.approx(12.5) and g.fix_quality == 4 and g.num_sats == 14
    assert g.stamp == pytest.approx(fix.stamp % 86400.0)
    rmc = GnssFix(1392842493.25, "gnss", -33.5, -70.25, speed_mps=3.2, course=math.radians(271.0))
    (r,) = nmea.decode(nmea.encode(rmc, sentence="RMC"))
    assert r.stamp == pytest.approx(rmc.stamp) and r.speed_mps == pytest.approx(3.2, abs=1e-3)
    assert math.degrees(r.course) == pytest.approx(271.0, abs=1e-3) and r.lat_deg == pytest.approx(-33.5)
    for sentence in ("HDT", "THS"):
        (h,) = nmea.decode(nmea.encode(Heading(0.0, "gnss", math.radians(244.28)), sentence=sentence))
        assert math.degrees(h.heading) == pytest.approx(244.28, abs=1e-6)
    (a,) = nmea.decode(nmea.encode(Attitude(3600.5, "gnss", math.radians(1.5), math.radians(-2.25), math.radians(45.0))))
    assert math.degrees(a.yaw) == pytest.approx(45.0) and math.degrees(a.pitch) == pytest.approx(-2.25)


def test_tolerant_reader_junk_partial_lines_missing_checksum():
    good = [nmea.encode(Heading(0.0, "gnss", math.radians(h))) for h in (10.0, 20.0, 30.0)]
    stream = (b"\x00\xffjunk" + good[0] + b"$GPHDT,99.00,T" + b"\r\n"  # missing checksum: decoded, counted
              + b"$GPGGA,12345" + good[1]  # a partial line cut by the next sentence
              + b"$GPHDT,40.00,T*00\r\n"  # bad checksum: dropped, counted
              + b"garbage \r\n" + good[2])
    r = nmea.NmeaReader()
    out = []
    for i in range(0, len(stream), 5):
        out += r.feed(stream[i : i + 5])
    assert [round(math.degrees(m.heading), 2) for m in out] == [10.0, 99.0, 20.0, 30.0]
    assert r.stats.missing_checksum == 1 and r.stats.bad_checksum == 1
    assert r.stats.garbage_bytes > 0 and r.stats.bad_length >= 1


def test_serial_reader_on_pyserial_loopback():
    port = open_serial("loop://", timeout=0.05)
    lines = [nmea.encode(Heading(0.0, "gnss", math.radians(h)), sentence="THS") for h in np.arange(0, 360, 7.5)]
    port.write(b"\xfe\xfe" + b"#$%".join(lines))
    reader = nmea.NmeaReader(port)
    got = []
    for _ in range(20):
        got += reader.poll()
    port.close()
    assert len(got) == len(lines)
    assert all(isinstance(m, Heading) for m in got)


def test_stream_reader_generic_with_file(tmp_path):
    p = tmp_path / "rec.nmea"
    p.write_bytes(b"xx" + nmea.encode(Heading(0.0, "g", 1.0)) * 3)
    with open(p, "rb") as f:
        r = StreamReader(f, nmea.NmeaFramer(), nmea.decode_sentence, stop_on_empty=True)
        assert len(list(r.messages())) == 3
