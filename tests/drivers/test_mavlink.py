"""ArduSub over MAVLink 2 (MAVLink common.xml, ardupilotmega.xml), against a loopback fake autopilot."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from seatandem.drivers import mavlink as mv
from seatandem.drivers.messages import MavArm, MavCommandAck, MavHeartbeat, MavPressure, MavRcOverride, MavSetMode
from seatandem.errors import ConfigError, ProtocolError
from seatandem.messages import Attitude, Depth, Heading, RcCommand


def test_rc_override_only_ch3_ch4_ch5_rest_no_change():
    (m,) = mv.decode(mv.encode(RcCommand(0.0, "auv", ch3_pwm_us=1400, ch4_pwm_us=1550, ch5_pwm_us=1700, ch6_pwm_us=1900)))
    assert isinstance(m, MavRcOverride)
    assert m.channels_us[2:5] == (1400, 1550, 1700)
    # common.xml: UINT16_MAX = ignore this field (no change) for chan1..chan18; ch6 is left alone
    assert all(v == 65535 for i, v in enumerate(m.channels_us) if i not in (2, 3, 4))
    assert mv.NO_CHANGE == 2**16 - 1
    with pytest.raises(ProtocolError):
        mv.encode(RcCommand(0.0, "auv", ch3_pwm_us=3000))


def test_round_trips():
    msgs = [MavHeartbeat(0.0, "auv", 12, 3, 129, 19, 4, 255, 190), MavArm(0.0, "auv", True), MavArm(0.0, "auv", False),
            MavSetMode(0.0, "auv", "ALT_HOLD"), MavSetMode(0.0, "auv", "MANUAL"), MavCommandAck(0.0, "auv", 400, 0),
            MavRcOverride(0.0, "auv", tuple(range(1000, 1018)))]
    for m in msgs:
        (b,) = mv.decode(mv.encode(m))
        assert type(b) is type(m)
        for f in ("arm", "mode", "command", "result", "channels_us", "base_mode", "custom_mode"):
            if hasattr(m, f):
                assert getattr(b, f) == getattr(m, f)
    (a,) = mv.decode(mv.encode(Attitude(12.345, "auv", 0.1, -0.2, 2.5, 0.01, 0.02, 0.03)))
    assert a.stamp == pytest.approx(12.345) and a.yaw == pytest.approx(2.5, abs=1e-6)
    (p,) = mv.decode(mv.encode(MavPressure(1.0, "auv", 131500.0, 12.5, 2)))
    assert p.sensor == 2 and p.pressure_pa == pytest.approx(131500.0, rel=1e-6)
    assert MavHeartbeat(0.0, "a", base_mode=128).armed
    with pytest.raises(ProtocolError, match="mode"):
        mv.encode(MavSetMode(0.0, "auv", "WARP"))


def test_bad_crc_garbage_and_partial_frames_rejected():
    frame = bytearray(mv.encode(MavArm(0.0, "auv", True)))
    frame[-1] ^= 0xFF
    with pytest.raises(ProtocolError, match="CRC"):
        mv.decode(bytes(frame))
    with pytest.raises(ProtocolError):
        mv.decode(mv.encode(MavArm(0.0, "auv", True))[:-3])
    with pytest.raises(ProtocolError):
        mv.decode(b"\xfd\x09" + bytes(20))
    # the stream side skips garbage and bad frames and keeps the good ones
    f = mv.MavlinkFramer()
    good = [mv.encode(MavSetMode(0.0, "a", "MANUAL")), mv.encode(MavArm(0.0, "a", True))]
    out = f.feed_messages(b"junk" + good[0] + bytes(frame) + b"\x00\x01" + good[1])
    assert [type(m) for m in out] == [MavSetMode, MavArm]
    assert f.stats.garbage_bytes > 0


def test_depth_model():
    d = mv.DepthModel()
    assert d.depth(d.pressure(12.3)) == pytest.approx(12.3)
    assert d.depth(101325.0 + 1025 * 9.80665) == pytest.approx(1.0)
    with pytest.raises(ConfigError):
        mv.DepthModel(density_kgm3=5.0)
    with pytest.raises(ConfigError):
        mv.ArduSubLink(local=("127.0.0.1", 0), override_period=5.0, override_timeout=3.0)


def test_link_with_fake_autopilot():
    ap = mv.FakeArduSub()
    link = mv.ArduSubLink(local=("127.0.0.1", 0), remote=ap.address, override_period=0.05)
    try:
        assert ap.address[0] == "127.0.0.1"  # loopback only
        link.set_mode("MANUAL")
        link.arm(True)
        link.send_rc(RcCommand(0.0, "auv", ch3_pwm_us=1450, ch4_pwm_us=1600, ch5_pwm_us=1750))
        t0 = time.monotonic()
        got: list = []
        while time.monotonic() - t0 < 0.6:
            got += link.service()
            ap.step()
            ap.emit(0.02, -0.03, -0.5, 4.25)
            time.sleep(0.01)
        ap.step()
        assert ap.armed and ap.mode == "MANUAL" and ap.gcs_heartbeats >= 1
        assert ap.channels[2:5] == [1450, 1600, 1750] and ap.channels[5] == 1500
        # repeated faster than the override time-out (and than the configured period, with margin)
        ts = np.array([t for t, _ in ap.overrides])
        assert len(ts) >= 8 and np.diff(ts).max() < 0.5 * 3.0
        link.set_mode("ALT_HOLD")
        link.arm(False)
        time.sleep(0.05)
        ap.step()
        assert ap.mode == "ALT_HOLD" and not ap.armed
        ap.emit(0.02, -0.03, -0.5, 4.25)
        time.sleep(0.05)
        got += link.poll()
        assert link.heartbeat.custom_mode == mv.SUB_MODES["ALT_HOLD"] and not link.heartbeat.armed
        assert any(a.command == mv.MAV_CMD_COMPONENT_ARM_DISARM for a in link.acks)
        assert isinstance(link.heading, Heading) and math.degrees(link.heading.heading) == pytest.approx(360 - 28.6479, abs=1e-3)
        assert isinstance(link.depth, Depth) and link.depth.depth_m == pytest.approx(4.25, abs=1e-3)
        assert isinstance(link.attitude, Attitude) and link.attitude.roll == pytest.approx(0.02, abs=1e-6)
        assert any(isinstance(m, Depth) for m in got) and any(isinstance(m, Heading) for m in got)
        link.release_rc()
        time.sleep(0.05)
        ap.step()
        assert ap.overrides[-1][1][:8] == (0,) * 8 and ap.channels[2] == 1500
    finally:
        link.close()
        ap.close()
