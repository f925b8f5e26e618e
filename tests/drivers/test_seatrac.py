"""SeaTrac X150/X110 serial protocol (SeaTrac X100 Serial Command Interface Reference, UM-140-D00221)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.drivers import seatrac as st
from seatandem.drivers.messages import (AcoFix, SeatracDatReceive, SeatracDatSend, SeatracFixMessage, SeatracPingError,
                                        SeatracPingSend, SeatracSendStatus, SeatracStatus, SeatracStatusRequest)
from seatandem.drivers.stream import StreamReader, open_serial
from seatandem.errors import ProtocolError
from seatandem.messages import Attitude, Depth, UsblFix

D = math.pi / 1800.0  # one deci-degree


def test_manual_framing_example():
    """Manual section 5: the command CID 0x15 is sent as '#15C1CF' (CRC-16 0xCFC1, low byte first)."""
    assert st.frame(b"\x15") == b"#15C1CF\r\n"
    assert st.crc16(b"\x15") == 0xCFC1
    assert st.crc16(b"123456789") == 0xBB3D  # CRC-16/ARC check value (the catalogue's "check")
    assert st.unframe(b"#15C1CF\r\n") == ("#", b"\x15")


def _fix(flags: str, **kw) -> AcoFix:
    f = AcoFix(dest_id=1, src_id=15, msg_type=st.MSG_RESPU, yaw=123.4 * math.pi / 180, pitch=-2.5 * math.pi / 180,
               roll=1.2 * math.pi / 180, depth_local_m=1.3, vos_mps=1497.6, rssi_db=-62.3)
    if "r" in flags:
        f.range_valid, f.range_count, f.range_time_s, f.range_m = True, 4321, 0.0123456, 18.4
    if "u" in flags:
        f.usbl_valid, f.usbl_rssi_db = True, (-60.1, -61.2, -59.9, -62.0)
        f.azimuth_device, f.elevation_device, f.fit_error = 250.3 * math.pi / 180, -35.1 * math.pi / 180, 0.42
    if "p" in flags:
        f.position_valid, f.east_m, f.north_m, f.depth_m = True, -12.3, 4.5, 11.9
    if "e" in flags:
        f.position_enhanced = True
    for k, v in kw.items():
        setattr(f, k, v)
    return f


def _same_fix(a: AcoFix, b: AcoFix) -> None:
    for name in AcoFix.__slots__:
        va, vb = getattr(a, name), getattr(b, name)
        if isinstance(va, float) and math.isnan(va):
            assert math.isnan(vb), name
        elif isinstance(va, tuple):
            assert np.allclose(va, vb), name
        else:
            assert va == pytest.approx(vb, abs=1e-9), name


@pytest.mark.parametrize("flags", ["", "r", "u", "p", "ru", "rup", "rupe", "up"])
@pytest.mark.parametrize("cid", [st.CID_PING_REQ, st.CID_PING_RESP, st.CID_XCVR_FIX])
def test_acofix_messages_round_trip(cid, flags):
    msg = SeatracFixMessage(0.0, "usbl", cid, _fix(flags))
    line = st.encode(msg)
    assert line.startswith(b"$") and line.endswith(b"\r\n")
    (back,) = st.decode(line)
    assert isinstance(back, SeatracFixMessage) and back.cid == cid
    _same_fix(msg.fix, back.fix)
    assert st.encode(back) == line


def test_acofix_usbl_with_three_channels_and_flt_error():
    f = _fix("rup", usbl_rssi_db=(-1.0, -2.0, -3.0), position_flt_error=True)
    (back,) = st.decode(st.encode(SeatracFixMessage(0.0, "u", st.CID_XCVR_FIX, f)))
    assert back.fix.usbl_rssi_db == (-1.0, -2.0, -3.0) and back.fix.position_flt_error


def test_other_message_types_round_trip():
    msgs = [SeatracPingSend(0.0, "usbl", 15, st.MSG_REQU),
            SeatracSendStatus(0.0, "usbl", st.CID_PING_SEND, st.CST_OK, 15),
            SeatracSendStatus(0.0, "usbl", st.CID_DAT_SEND, st.CST_XCVR_BUSY, 3),
            SeatracPingError(0.0, "usbl", st.CST_XCVR_RESP_TIMEOUT, 15),
            SeatracStatusRequest(0.0, "usbl", st.STATUS_ENVIRONMENT | st.STATUS_ATTITUDE),
            SeatracDatSend(0.0, "usbl", 2, b"/target 12.5 -3.25", st.MSG_OWAY),
            SeatracDatSend(0.0, "usbl", 2, b"", st.MSG_REQU),
            SeatracDatReceive(0.0, "usbl", _fix("ru"), True, bytes(range(31))),
            SeatracDatReceive(0.0, "usbl", _fix(""), False, b"")]
    for flags in (0, 1, 2, 3, 0x3F):
        extra = bytes(range(sum(s for bit, s in st._STATUS_EXTRA_SIZES if flags & bit)))
        msgs.append(SeatracStatus(0.0, "usbl", flags, 12345.678, 12.05, 8.4, 1.234, 2.3, 1480.2,
                                  10 * D, -20 * D, 30 * D, extra))
    for m in msgs:
        line = st.encode(m)
        (back,) = st.decode(line)
        assert type(back) is type(m)
        assert st.encode(back) == line, m
    # the status blocks appear by their output-selection bits only
    (s,) = st.decode(st.encode(SeatracStatus(0.0, "u", st.STATUS_ATTITUDE, 1.0, yaw=0.5, pitch=0.1, roll=-0.1)))
    assert math.isnan(s.depth_m) and s.yaw == pytest.approx(0.5, abs=D)
    assert st.decode(st.encode(SeatracStatusRequest(0.0, "u", 0x21)))[0].output_flags == 0x21


def test_acofix_to_usbl_fix_worked_example():
    """Local beacon heading east (yaw 90 deg); remote 10 m east and 5 m deeper -> 10 m ahead, 5 m down."""
    f = AcoFix(dest_id=1, src_id=7, yaw=math.pi / 2, depth_local_m=2.0, position_valid=True,
               north_m=0.0, east_m=10.0, depth_m=7.0, range_valid=True, range_m=math.hypot(10, 5),
               usbl_valid=True, azimuth_device=0.0, elevation_device=-math.atan2(5, 10))
    u = st.acofix_to_usbl_fix(f, 3.0, "usv/usbl")
    assert isinstance(u, UsblFix) and u.beacon_id == 7
    assert np.allclose(u.position_xyz, [10.0, 0.0, 5.0], atol=1e-12)
    # elevation positive DOWN in UsblFix (device positive up, module docstring): consistent geometry
    assert u.elevation == pytest.approx(math.atan2(5, 10))
    xyz = u.range_m * np.array([math.cos(u.elevation) * math.cos(u.azimuth),
                                math.cos(u.elevation) * math.sin(u.azimuth), math.sin(u.elevation)])
    assert np.allclose(xyz, u.position_xyz, atol=1e-9)
    # azimuth 0..360 on the wire -> [-pi, pi) clockwise from the head's forward mark
    f.azimuth_device = math.radians(270.0)
    assert st.acofix_to_usbl_fix(f, 0.0).azimuth == pytest.approx(-math.pi / 2)


def test_to_gnc_messages():
    fix = SeatracFixMessage(4.0, "usbl", st.CID_PING_RESP, _fix("rup"))
    (u,) = st.to_gnc(fix)
    assert isinstance(u, UsblFix) and u.range_valid and u.range_m == pytest.approx(18.4)
    out = st.to_gnc(SeatracStatus(1.0, "usbl", 3, 0.0, depth_m=4.2, yaw=0.1, pitch=0.0, roll=0.0))
    assert {type(m) for m in out} == {Attitude, Depth}


def test_bad_crc_and_malformed_rejected():
    line = bytearray(st.encode(SeatracPingSend(0.0, "u", 15, st.MSG_REQU)))
    line[3] = ord("1") if line[3] != ord("1") else ord("2")
    with pytest.raises(ProtocolError, match="CRC"):
        st.decode(bytes(line))
    for bad in (b"#", b"#15C1C", b"#15C1CG\r\n", b"%15C1CF", b"#40" + b"00" * 300, b"#15 C1CF"):
        with pytest.raises(ProtocolError):
            st.decode(bad)
    # a DAT length field larger than the 31-byte limit is rejected before use
    with pytest.raises(ProtocolError, match="DAT length"):
        st.decode(st.frame(bytes([st.CID_DAT_SEND, 2, 0, 200]) + bytes(200), "#"))
    # trailing bytes after a complete record are an error
    with pytest.raises(ProtocolError, match="trailing"):
        st.decode(st.frame(bytes([st.CID_PING_ERROR, 0x34, 15, 0]), "$"))


def test_stream_resynchronises_and_serial_loopback():
    lines = [st.encode(SeatracFixMessage(0.0, "u", st.CID_XCVR_FIX, _fix("rup"))),
             st.encode(SeatracPingError(0.0, "u", st.CST_XCVR_RESP_TIMEOUT, 15)),
             st.encode(SeatracDatReceive(0.0, "u", _fix("u"), False, b"/target"))]
    rng = np.random.default_rng(3)
    stream = b""
    for ln in lines * 5:
        junk = bytes(rng.choice(np.frombuffer(b"ABCDEF0123456789xyz \x00\xff", np.uint8), rng.integers(0, 30)))
        stream += junk + ln
    stream += b"#4003" + lines[0]  # a line cut short by the next sync character
    port = open_serial("loop://", timeout=0.05)
    port.write(stream)
    reader = StreamReader(port, st.SeatracFramer(), st.decode_line)
    got = []
    for _ in range(30):
        got += reader.poll()
    port.close()
    assert [type(m).__name__ for m in got] == [type(m).__name__ for m in st.decode(b"".join(lines * 5 + [lines[0]]))]
    assert reader.stats.garbage_bytes > 0 and reader.stats.bad_length >= 1


class _FakeBeacon:
    """Answers like an X150: PING_SEND -> status + PING_RESP (or PING_ERROR for beacon 9);
    DAT_SEND -> status, and keeps the datagram."""

    def __init__(self, fix: AcoFix) -> None:
        self.fix = fix
        self.out = bytearray()
        self.framer = st.SeatracFramer()
        self.datagrams: list[bytes] = []

    def write(self, data: bytes) -> int:
        for line in self.framer.feed(data):
            (cmd,) = st.decode_line(line)
            if isinstance(cmd, SeatracPingSend):
                self.out += b"junk" + st.encode(SeatracSendStatus(0.0, "u", st.CID_PING_SEND, st.CST_OK, cmd.dest_id))
                if cmd.dest_id == 9:
                    self.out += st.encode(SeatracPingError(0.0, "u", st.CST_XCVR_RESP_TIMEOUT, 9))
                else:
                    self.out += st.encode(SeatracFixMessage(0.0, "u", st.CID_PING_RESP, self.fix))
            elif isinstance(cmd, SeatracDatSend):
                self.datagrams.append(cmd.data)
                self.out += st.encode(SeatracSendStatus(0.0, "u", st.CID_DAT_SEND, st.CST_OK, cmd.dest_id))
        return len(data)

    def read(self, n: int) -> bytes:
        chunk = bytes(self.out[:7])  # trickle: answers arrive in pieces
        del self.out[:7]
        return chunk


def test_link_ping_and_target_datagram():
    from seatandem.messages import Target

    beacon = _FakeBeacon(_fix("rup"))
    link = st.SeatracLink(beacon, frame_id="usv/usbl")
    fix = link.ping(15)
    assert isinstance(fix, UsblFix) and fix.range_m == pytest.approx(18.4) and fix.frame_id == "usv/usbl"
    assert link.ping(9) is None
    target = Target(1234.5, "ned", 101.25, -37.5, lat_deg=60.1234567, lon_deg=24.7654321, target_id=3)
    link.send_target(target, 2)
    (data,) = beacon.datagrams
    assert len(data) <= st.MAX_DAT
    back = st.unpack_target(data)
    assert (back.north, back.east, back.target_id, back.stamp) == (101.25, -37.5, 3, 1234.5)
    assert back.lat_deg == pytest.approx(60.1234567, abs=1e-7) and back.lon_deg == pytest.approx(24.7654321, abs=1e-7)
    assert math.isnan(st.unpack_target(st.pack_target(Target(0.0, "ned", 1.0, 2.0))).lat_deg)
    with pytest.raises(ProtocolError):
        st.unpack_target(b"T\x02" + bytes(26))
