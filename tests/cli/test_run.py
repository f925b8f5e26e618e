"""`seatandem run`: the default mission end to end through the CLI (what `make run` does), its outputs, bad files."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from seatandem.sim.runner import SUMMARY_KEYS
from seatandem.sim.scenario import builtin_text

ISSUE_KEYS = ("scenario", "seed", "outcome", "target_detected", "target_true_ned", "target_estimated_ned",
              "target_error_m", "auv_detect_time_s", "usv_arrival_time_s", "usv_final_distance_m", "auv_cte_rms_m",
              "usv_cte_rms_m", "min_obstacle_clearance_m", "messages_lost", "sim_time_s", "wall_time_s",
              "realtime_factor")


def _run(*args, timeout=900):
    return subprocess.run([sys.executable, "-m", "seatandem", "run", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "out"
    p = _run("--out", str(out), "--json")
    assert p.returncode == 0, p.stderr
    return out, json.loads(p.stdout)


def test_default_mission_reaches_the_target(default_run):
    out, s = default_run
    assert s["scenario"] == "pyhajarvi" and s["seed"] == 0
    assert s["outcome"] == "target_reached"
    assert s["target_detected"] and s["target_error_m"] <= 1.0
    assert s["auv_detect_time_s"] < s["usv_arrival_time_s"]
    assert s["messages_lost"] == 0 and s["realtime_factor"] > 0


def test_default_mission_usv_holds_its_standoff(default_run):
    # issue 6 Must-show: the USV within 2 m of its stand-off point at the end of the hold
    _, s = default_run
    assert s["usv_final_distance_m"] <= 2.0 and s["usv_on_station"] is True


def test_outputs_and_summary_keys(default_run):
    out, s = default_run
    assert set(ISSUE_KEYS) <= set(s) and tuple(SUMMARY_KEYS) == ISSUE_KEYS
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["outcome"] == s["outcome"] and list(on_disk)[: len(ISSUE_KEYS)] == list(ISSUE_KEYS)
    for f in ("mission.mcap", "report.html", "mission.csv", "map.png", "fig15_auv_track.png", "fig16_auv_heading_depth.png",
              "fig17_usv_track.png", "fig18_usv_heading.png", "fig19_usv_cte.png", "fig07_sonar.png", "fig08_lidar.png"):
        assert (out / f).stat().st_size > 0, f
    html = (out / "report.html").read_text()
    assert "target_reached" in html and html.count("data:image/png;base64") >= 7
    assert not any(p.name.endswith(".part") for p in out.parent.iterdir())


def test_mcap_reads_back_and_decodes_with_ros2_types(default_run):
    out, s = default_run
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from seatandem.io.mcap_log import decode_messages

    with open(out / "mission.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summ = reader.get_summary()
        topics = {c.topic for c in summ.channels.values()}
        first = {}
        for schema, channel, message, ros in reader.iter_decoded_messages(
                topics=["/auv/target", "/usv/target", "/usv/Joy_u", "/auv/rc_channel5", "/truth/auv", "/usv/usv_gps",
                        "/usv/lidar_scan", "/auv/odometry"]):
            first.setdefault(channel.topic, (schema.name, ros))
    for tp in ("/auv/target", "/usv/target", "/usv/target_ack", "/auv/target_ack", "/auv/usv_gps", "/auv/usv_heading",
               "/auv/path_coverage", "/auv/odometry", "/auv/rc_channel3", "/auv/rc_channel4", "/auv/rc_channel5",
               "/usv/Joy_u", "/usv/Joy_r", "/truth/usv", "/truth/auv", "/usv/lidar_scan", "/auv/sonar_beam"):
        assert tp in topics, tp
    assert first["/usv/usv_gps"][0] == "sensor_msgs/msg/NavSatFix"
    assert first["/usv/lidar_scan"][0] == "sensor_msgs/msg/LaserScan"
    assert first["/auv/rc_channel5"][0] == "std_msgs/msg/UInt16"
    # /target as the USV received it: ENU in the file, NED again through io.ros2
    tg = first["/usv/target"][1]
    est = s["target_estimated_ned"]
    assert (tg.position.x, tg.position.y) == pytest.approx((est[1], est[0]), abs=1e-9)
    n = 0
    for topic, lt, msg in decode_messages(out / "mission.mcap", recover=False):
        n += 1
        if topic == "/usv/target":
            assert (msg.north, msg.east) == pytest.approx(tuple(est[:2]))
    assert n == summ.statistics.message_count


BAD = {
    "unknown key": ("hold_s: 30}", "hold_s: 30, holdd_s: 2}", "scenario.time.holdd_s: unknown key"),
    "negative radius": ("{kind: buoy, north_m: 38.0, east_m: 19.0}", "{kind: buoy, north_m: 38.0, east_m: 19.0, radius_m: -0.2}",
                        "scenario.targets[0].radius_m: must be > 0"),
    "target below the bottom": ("{kind: buoy, north_m: 38.0, east_m: 19.0}",
                                "{kind: sphere, north_m: 38.0, east_m: 19.0, down_m: 9.5}", "scenario.targets[0].down_m"),
    "acceptance radius >= spacing": ("acceptance_radius_m: 5.0 ", "acceptance_radius_m: 16.0 ",
                                     "scenario.usv.acceptance_radius_m"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scenario_files_exit_2_one_line_nothing_written(case, tmp_path):
    old, new, expect = BAD[case]
    text = builtin_text("pyhajarvi")
    assert old in text
    f = tmp_path / "bad.yaml"
    f.write_text(text.replace(old, new, 1))
    out = tmp_path / "out"
    p = _run(str(f), "--out", str(out), timeout=120)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and expect in lines[0], p.stderr
    assert not out.exists() and sorted(x.name for x in tmp_path.iterdir()) == ["bad.yaml"]
    assert p.stdout == ""


def test_estimate_reads_the_mission_log(default_run, tmp_path):
    # our own MCAP log is a log `seatandem estimate` reads (/usv/Joy_u, /usv/odometry with the
    # GPS-compass yaw rate); the mission barely excites surge, but the environment it estimates
    # is the scenario's: wind 6 m/s from 225 deg (axis 45 deg), current 0.1 m/s toward the south
    out, _ = default_run
    p = subprocess.run([sys.executable, "-m", "seatandem", "estimate", "--model", "usv3dof", str(out / "mission.mcap"),
                        "--out", str(tmp_path / "est"), "--no-figures", "--json"], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert abs(d["wind"]["speed_mps"] - 6.0) < 0.6 and abs(d["wind"]["from_deg_mod_180"] - 45.0) < 8.0
    cn, ce = d["current_ned_mps"]
    assert abs(cn + 0.1) < 0.03 and abs(ce) < 0.03


def test_help_and_bad_seed(tmp_path):
    p = subprocess.run([sys.executable, "-m", "seatandem", "run", "--help"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "--distributed" in p.stdout and "--seed" in p.stdout
    p = _run("--seed", "-3", "--out", str(tmp_path / "o"), timeout=120)
    assert p.returncode == 2 and not (tmp_path / "o").exists()
