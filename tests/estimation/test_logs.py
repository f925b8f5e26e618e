"""Logs for estimation (estimation.logs): the simulate-usv CSV checks and the MCAP adapter."""

from __future__ import annotations

import json

import numpy as np
import pytest

from seatandem import messages as m
from seatandem.errors import InputError
from seatandem.estimation.fieldtest import FieldTestConfig, make_fieldtest_log, write_log_csv
from seatandem.estimation.logs import USV_LOG_COLUMNS, read_csv_log, read_log, read_mcap_log


@pytest.fixture(scope="module")
def small_log():
    return make_fieldtest_log(FieldTestConfig.calm(minutes=2.0, rate_hz=10.0), np.random.default_rng(3))


def _write(tmp_path, cols: dict, name="log.csv"):
    p = tmp_path / name
    names = list(cols)
    with open(p, "w") as f:
        f.write(",".join(names) + "\n")
        for row in zip(*cols.values()):
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    return p


def test_csv_round_trip(tmp_path, small_log):
    p = tmp_path / "a.csv"
    write_log_csv(small_log, p)
    log = read_log(p)
    assert log.n == small_log.n and log.dt == pytest.approx(0.1)
    for c in USV_LOG_COLUMNS:
        assert np.allclose(getattr(log, c), getattr(small_log, c), rtol=1e-9, atol=1e-9), c


def test_gap_is_named(tmp_path, small_log):
    cols = small_log.columns()
    keep = np.r_[0:500, 520:small_log.n]
    p = _write(tmp_path, {k: v[keep] for k, v in cols.items()})
    with pytest.raises(InputError, match=r"line 502, column t: gap of 2.1 s"):
        read_csv_log(p)


def test_duplicated_timestamp_is_named(tmp_path, small_log):
    cols = {k: v.copy() for k, v in small_log.columns().items()}
    cols["t"][301] = cols["t"][300]
    p = _write(tmp_path, cols)
    with pytest.raises(InputError, match=r"line 303, column t: duplicated timestamp t = 30 s"):
        read_csv_log(p)


def test_nan_is_named(tmp_path, small_log):
    cols = {k: v.copy() for k, v in small_log.columns().items()}
    cols["r"][41] = np.nan
    p = _write(tmp_path, cols)
    with pytest.raises(InputError, match=r"line 43, column r"):
        read_csv_log(p)


def test_missing_column_and_joystick_range(tmp_path, small_log):
    cols = {k: v for k, v in small_log.columns().items() if k != "yaw"}
    with pytest.raises(InputError, match="missing column.*yaw"):
        read_csv_log(_write(tmp_path, cols, "b.csv"))
    cols = {k: v.copy() for k, v in small_log.columns().items()}
    cols["joy_u"][5] = 1200.0
    with pytest.raises(InputError, match="line 7, column joy_u: 1200 outside the joystick range"):
        read_csv_log(_write(tmp_path, cols, "c.csv"))


def _write_mcap(path, log, encoding="cdr", odom_topic="/usv/odometry", skip=(), stamps=None):
    from mcap.writer import Writer

    from seatandem.io import ros2

    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2" if encoding == "cdr" else "", library="seatandem-tests")
        chans = {}

        def chan(topic, type_name):
            if topic not in chans:
                if encoding == "cdr":
                    sid = w.register_schema(name=type_name, encoding="ros2msg",
                                            data=ros2.schema_text(type_name).encode())
                else:
                    sid = w.register_schema(name=type_name, encoding="jsonschema", data=b"{}")
                chans[topic] = w.register_channel(topic=topic, message_encoding=encoding, schema_id=sid)
            return chans[topic]

        for i in range(log.n):
            ns = int(round((log.t[i] if stamps is None else stamps[i]) * 1e9))
            msgs = [("/Joy_u", m.JoystickCommand(log.t[i], "", log.joy_u[i], np.nan), {"data": log.joy_u[i]}),
                    ("/Joy_r", m.JoystickCommand(log.t[i], "", np.nan, log.joy_r[i]), {"data": log.joy_r[i]}),
                    (odom_topic, m.Odometry(ns * 1e-9, "ned", log.north[i], log.east[i], 0.0, 0.0, 0.0, log.yaw[i],
                                            log.u[i], log.v[i], 0.0, log.r[i]),
                     {"stamp": ns * 1e-9, "u": log.u[i], "v": log.v[i], "r": log.r[i], "yaw": log.yaw[i],
                      "north": log.north[i], "east": log.east[i]})]
            if encoding == "json":  # optional device topics, as plain {"data": x}
                msgs += [("/usv/n_rpm", None, {"data": log.n_rpm[i]}), ("/usv/p_nozzle", None, {"data": log.p_nozzle[i]})]
            for topic, msg, js in msgs:
                if topic in skip:
                    continue
                if encoding == "cdr":
                    tn, data = ros2.encode(msg, topic if topic.startswith("/Joy") else None)
                else:
                    tn, data = "json", json.dumps(js).encode()
                w.add_message(channel_id=chan(topic, tn), log_time=ns, data=data, publish_time=ns)
        w.finish()


@pytest.mark.parametrize("encoding", ["cdr", "json"])
def test_mcap_adapter_reads_joystick_and_odometry(tmp_path, small_log, encoding):
    p = tmp_path / f"log_{encoding}.mcap"
    _write_mcap(p, small_log, encoding)
    log = read_log(p)
    assert log.n == small_log.n
    assert np.allclose(log.joy_u, small_log.joy_u) and np.allclose(log.joy_r, small_log.joy_r)
    for c in ("u", "v", "r", "north", "east"):
        assert np.allclose(getattr(log, c), getattr(small_log, c), atol=1e-9), c
    assert np.allclose(np.cos(log.yaw - small_log.yaw), 1.0)
    if encoding == "json":
        assert np.allclose(log.n_rpm, small_log.n_rpm) and np.allclose(log.p_nozzle, small_log.p_nozzle)
    else:
        assert np.all(np.isnan(log.n_rpm))  # not logged: only usv3dof (not the rpm TF) can run


def test_mcap_jittered_stamps_are_resampled(tmp_path, small_log):
    # Recorded stamps jitter (+-20 % of the 0.1 s period here): resampled onto the uniform grid.
    rng = np.random.default_rng(0)
    stamps = small_log.t + rng.uniform(-0.02, 0.02, small_log.n)
    p = tmp_path / "jitter.mcap"
    _write_mcap(p, small_log, "json", stamps=stamps)
    log = read_mcap_log(p)
    assert np.allclose(np.diff(log.t), np.median(np.diff(stamps)), rtol=1e-6)
    assert abs(log.dt - 0.1) < 2e-3
    # Interpolation error on a smooth signal sampled 20 % off-grid is small against the 0.05 noise.
    assert np.sqrt(np.mean((log.u - np.interp(log.t, small_log.t, small_log.u)) ** 2)) < 0.05


def test_mcap_missing_topics_are_named(tmp_path, small_log):
    p = tmp_path / "nojoy.mcap"
    _write_mcap(p, small_log.slice(0, 50), skip=("/Joy_r",))
    with pytest.raises(InputError, match=r"no /Joy_r messages .*topics in the log: /Joy_u, /usv/odometry"):
        read_mcap_log(p)
    p2 = tmp_path / "noodom.mcap"
    _write_mcap(p2, small_log.slice(0, 50), skip=("/usv/odometry",))
    with pytest.raises(InputError, match="no USV odometry/state topic"):
        read_mcap_log(p2)


def test_not_an_mcap_file(tmp_path):
    p = tmp_path / "x.mcap"
    p.write_bytes(b"\x89MCAP0\r\n garbage")
    with pytest.raises(InputError, match="not a readable MCAP file"):
        read_log(p)
