"""`seatandem decode` / `encode` / `replay` on real and generated recordings."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from seatandem.cli import main
from seatandem.drivers import jsonio, micron, nmea, seatrac
from seatandem.drivers.messages import SeatracFixMessage, SeatracPingSend
from seatandem.messages import Heading, SonarBeam

from .conftest import NMEA_DIR, SICK_DIR, need


@pytest.mark.parametrize("cmd", ["decode", "encode", "replay"])
def test_help(cmd, capsys):
    with pytest.raises(SystemExit) as e:
        main([cmd, "--help"])
    assert e.value.code == 0
    assert "PROTOCOL" in capsys.readouterr().out


def test_decode_sick_wireshark_capture(capsys):
    f = need(SICK_DIR / "mrs1xxx_test01_tcp_data.json.gz")
    assert main(["decode", "sick", str(f), "--strict"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 210
    objs = [json.loads(x) for x in lines]
    scans = [o for o in objs if o["type"] == "LidarScan"]
    assert len(scans) == 43 and len(scans[0]["ranges_m"]) == 3 and len(scans[0]["ranges_m"][0]) == 1101
    assert sum(o["type"] == "ImuSample" for o in objs) == 87


def test_sick_decode_encode_decode_round_trip(tmp_path, capsys):
    f = need(SICK_DIR / "mrs1xxx_test01_tcp_data.json.gz")
    main(["decode", "sick", str(f), "-o", str(tmp_path / "a.jsonl")])
    scans = [ln for ln in (tmp_path / "a.jsonl").read_text().splitlines() if '"LidarScan"' in ln][:5]
    (tmp_path / "s.jsonl").write_text("\n".join(scans) + "\n")
    assert main(["encode", "sick", str(tmp_path / "s.jsonl"), "-o", str(tmp_path / "s.bin")]) == 0
    assert main(["decode", "sick", str(tmp_path / "s.bin"), "--strict", "--raw"]) == 0
    back = capsys.readouterr().out.splitlines()
    for a, b in zip(scans, back):
        ma, mb = jsonio.from_json(json.loads(a)), jsonio.from_json(json.loads(b))
        assert np.allclose(ma.ranges_m, mb.ranges_m, equal_nan=True) and ma.layer == mb.layer


def test_nmea_recording_and_encode(tmp_path, capsys):
    f = need(NMEA_DIR / "rst39.log")
    assert main(["decode", "nmea", str(f), "--stats"]) == 0
    cap = capsys.readouterr()
    lines = cap.out.splitlines()
    expected = nmea.decode("\n".join(ln for ln in f.read_text().splitlines() if ln[:1] == "$"))
    assert len(lines) == len(expected) == 148  # 100 PASHR, 40 GGA, 4 RMC, 4 HDT (ZDA is not decoded)
    assert "garbage bytes" in cap.err  # the '#' comment lines are skipped and counted
    (tmp_path / "h.jsonl").write_text("\n".join(ln for ln in lines if '"Attitude"' in ln) + "\n")
    assert main(["encode", "nmea", str(tmp_path / "h.jsonl"), "-o", str(tmp_path / "h.nmea")]) == 0
    out = (tmp_path / "h.nmea").read_bytes()
    assert out.startswith(b"$PASHR,") and out.count(b"\r\n") == 100
    assert len(nmea.decode(out)) == 100


@pytest.mark.parametrize("protocol,frames", [
    ("seatrac", [seatrac.encode(SeatracPingSend(0.0, "usbl", 15, 4))]),
    ("micron", [micron.encode(SonarBeam(0.0, "sonar", 1.0, np.zeros(8), np.arange(8, dtype=np.uint8), 4.0),
                              micron.HeadDataInfo(hd_ctrl=1))]),
])
def test_other_protocols_round_trip_through_cli(protocol, frames, tmp_path, capsys):
    rec = tmp_path / "rec.bin"
    rec.write_bytes(b"".join(frames))
    assert main(["decode", protocol, str(rec), "--strict", "-o", str(tmp_path / "m.jsonl")]) == 0
    assert main(["encode", protocol, str(tmp_path / "m.jsonl"), "-o", str(tmp_path / "again.bin")]) == 0
    # the same messages come back (micron head-data device settings are not part of SonarBeam)
    assert main(["decode", protocol, str(tmp_path / "again.bin"), "--strict", "-o", str(tmp_path / "n.jsonl")]) == 0
    assert (tmp_path / "n.jsonl").read_text() == (tmp_path / "m.jsonl").read_text()
    if protocol == "seatrac":
        assert (tmp_path / "again.bin").read_bytes() == rec.read_bytes()


def test_mavlink_round_trip_through_cli(tmp_path):
    from seatandem.drivers import mavlink
    from seatandem.drivers.messages import MavArm, MavSetMode

    rec = tmp_path / "m.bin"
    rec.write_bytes(mavlink.encode(MavSetMode(0.0, "auv", "ALT_HOLD")) + mavlink.encode(MavArm(0.0, "auv", True)))
    assert main(["decode", "mavlink", str(rec), "--strict", "-o", str(tmp_path / "m.jsonl")]) == 0
    objs = [json.loads(x) for x in (tmp_path / "m.jsonl").read_text().splitlines()]
    assert [o["type"] for o in objs] == ["MavSetMode", "MavArm"] and objs[0]["mode"] == "ALT_HOLD"
    assert main(["encode", "mavlink", str(tmp_path / "m.jsonl"), "-o", str(tmp_path / "b.bin")]) == 0
    assert [type(m).__name__ for m in mavlink.decode((tmp_path / "b.bin").read_bytes())] == ["MavSetMode", "MavArm"]


def test_user_errors_exit_2_one_line_no_output(tmp_path, capsys):
    cases = [["decode", "lorawan", "x"], ["decode", "nmea", str(tmp_path / "missing.log")],
             ["encode", "nmea", str(tmp_path / "bad.jsonl"), "-o", str(tmp_path / "out.bin")],
             ["encode", "nmea", str(tmp_path / "unknown.jsonl")],
             ["encode", "seatrac", str(tmp_path / "wrongtype.jsonl")],
             ["decode", "seatrac", str(tmp_path / "junk.bin"), "--strict"],
             ["replay", "micron", str(tmp_path / "junk.bin"), "--pose", "1,2"]]
    (tmp_path / "bad.jsonl").write_text(json.dumps(jsonio.to_json(Heading(0.0, "g", 1.0))) + "\n{not json\n")
    (tmp_path / "unknown.jsonl").write_text('{"type": "Teleporter"}\n')
    (tmp_path / "wrongtype.jsonl").write_text(json.dumps(jsonio.to_json(Heading(0.0, "g", 1.0))) + "\n")
    (tmp_path / "junk.bin").write_bytes(b"xx" + seatrac.encode(SeatracPingSend(0.0, "u", 1, 4)))
    for argv in cases:
        assert main(argv) == 2, argv
        cap = capsys.readouterr()
        assert cap.out == "" and len(cap.err.strip().splitlines()) == 1 and cap.err.startswith("seatandem: error:"), argv
    assert not (tmp_path / "out.bin").exists()
    assert not list(tmp_path.glob(".out.bin*"))


def test_replay_sonar_through_perception(tmp_path, capsys):
    """A Micron recording of a full turn with one target at 12 m, bearing 30 deg -> one Target."""
    n, rmax = 200, 20.0
    ranges = (np.arange(n) + 0.5) * rmax / n
    rec = bytearray()
    for k in range(100):
        b = -math.pi + k * 2 * math.pi / 100
        hit = abs(math.remainder(b - math.radians(30.0), 2 * math.pi)) < math.radians(2.0)
        bins = np.where(hit & (np.abs(ranges - 12.0) < 0.15), 220, 5).astype(np.uint8)
        rec += micron.encode(SonarBeam(float(k), "sonar", b, ranges, bins, rmax), micron.HeadDataInfo(hd_ctrl=1))
    (tmp_path / "sonar.bin").write_bytes(bytes(rec))
    assert main(["replay", "micron", str(tmp_path / "sonar.bin"), "--pose", "100,50,90"]) == 0
    targets = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert len(targets) == 1 and targets[0]["type"] == "Target"
    # vehicle heading east, target 30 deg to starboard of the bow at 12 m (Eqs 15-18)
    assert targets[0]["north"] == pytest.approx(100 - 12 * math.sin(math.radians(30)), abs=0.3)
    assert targets[0]["east"] == pytest.approx(50 + 12 * math.cos(math.radians(30)), abs=0.3)


def test_replay_lidar_recording_and_messages_mode(capsys):
    f = need(SICK_DIR / "mrs1xxx_test01_tcp_data.json.gz")
    assert main(["replay", "sick", str(f), "--merge-distance", "0.5"]) == 0
    targets = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert targets and all(t["type"] == "Target" for t in targets)
    assert main(["replay", "nmea", str(need(NMEA_DIR / "rst39.log"))]) == 0
    rows = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert len(rows) == 148 and {"t", "msg"} <= set(rows[0])


def test_jsonio_round_trips_every_driver_message():
    from seatandem.drivers import messages as dm

    f = seatrac.AcoFix(1, 2, range_valid=True, range_m=3.0, usbl_rssi_db=(1.0, 2.0))
    samples = [SeatracFixMessage(1.0, "u", 0x39, f), dm.SopasReply(0.0, "l", "sRA", "X", b"\x00\x01"),
               dm.MavRcOverride(0.0, "a", tuple(range(18))), dm.ImuSample(0.0, "i"), dm.WaterjetFeedback(0.0, "w", 1, 690.0)]
    for m in samples:
        back = jsonio.from_json(json.loads(json.dumps(jsonio.to_json(m))))
        assert jsonio.to_json(back) == jsonio.to_json(m)
