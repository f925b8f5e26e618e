"""SICK MRS1000 driver against the real MRS1104 recording and sick_scan_xd's decoded output.

Reference: ../shared/data/sick_mrs1104 (SICKAG/sick_scan_xd 3.5.0, test/docker/data,
Apache-2.0): the TCP payloads and the LaserScan / Imu messages sick_scan_xd published for them.
"""

from __future__ import annotations

import math
import socket
import struct
import threading

import numpy as np
import pytest

from seatandem.drivers import sick
from seatandem.drivers.messages import ImuSample, SopasReply
from seatandem.drivers.stream import StreamReader, TcpTransport
from seatandem.errors import ProtocolError
from seatandem.messages import LidarScan


def _scans(payloads):
    return [m for p in payloads for m in sick.decode(p) if isinstance(m, LidarScan)]


def test_all_43_lmdscandata_telegrams_decode(sick_payloads):
    tels = [p for p in sick_payloads if p[8:24] == b"sSN LMDscandata "]
    assert len(tels) == 43  # data README
    scans = _scans(tels)
    assert len(scans) == 43
    for s in scans:
        assert s.ranges_m.shape == (3, 1101) and s.rssi.shape == (3, 1101)
        # README: elevation is the negative of the layer field (1/100 deg): -2.5, 0, +2.5, +5.0 deg
        assert sick.layer_field(s) in (250, -500, 0, -250)
        assert s.elevation == pytest.approx(math.radians(-sick.layer_field(s) / 100.0))
        # layer index as the simulated MRS1000 numbers its layers_deg (-2.5, 0, 2.5, 5.0)
        assert math.degrees(s.elevation) == pytest.approx((-2.5, 0.0, 2.5, 5.0)[s.layer])
        # README: SICK azimuth - 90 deg = ROS azimuth, -137.5 .. +137.5 deg at 0.25 deg
        assert math.degrees(s.angle_min) == pytest.approx(-137.5)
        assert math.degrees(s.angle_increment) == pytest.approx(0.25)
        assert math.degrees(s.azimuths[-1]) == pytest.approx(137.5)
    assert [sick.layer_field(s) for s in scans[:4]] == [250, -500, 0, -250]  # the 4 layers cycle
    assert [s.layer for s in scans[:4]] == [0, 3, 1, 2]


def test_ranges_and_layer_echo_match_sick_scan_xd(sick_payloads, sick_reference):
    """All 36 reference LaserScans: scan k is telegram k // 3, echo k % 3, same frame id, ranges
    within 1 mm (sick_scan_xd writes 0 where we write NaN: no echo), intensities = RSSI."""
    scans = _scans(sick_payloads)
    refs = sick_reference["RefLaserscanMsg"]["/scan"]
    assert len(refs) == 36
    for k, ref in enumerate(refs):
        scan, echo = scans[k // 3], k % 3
        assert sick.ros_frame_id(scan, echo) == ref["frame_id"]
        rr = np.frombuffer(bytes.fromhex(ref["ranges"]), "<f4").astype(float)
        ii = np.frombuffer(bytes.fromhex(ref["intensities"]), "<f4").astype(float)
        ours = scan.ranges_m[echo]
        assert rr.shape == ours.shape
        assert np.array_equal(np.isnan(ours), rr == 0.0)
        hit = ~np.isnan(ours)
        assert np.max(np.abs(ours[hit] - rr[hit]), initial=0.0) <= 1e-3
        assert np.allclose(scan.rssi[echo][hit], ii[hit])
        assert ref["angle_min"] == pytest.approx(scan.angle_min, abs=1e-6)
        assert ref["angle_increment"] == pytest.approx(scan.angle_increment, abs=1e-9)
    # the layer / frame-id mapping seen in the data: raw field sign and digits, elevation = -field
    assert {sick.ros_frame_id(s, 0) for s in scans[:4]} == {
        "cloud_POS_250_DIST1", "cloud_NEG_500_DIST1", "cloud_POS_000_DIST1", "cloud_NEG_250_DIST1"}


def test_imu_telegrams_match_reference_imu(sick_payloads, sick_reference):
    imus = [m for p in sick_payloads for m in sick.decode(p) if isinstance(m, ImuSample)]
    assert len(imus) == 87  # data README
    refs = sick_reference["RefImuMsg"]["/sick_mrs_1xxx/imu"]
    assert len(refs) == 13
    for k, ref in enumerate(refs):  # reference Imu k is IMU telegram 13 + k of the stream
        m = imus[13 + k]
        assert np.allclose(m.linear_acceleration, ref["linear_acceleration"], atol=1e-6)
        assert np.allclose(m.angular_velocity, ref["angular_velocity"], atol=1e-9)
        assert np.allclose(m.orientation_xyzw, ref["orientation"], atol=1e-9)
        assert np.linalg.norm(m.orientation_xyzw) == pytest.approx(1.0, abs=1e-3)


def test_startup_dialogue_decodes(sick_payloads):
    replies = [m for p in sick_payloads for m in sick.decode(p) if isinstance(m, SopasReply)]
    names = {(r.kind, r.name) for r in replies}
    assert ("sRA", "DeviceIdent") in names and ("sAN", "LMCstartmeas") in names and ("sEA", "LMDscandata") in names
    ident = next(r for r in replies if r.name == "DeviceIdent" and r.kind == "sRA")
    assert b"MRS1xxxC" in ident.args  # README: DeviceIdent MRS1xxxC
    # our start-up commands are valid CoLa B frames that decode to the same command names
    for cmd in sick.STARTUP_COMMANDS:
        (m,) = sick.decode(sick.sopas_command(cmd))
        assert f"{m.kind} {m.name}".encode() == cmd.split(b" ")[0] + b" " + cmd.split(b" ")[1]
    assert sick.TCP_PORT == 2112


def test_every_recorded_reply_encodes_as_cola_a(sick_payloads):
    # the capture's sEA/sEN event replies carry a binary state byte (01): CoLa A writes it as a hex
    # token, and every reply decodes back to the same kind and name
    replies = [m for p in sick_payloads for m in sick.decode(p) if isinstance(m, SopasReply)]
    assert any(r.kind in ("sEA", "sEN") for r in replies)
    n_a = 0
    for r in replies:
        try:
            frame = sick.encode(r, cola="A")
        except ProtocolError as exc:  # typed binary arguments (DeviceIdent's strings): CoLa B only
            assert "CoLa B" in str(exc)
            continue
        (back,) = sick.decode(frame)
        assert (back.kind, back.name) == (r.kind, r.name)
        n_a += 1
    assert n_a >= 4
    ev = next(r for r in replies if r.kind == "sEA" and r.name == "LMDscandata")
    assert sick.encode(ev, cola="A") == b"\x02sEA LMDscandata " + f"{ev.args[0]:X}".encode() + b"\x03"
    with pytest.raises(ProtocolError):
        sick.binary_to_cola_a(b"sSN LMDscandata \x00\x01")  # truncated data telegram


def test_cola_b_round_trip_of_real_telegram(sick_payloads):
    tel = next(p for p in sick_payloads if p[8:24] == b"sSN LMDscandata ")
    (scan,) = sick.decode(tel)
    (back,) = sick.decode(sick.encode(scan))
    assert back.layer == scan.layer
    assert np.array_equal(np.isnan(back.ranges_m), np.isnan(scan.ranges_m))
    assert np.allclose(back.ranges_m, scan.ranges_m, equal_nan=True, atol=1e-9)
    assert np.allclose(back.rssi, scan.rssi)
    assert back.angle_min == pytest.approx(scan.angle_min, abs=1e-9)


def test_cola_a_equals_cola_b(sick_payloads):
    """The same telegram re-expressed in CoLa A (hex tokens) decodes to the same scan / IMU."""
    for tel in (next(p for p in sick_payloads if p[8:24] == b"sSN LMDscandata "),
                next(p for p in sick_payloads if b"InertialMeasurementUnit" in p[8:40] and p[8:11] == b"sSN")):
        payload = sick.unframe_cola_b(tel)
        a_frame = sick.frame_cola_a(sick.binary_to_cola_a(payload))
        assert a_frame[:1] == b"\x02" and a_frame[-1:] == b"\x03"
        (ma,) = sick.decode(a_frame)
        (mb,) = sick.decode(tel)
        assert type(ma) is type(mb)
        if isinstance(mb, LidarScan):
            assert np.allclose(ma.ranges_m, mb.ranges_m, equal_nan=True) and ma.layer == mb.layer
        else:
            assert np.allclose(ma.linear_acceleration, mb.linear_acceleration)


def test_imu_round_trip():
    m = ImuSample(1.5, "imu_link", np.array([0.1, -0.2, 9.8]), np.array([0.01, 0.0, -0.02]),
                  np.array([0.0, 0.0, 0.0, 1.0]), 0.0, 123456)
    (b,) = sick.decode(sick.encode(m))
    assert np.allclose(b.linear_acceleration, m.linear_acceleration, atol=1e-6)
    assert np.allclose(b.orientation_xyzw, m.orientation_xyzw) and b.device_time_us == 123456


def test_bad_checksum_and_truncation_rejected(sick_payloads):
    tel = bytearray(next(p for p in sick_payloads if p[8:24] == b"sSN LMDscandata "))
    bad = bytes(tel[:-1]) + bytes([tel[-1] ^ 0x01])
    with pytest.raises(ProtocolError, match="checksum"):
        sick.decode(bad)
    with pytest.raises(ProtocolError):
        sick.decode(bytes(tel[:-10]))
    # a huge length field is rejected without allocating or waiting for it
    huge = sick.STX4 + struct.pack(">I", 0xFFFFFFF0) + b"sSN"
    with pytest.raises(ProtocolError, match="exceeds"):
        sick.decode(huge)
    f = sick.SickFramer()
    assert f.feed(huge) == [] and f.stats.bad_length >= 1 and len(f.buf) < 16


def test_payload_with_impossible_counts_rejected():
    """Channel counts and point counts are checked against hard maxima before use."""
    head = b"sSN LMDscandata " + struct.pack(">HHIBBHHIIHHhIIH", 1, 1, 1, 0, 0, 1, 1, 0, 0, 0, 0, 250, 5000, 0, 0)
    for tail in (struct.pack(">H", 0xFFFF),  # 65535 16-bit channels
                 struct.pack(">H", 1) + b"DIST1" + struct.pack(">ffiHH", 1.0, 0.0, 0, 2500, 0xFFFF)):  # 65535 points
        with pytest.raises(ProtocolError):
            sick.decode(sick.frame_cola_b(head + tail))


def test_framer_resynchronises_with_garbage(sick_payloads):
    rng = np.random.default_rng(7)
    frames = sick_payloads[:60]
    stream = bytearray()
    for fr in frames:
        stream += rng.integers(3, 256, rng.integers(0, 40)).astype(np.uint8).tobytes()  # no 0x02 in garbage
        stream += fr
    f = sick.SickFramer()
    got = []
    for i in range(0, len(stream), 777):  # chunks cut anywhere
        got += f.feed(bytes(stream[i : i + 777]))
    assert got == frames
    assert f.stats.garbage_bytes > 0


def test_tcp_reader_on_loopback(sick_payloads):
    """A TCP server on 127.0.0.1 plays the recording with garbage; the reader gets all 43 scans."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    port = srv.getsockname()[1]

    def serve():
        conn, _ = srv.accept()
        with conn:
            for p in sick_payloads:
                conn.sendall(b"\xff\x00junk" + p)
        srv.close()

    th = threading.Thread(target=serve, daemon=True)
    th.start()
    tr = TcpTransport("127.0.0.1", port, timeout=2.0)
    reader = StreamReader(tr, sick.SickFramer(), sick.decode_frame)
    msgs = list(reader.messages(duration=10.0))
    tr.close()
    th.join(5)
    assert sum(isinstance(m, LidarScan) for m in msgs) == 43
    assert sum(isinstance(m, ImuSample) for m in msgs) == 87
    assert reader.stats.garbage_bytes == 6 * len(sick_payloads)


def test_client_startup_dialogue_against_recorded_device(sick_payloads):
    """A fake MRS1104 on 127.0.0.1 answers each start-up command with the recorded answer of the
    same name, then streams the recorded telegrams; the client gets through and reads 43 scans."""
    answers: dict[tuple[str, str], bytes] = {}
    stream_telegrams = []
    for p in sick_payloads:
        (m,) = sick.decode(p)
        if isinstance(m, SopasReply):
            answers.setdefault((m.kind, m.name), p)
        else:
            stream_telegrams.append(p)
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    port = srv.getsockname()[1]
    seen = []

    def serve():
        conn, _ = srv.accept()
        framer = sick.SickFramer()
        with conn:
            while True:
                data = conn.recv(4096)
                if not data:
                    break
                for fr in framer.feed(data):
                    (cmd,) = sick.decode(fr)
                    seen.append(f"{cmd.kind} {cmd.name}")
                    conn.sendall(answers[({"sMN": "sAN", "sWN": "sWA", "sRN": "sRA", "sEN": "sEA"}[cmd.kind], cmd.name)])
                    if cmd.kind == "sEN" and cmd.name == "InertialMeasurementUnit":
                        for t in stream_telegrams:
                            conn.sendall(t)
                        return
        srv.close()

    th = threading.Thread(target=serve, daemon=True)
    th.start()
    tr = TcpTransport("127.0.0.1", port, timeout=2.0)
    client = sick.SickClient(tr, frame_id="usv/lidar")
    replies = client.start()
    assert [f"{r.kind} {r.name}" for r in replies][-2:] == ["sEA LMDscandata", "sEA InertialMeasurementUnit"]
    msgs = list(client.messages(duration=10.0))
    tr.close()
    th.join(5)
    srv.close()
    assert seen[0] == "sMN SetAccessMode" and "sMN LMCstartmeas" in seen
    scans = [m for m in msgs if isinstance(m, LidarScan)]
    assert len(scans) == 43 and scans[0].frame_id == "usv/lidar"


def test_mixed_channel_widths_and_missing_rssi_decode():
    """DIST channels in both the 16-bit and the 8-bit sections, an ANGL channel, RSSI for one echo."""
    head = b"sSN LMDscandata " + struct.pack(">HHIBBHHIIBBBBhIIH", 1, 1, 1, 0, 0, 1, 1, 0, 0, 0, 0, 0, 0,
                                             -250, 5000, 0, 0)
    n = 4

    def chan(name, itemsize, values, scale=1.0):
        arr = np.asarray(values, dtype=">u2" if itemsize == 2 else np.uint8)
        return name + struct.pack(">ffiHH", scale, 0.0, -475000, 2500, n) + arr.tobytes()

    body = (struct.pack(">H", 2) + chan(b"DIST1", 2, [1000, 0, 2000, 3000]) + chan(b"ANGL1", 2, [1, 2, 3, 4])
            + struct.pack(">H", 2) + chan(b"DIST2", 1, [10, 20, 0, 40], scale=2.0) + chan(b"RSSI1", 1, [5, 6, 7, 8])
            + struct.pack(">HHHHH", 0, 0, 0, 0, 0))
    (s,) = sick.decode(sick.frame_cola_b(head + body))
    assert s.layer == 2 and s.elevation == pytest.approx(math.radians(2.5))
    assert np.allclose(s.ranges_m, [[1.0, np.nan, 2.0, 3.0], [0.02, 0.04, np.nan, 0.08]], equal_nan=True)
    assert np.allclose(s.rssi, [[5, 6, 7, 8], [np.nan] * 4], equal_nan=True)
