"""io.mcap_log: the mission log reads back with the mcap reader, decodes with ROS 2 types, survives SIGKILL."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from seatandem import messages as m
from seatandem.io import ros2
from seatandem.io.mcap_log import McapLogger, decode_messages, log_topic, read_messages


def _write_some(path, n=200, chunk=4096):
    log = McapLogger(path, chunk_size=chunk)
    for k in range(n):
        t = k * 0.1
        log.now = t
        log.on_bus_message("auv", "/odometry", m.Odometry(t, "auv/base_link", k, 2.0 * k, 1.5, yaw=0.1))
        log.on_bus_message("usv", "/Joy_u", m.JoystickCommand(t, "usv", 500.0 + k, -20.0))
        log.on_bus_message("usv", "/usv/mission_state", m.MissionState(t, "usv", "usv", "TRANSIT"))
        log.on_bus_message("auv", "/sonar_beam", m.SonarBeam(t, "auv/sonar", 0.1, np.linspace(0, 10, 50),
                                                             np.arange(50, dtype=np.uint8), 10.0))
    return log


def test_topics_are_namespaced_per_vehicle():
    assert log_topic("auv", "/odometry") == "/auv/odometry"
    assert log_topic("usv", "/usv/odometry") == "/usv/odometry"
    assert log_topic("usv", "/usv_gps") == "/usv/usv_gps"


def test_finished_file_reads_with_mcap_reader_and_ros2_decoders(tmp_path):
    p = tmp_path / "a.mcap"
    _write_some(p).close()
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(p, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary.statistics.message_count == 800
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        seen = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            seen.setdefault(channel.topic, (schema.name, decoded))
    assert seen["/auv/odometry"][0] == "nav_msgs/msg/Odometry"
    # REP-103: NED (north k, east 2k) is ENU (x = east, y = north)
    odo = seen["/auv/odometry"][1]
    assert (odo.pose.pose.position.x, odo.pose.pose.position.y, odo.pose.pose.position.z) == (0.0, 0.0, -1.5)
    assert seen["/usv/Joy_u"][0] == "std_msgs/msg/Float64" and seen["/usv/Joy_u"][1].data == 500.0
    assert seen["/auv/sonar_beam"][0] == "seatandem_msgs/msg/SonarBeam"
    # our own decoder gives the seatandem messages back
    out = list(decode_messages(p, recover=False))
    assert len(out) == 800
    odos = [x for t, _, x in out if t == "/auv/odometry"]
    assert odos[5].north == pytest.approx(5.0) and odos[5].east == pytest.approx(10.0)
    joys = [x for t, _, x in out if t == "/usv/Joy_u"]
    assert joys[3].joy_u == 503.0


def test_truncated_file_reads_up_to_the_last_chunk(tmp_path):
    p = tmp_path / "b.mcap"
    log = _write_some(p, n=300, chunk=8192)
    log._f.flush()  # simulate a crash: no summary, no footer
    size = os.path.getsize(p)
    data = open(p, "rb").read()
    cut = tmp_path / "c.mcap"
    cut.write_bytes(data[: int(size * 0.7)])  # also cut in the middle of a chunk
    rows = list(read_messages(cut, recover=True))
    assert 100 < len(rows) < 1200
    for topic, typ, lt, raw in rows:
        ros2.decode(typ, raw)
    with pytest.raises(Exception):
        list(read_messages(cut, recover=False))


_CHILD = r"""
import sys
from seatandem.sim.scenario import load_scenario
from seatandem.sim.runner import MissionRunner
from seatandem.io.mcap_log import McapLogger
log = McapLogger(sys.argv[1], chunk_size=64 * 1024)
r = MissionRunner(load_scenario("pyhajarvi"), 0, logger=log)
print("started", flush=True)
while not r.done:
    r.step()
print("finished", flush=True)
"""


def test_sigkill_half_way_leaves_a_readable_log(tmp_path):
    p = tmp_path / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-c", _CHILD, str(p)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "started"
        t0 = time.monotonic()
        while time.monotonic() - t0 < 240 and (not p.exists() or os.path.getsize(p) < 400_000):
            time.sleep(0.2)
        assert proc.poll() is None, "the mission finished before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    rows = list(read_messages(p, recover=True))
    assert len(rows) > 500
    topics = {r[0] for r in rows}
    assert {"/truth/usv", "/truth/auv", "/auv/sonar_beam", "/usv/lidar_scan", "/usv/usv_gps"} <= topics
    decoded = [ros2.decode(typ, raw, "/" + t.split("/", 2)[-1]) for t, typ, _, raw in rows]
    assert any(isinstance(x, m.LidarScan) for x in decoded)
    truth = [x for (t, *_), x in zip(rows, decoded) if t == "/truth/auv"]
    assert truth and all(isinstance(x, m.Odometry) for x in truth)
    times = [r[2] for r in rows]
    assert times == sorted(times)
