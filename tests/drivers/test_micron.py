"""Tritech Micron SeaNet protocol, session driver and fake head (SeaNet Low Level Protocol)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.drivers import micron as mc
from seatandem.drivers.messages import MicronAlive, MicronCommand, MicronParams, MicronVersion
from seatandem.errors import ProtocolError, TransportError
from seatandem.messages import SonarBeam

# Byte strings as published in public Micron drivers (host -> head, node 2): mtSendVersion,
# mtReBoot, mtSendData with a host time, and a full 82-byte V3B mtHeadCommand.
SEND_VERSION = bytes([0x40, 0x30, 0x30, 0x30, 0x38, 0x08, 0x00, 0xFF, 0x02, 0x03, 0x17, 0x80, 0x02, 0x0A])
REBOOT = bytes([0x40, 0x30, 0x30, 0x30, 0x38, 0x08, 0x00, 0xFF, 0x02, 0x03, 0x10, 0x80, 0x02, 0x0A])
SEND_DATA = bytes([0x40, 0x30, 0x30, 0x30, 0x43, 0x0C, 0x00, 0xFF, 0x02, 0x07, 0x19, 0x80, 0x02,
                   0xCA, 0x64, 0xB0, 0x03, 0x0A])
HEAD_COMMAND = bytes([
    0x40, 0x30, 0x30, 0x34, 0x43, 0x4C, 0x00, 0xFF, 0x02, 0x47, 0x13, 0x80, 0x02, 0x1D, 0x83, 0x23, 0x02,
    0x99, 0x99, 0x99, 0x02, 0x66, 0x66, 0x66, 0x05, 0xA3, 0x70, 0x3D, 0x06, 0x70, 0x3D, 0x0A, 0x09, 0x28,
    0x00, 0x3C, 0x00, 0x01, 0x00, 0xFF, 0x18, 0x51, 0x08, 0x54, 0x54, 0x5A, 0x00, 0x7D, 0x00, 0x19, 0x10,
    0x8D, 0x00, 0x5A, 0x00, 0xE8, 0x03, 0x97, 0x03, 0x40, 0x06, 0x01, 0x00, 0x00, 0x00, 0x50, 0x51, 0x09,
    0x08, 0x54, 0x54, 0x00, 0x00, 0x5A, 0x00, 0x7D, 0x00, 0x00, 0x00, 0x00, 0x00, 0x0A])
G16 = 2 * math.pi / 6400  # one 1/16 gradian


def test_published_packets_decode():
    assert mc.decode(SEND_VERSION) == [MicronCommand(0.0, "sonar", mc.MT_SEND_VERSION, 2, 0)]
    assert mc.decode(REBOOT)[0].mtype == mc.MT_REBOOT
    (sd,) = mc.decode(SEND_DATA)
    assert sd.mtype == mc.MT_SEND_DATA and sd.time_ms == 0x03B064CA
    (p,) = mc.decode(HEAD_COMMAND)
    assert isinstance(p, MicronParams)
    assert p.range_m == pytest.approx(6.0)  # RangeScale 0x003C dm
    assert p.left_limit == pytest.approx(1 * G16) and p.right_limit == pytest.approx(0x18FF * G16)
    assert (p.ad_span, p.ad_low, p.n_bins) == (0x51, 0x08, 90)
    assert p.gain == pytest.approx(0x54 / 210) and p.step == pytest.approx(16 * G16)
    assert p.ad_interval_s == pytest.approx(0x8D * 640e-9) and p.hd_ctrl == 0x2383
    assert p.mo_time_s == pytest.approx(250e-6)
    # our encoder writes the same framing for the same parameters
    assert mc.encode(MicronCommand(0.0, "sonar", mc.MT_SEND_VERSION)) == SEND_VERSION
    ours = mc.encode(p)
    assert ours[:13] == HEAD_COMMAND[:13] and len(ours) == 82
    assert mc.decode(ours)[0] == p


@pytest.mark.parametrize("adc8", [True, False])
def test_head_data_round_trip(adc8):
    rng = np.random.default_rng(1)
    n = 200
    bins = rng.integers(0, 256, n).astype(np.uint8)
    if not adc8:
        bins = (bins // 17 * 17).astype(np.uint8)  # 4-bit bins carry 16 levels
    beam = SonarBeam(0.0, "sonar", math.radians(45.0), (np.arange(n) + 0.5) * 20.0 / n, bins, 20.0)
    info = mc.HeadDataInfo(hd_ctrl=0x2383 if adc8 else 0x2382)
    pkt = mc.encode(beam, info)
    assert len(pkt) == 44 + (n if adc8 else n // 2) + 1
    (back,) = mc.decode(pkt)
    assert back.bearing == pytest.approx(math.radians(45.0), abs=G16 / 2)
    assert np.array_equal(back.intensities, bins)
    assert np.allclose(back.ranges_m, beam.ranges_m) and back.range_max_m == 20.0
    assert mc.encode(back, info) == pkt


def test_head_data_bearing_units_offset_and_invert():
    beam = SonarBeam(0.0, "sonar", 0.0, np.array([0.5]), np.array([9], np.uint8), 1.0)
    pkt = bytearray(mc.encode(beam, mc.HeadDataInfo(hd_ctrl=0x0001)))
    pkt[40:42] = (1600).to_bytes(2, "little")  # 1600/16 grad = 100 grad = 90 deg
    assert mc.decode(bytes(pkt))[0].bearing == pytest.approx(math.pi / 2)
    assert mc.decode(bytes(pkt), bearing_offset=3200)[0].bearing == pytest.approx(-math.pi / 2)
    pkt[18:20] = (0x0001 | mc.HDCTRL_INVERT).to_bytes(2, "little")
    assert mc.decode(bytes(pkt))[0].bearing == pytest.approx(-math.pi / 2)
    pkt[20:22] = (10 | (1 << 14)).to_bytes(2, "little")  # 1.0 ft
    assert mc.decode(bytes(pkt))[0].range_max_m == pytest.approx(0.3048)


def test_alive_version_command_round_trips():
    for m in (MicronAlive(0.0, "sonar", 123.456, 3200, 0x40, 2), MicronVersion(0.0, "sonar", 0x15, 1, 0x1234, 99, 0xABCD, 2),
              MicronCommand(0.0, "sonar", mc.MT_STOP_ALIVE), MicronCommand(0.0, "sonar", mc.MT_SEND_DATA, 2, 77),
              MicronParams(0.0, "sonar", range_m=30.0, n_bins=400, gain=0.5, hd_ctrl=0x0007,
                           left_limit=math.radians(270), right_limit=math.radians(90), ad_interval_s=141 * 640e-9)):
        pkt = mc.encode(m)
        (back,) = mc.decode(pkt)
        assert mc.encode(back) == pkt
    (a,) = mc.decode(mc.encode(MicronAlive(0.0, "sonar", 1.5, 0, 0x40)))
    assert a.no_params and not a.in_scan and a.head_time_s == 1.5


def test_inconsistent_packets_rejected():
    bad = bytearray(SEND_VERSION)
    bad[2] = ord("1")  # hex length disagrees with the binary length
    for b in (bytes(bad), SEND_VERSION[:-1] + b"\x0b", SEND_VERSION[:9] + b"\x04" + SEND_VERSION[10:],
              b"@0008" + b"\x08", b"@ZZZZ\x08\x00" + SEND_VERSION[7:]):
        with pytest.raises(ProtocolError):
            mc.decode(b)
    # a data-bytes count that disagrees with the packet
    pkt = bytearray(mc.encode(SonarBeam(0.0, "s", 0.0, np.zeros(4), np.zeros(4, np.uint8), 5.0),
                              mc.HeadDataInfo(hd_ctrl=1)))
    pkt[42:44] = (0xFFFF).to_bytes(2, "little")
    with pytest.raises(ProtocolError):
        mc.decode(bytes(pkt))
    # an impossible binary length is skipped by the framer without waiting for 64 kB
    f = mc.MicronFramer()
    assert f.feed(b"@FFFF\xff\xff" + SEND_VERSION) == [SEND_VERSION]
    assert f.stats.bad_length >= 1


def test_complete_fake_head_session():
    """alive -> version -> parameters -> data loop against a head that answers like the device."""
    t = [0.0]

    def clock():
        t[0] += 0.001
        return t[0]

    target_range = 7.3
    head = mc.FakeMicronHead(echo=lambda b, r: np.where(np.abs(r - target_range) < 0.1, 200, 10).astype(np.uint8),
                             garbage=b"\x00\xffnoise@12")
    params = MicronParams(0.0, "sonar", range_m=20.0, n_bins=200, step=32 * G16, hd_ctrl=0x2383)
    s = mc.MicronSession(head, params, frame_id="auv/sonar", clock=clock)
    with pytest.raises(TransportError):
        s.ping()
    version = s.start()
    assert version.unique_id == 0x1234 and s.state == "scanning"
    beams = s.scan(200)  # 200 x 32/16 grad = one full turn
    assert all(isinstance(b, SonarBeam) and b.frame_id == "auv/sonar" for b in beams)
    bearings = np.array([b.bearing for b in beams])
    steps = np.diff(np.unwrap(bearings))
    assert np.allclose(steps, 32 * G16)
    assert np.ptp(np.unwrap(bearings)) == pytest.approx(2 * math.pi - 32 * G16)
    peaks = np.array([b.ranges_m[np.argmax(b.intensities)] for b in beams])
    assert np.allclose(peaks, target_range, atol=20.0 / 200)
    # the head saw the host's sequence in order and parameters equal to what the host sent
    kinds = [type(m).__name__ if not isinstance(m, MicronCommand) else m.mtype for m in head.received]
    assert kinds[:2] == [mc.MT_SEND_VERSION, "MicronParams"] and kinds[2:] == [mc.MT_SEND_DATA] * 200
    assert head.params.n_bins == 200 and head.params.range_m == 20.0
    assert s.reader.stats.garbage_bytes > 0 and s.reader.stats.decode_errors == 0


def test_session_times_out_on_a_silent_head():
    class Silent:
        def read(self, n):
            return b""

        def write(self, b):
            return len(b)

    t = [0.0]

    def clock():
        t[0] += 0.1
        return t[0]

    s = mc.MicronSession(Silent(), MicronParams(0.0, "s"), clock=clock, timeout=1.0)
    with pytest.raises(TransportError, match="wait_alive"):
        s.start()


def test_fake_head_sector_scan_sweeps_back_and_forth():
    head = mc.FakeMicronHead()
    params = MicronParams(0.0, "sonar", range_m=10.0, n_bins=50, step=16 * G16, left_limit=100 * G16,
                          right_limit=260 * G16, hd_ctrl=0x2381)  # adc8on, no 'cont': sector scan
    s = mc.MicronSession(head, params)
    s.start()
    units = np.rint(np.array([b.bearing for b in s.scan(25)]) / G16).astype(int)
    assert units.min() == 100 and units.max() == 260
    assert list(units[:12]) == list(range(100, 261, 16)) + [244]
