"""USV joystick -> waterjet CAN frames on python-can's virtual bus (layout from configuration)."""

from __future__ import annotations

import uuid

import can
import pytest

from seatandem.drivers.can_waterjet import CanField, FeedbackFrame, WaterjetCan, WaterjetCanConfig
from seatandem.errors import ConfigError
from seatandem.messages import JoystickCommand


@pytest.fixture
def buses():
    ch = f"wj-{uuid.uuid4().hex}"
    a = can.Bus(interface="virtual", channel=ch, receive_own_messages=False)
    b = can.Bus(interface="virtual", channel=ch, receive_own_messages=False)
    yield a, b
    a.shutdown()
    b.shutdown()


def test_default_command_layout_on_virtual_bus(buses):
    host, unit = buses
    wj = WaterjetCan(host)
    wj.send(JoystickCommand(1.0, "usv", joy_u=700, joy_r=-250))
    msg = unit.recv(1.0)
    assert msg.arbitration_id == 0x18FF2010 and msg.is_extended_id and msg.dlc == 8
    assert msg.data[0:2] == (700).to_bytes(2, "little")
    assert msg.data[2:4] == (-250).to_bytes(2, "little", signed=True)
    assert msg.data[7] == 0  # rolling counter
    wj.send(JoystickCommand(1.1, "usv", joy_u=1000, joy_r=1000))
    m2 = unit.recv(1.0)
    assert m2.data[7] == 1
    back = wj.decode_command(m2)
    assert (back.joy_u, back.joy_r) == (1000, 1000)


def test_saturation_and_non_finite(buses):
    host, unit = buses
    wj = WaterjetCan(host, WaterjetCanConfig(joy_u=CanField(0, 1, False), joy_r=CanField(1, 1, True),
                                             counter_byte=None, dlc=2))
    wj.send(JoystickCommand(0.0, "usv", joy_u=1000, joy_r=-1000))  # 1-byte fields saturate
    m = unit.recv(1.0)
    assert bytes(m.data) == bytes([255, 0x80]) and wj.saturated == 1
    with pytest.raises(Exception):
        wj.send(JoystickCommand(0.0, "usv", joy_u=float("nan"), joy_r=0))


def test_rpm_and_nozzle_read_back(buses):
    host, unit = buses
    wj = WaterjetCan(host)
    eec1 = bytearray(8)
    eec1[3:5] = int(1820 / 0.125).to_bytes(2, "little")  # J1939 SPN 190: 0.125 rpm/bit
    unit.send(can.Message(arbitration_id=0x0CF00400, is_extended_id=True, data=bytes(eec1)))
    unit.send(can.Message(arbitration_id=0x18FF2100, is_extended_id=True, data=(9325).to_bytes(2, "little") + bytes(6)))
    unit.send(can.Message(arbitration_id=0x123, is_extended_id=False, data=b"\x01"))  # not configured: ignored
    fb = wj.poll(1.0)
    assert len(fb) == 2
    assert fb[0].engine_rpm == pytest.approx(1820.0) and fb[0].unit == 0
    assert fb[1].nozzle == pytest.approx(9325.0)


def test_configured_layout_from_dict(buses):
    host, unit = buses
    cfg = WaterjetCanConfig.from_dict({
        "command_id": 0x301, "extended_id": False, "dlc": 4, "counter_byte": None,
        "joy_u": {"byte": 0, "size": 2, "little_endian": False},
        "joy_r": {"byte": 2, "size": 2, "signed": True, "scale": 0.5},
        "feedback": [{"can_id": 0x302, "quantity": "rpm", "extended_id": False, "unit": 1,
                      "value": {"byte": 0, "size": 2, "scale": 1.0}}],
    })
    wj = WaterjetCan(host, cfg)
    wj.send(JoystickCommand(0.0, "usv", joy_u=400, joy_r=-100))
    m = unit.recv(1.0)
    assert m.arbitration_id == 0x301 and not m.is_extended_id
    assert bytes(m.data) == (400).to_bytes(2, "big") + (-200).to_bytes(2, "little", signed=True)
    unit.send(can.Message(arbitration_id=0x302, is_extended_id=False, data=(690).to_bytes(2, "little")))
    (fb,) = wj.poll(1.0)
    assert fb.engine_rpm == 690 and fb.unit == 1


def test_config_validation_names_the_field():
    with pytest.raises(ConfigError, match="unknown waterjet CAN configuration key 'joyu'"):
        WaterjetCanConfig.from_dict({"joyu": {}})
    with pytest.raises(ConfigError, match="command_id"):
        WaterjetCanConfig(command_id=0x800, extended_id=False)
    with pytest.raises(ConfigError, match="overlap"):
        WaterjetCanConfig(joy_u=CanField(0, 2), joy_r=CanField(1, 2, True))
    with pytest.raises(ConfigError, match="size"):
        CanField(0, 3)
    with pytest.raises(ConfigError, match="quantity"):
        FeedbackFrame(0x100, "speed", CanField(0))


def test_socketcan_bytes_interface_round_trip():
    from seatandem.drivers import can_waterjet as cw
    from seatandem.drivers.messages import WaterjetFeedback
    from seatandem.errors import ProtocolError

    frame = cw.encode(JoystickCommand(0.0, "usv", joy_u=650, joy_r=-300))
    assert len(frame) == 16 and int.from_bytes(frame[:4], "little") == 0x18FF2010 | cw.CAN_EFF_FLAG
    (cmd,) = cw.decode(frame)
    assert (cmd.joy_u, cmd.joy_r) == (650, -300)
    fb = cw.encode(WaterjetFeedback(0.0, "w", 0, engine_rpm=1500.0, nozzle=4000.0))
    got = cw.decode(fb)
    assert [m.engine_rpm for m in got if m.engine_rpm == m.engine_rpm] == [1500.0]
    assert [m.nozzle for m in got if m.nozzle == m.nozzle] == [4000.0]
    for bad in (frame[:15], frame[:4] + b"\x09" + frame[5:], (0x40000123).to_bytes(4, "little") + frame[4:]):
        with pytest.raises(ProtocolError):
            cw.decode(bad)
