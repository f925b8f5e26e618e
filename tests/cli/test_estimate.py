"""`seatandem estimate` (issue 9): outputs, JSON keys in the paper's names and signs, a YAML a
scenario loads, MCAP input, and bad input -> one line, exit 2, nothing written."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from seatandem.cli import main
from seatandem.estimation.fieldtest import FieldTestConfig, make_fieldtest_log, write_log_csv
from seatandem.estimation.params_io import load_usv_params, load_waterjet_params


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(scope="module")
def log_csv(tmp_path_factory):
    """A 4-minute calm log at 20 Hz (the paper's model with the Must-show noise)."""
    p = tmp_path_factory.mktemp("est") / "log.csv"
    write_log_csv(make_fieldtest_log(FieldTestConfig.calm(minutes=4.0), np.random.default_rng(2)), p)
    return p


def test_help():
    r = subprocess.run([sys.executable, "-m", "seatandem", "estimate", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "usv3dof" in r.stdout and "--order" in r.stdout


def test_usv3dof_writes_yaml_json_and_figure(capsys, log_csv, tmp_path):
    out = tmp_path / "out"
    rc, text, _ = run(capsys, "estimate", log_csv, "--model", "usv3dof", "--out", out, "--json")
    assert rc == 0
    d = json.loads(text)
    for k in ("X_u", "X_udot", "X_uu", "N_r", "N_rdot", "N_rr", "fit_u_pct", "fit_r_pct", "ci95", "identifiability"):
        assert k in d
    # paper's signs (Table 4): X_uu, N_r, N_rr printed positive; within 5 % of the paper on 4 minutes.
    assert d["X_uu"] == pytest.approx(315.45, rel=0.05) and d["N_r"] == pytest.approx(3907.9, rel=0.05)
    assert d["m_minus_X_udot"] == pytest.approx(3500 + 3277, rel=0.05)
    assert d["fit_r_pct"] > 90 and d["fit_u_pct"] > d["si_fit_u_pct"]
    assert json.loads((out / "estimate.json").read_text())["X_uu"] == d["X_uu"]
    assert (out / "fig5_velocities.png").stat().st_size > 10_000
    p = load_usv_params(out / "usv_params.yaml")  # loadable as the boat's model
    assert p.X_uu == pytest.approx(-d["X_uu"]) and p.N_rr == pytest.approx(-d["N_rr"])
    assert p.X_udot == pytest.approx(d["X_udot"])


def test_tf_writes_both_paper_transfer_functions(capsys, log_csv, tmp_path):
    out = tmp_path / "tf"
    rc, text, _ = run(capsys, "estimate", log_csv, "--model", "tf", "--out", out, "--json")
    assert rc == 0
    d = json.loads(text)
    assert d["fit_n_rpm_pct"] >= 95 and d["fit_p_nozzle_pct"] >= 95
    assert abs(d["delay_p_nozzle_s"] - 0.25) <= 0.02
    wj = load_waterjet_params(out / "waterjet_params.yaml")
    assert wj.nozzle_delay_s == pytest.approx(0.25, abs=0.02) and wj.nozzle_tau_s == pytest.approx(0.1, rel=0.1)
    assert (out / "fig3_transfer.png").is_file()


def test_text_output_and_options(capsys, log_csv, tmp_path):
    rc, text, _ = run(capsys, "estimate", log_csv, "--model", "usv3dof", "--out", tmp_path / "a", "--no-figures",
                      "--current", "0,0", "--no-wind", "--starts", "2", "--seed", "3")
    assert rc == 0 and "X_uu" in text and "m - X_udot" in text and "fit u" in text
    d = json.loads((tmp_path / "a" / "estimate.json").read_text())
    assert d["wind"] is None and d["current_ned_mps"] == [0.0, 0.0] and len(d["start_costs"]["surge"]) == 2
    rc, text, _ = run(capsys, "estimate", log_csv, "--model", "tf", "--out", tmp_path / "b", "--no-figures")
    assert rc == 0 and "f(joy_u) -> n_rpm" in text and "delay" in text
    rc, _, err = run(capsys, "estimate", log_csv, "--model", "tf", "--order", "2", "--out", tmp_path / "c")
    assert rc == 2 and "need --output" in err


def test_tf_user_choice_of_columns_and_order(capsys, log_csv, tmp_path):
    rc, text, _ = run(capsys, "estimate", log_csv, "--model", "tf", "--input", "joy_r", "--output", "p_nozzle",
                      "--order", "2", "--zeros", "0", "--raw-input", "--out", tmp_path / "o", "--json", "--no-figures")
    assert rc == 0
    tf = json.loads(text)["transfer_functions"]["p_nozzle"]
    assert tf["n_poles"] == 2 and tf["n_zeros"] == 0 and tf["input_map"] == "none"


def _bad(tmp_path, log_csv, edit):
    lines = log_csv.read_text().splitlines()
    lines = edit(lines)
    p = tmp_path / "bad.csv"
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.mark.parametrize("edit,msg", [
    (lambda L: L[:1000] + L[1040:], "gap of 2.05 s"),
    (lambda L: L[:500] + [L[499]] + L[500:], "duplicated timestamp"),
    (lambda L: L[:300] + [",".join(L[300].split(",")[:5] + ["nan"] + L[300].split(",")[6:])] + L[301:],
     "line 301, column u"),
])
def test_bad_logs_exit_2_with_one_line_and_write_nothing(capsys, tmp_path, log_csv, edit, msg):
    bad = _bad(tmp_path, log_csv, edit)
    out = tmp_path / "never"
    rc, _, err = run(capsys, "estimate", bad, "--model", "usv3dof", "--out", out)
    assert rc == 2 and msg in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_constant_yaw_input_is_no_excitation_exit_2(capsys, tmp_path):
    log = make_fieldtest_log(FieldTestConfig.calm(minutes=2.0, rate_hz=10.0, joy_r_max=0.0), np.random.default_rng(3))
    p = tmp_path / "noyaw.csv"
    write_log_csv(log, p)
    rc, _, err = run(capsys, "estimate", p, "--model", "usv3dof", "--out", tmp_path / "o")
    assert rc == 2
    assert "no excitation in yaw: the nozzle command f(Joy_r) varies by 0" in err
    assert "the yaw coefficients cannot be identified" in err
    assert not (tmp_path / "o").exists()


def test_bad_options_exit_2(capsys, log_csv, tmp_path):
    rc, _, err = run(capsys, "estimate", log_csv, "--model", "tf", "--order", "9", "--output", "n_rpm",
                     "--out", tmp_path / "o")
    assert rc == 2 and "--order must be 1..6" in err
    rc, _, err = run(capsys, "estimate", tmp_path / "missing.csv", "--model", "tf", "--out", tmp_path / "o")
    assert rc == 2 and "no such file" in err
    rc, _, err = run(capsys, "estimate", log_csv, "--model", "tf", "--output", "nope", "--input", "joy_u",
                     "--out", tmp_path / "o")
    assert rc == 2 and "no column 'nope'" in err


def test_mcap_log_input(capsys, tmp_path):
    # The MCAP adapter end to end: /Joy_u, /Joy_r (std_msgs/Float64) and /usv/odometry (nav_msgs/Odometry, CDR).
    log = make_fieldtest_log(FieldTestConfig.calm(minutes=2.0, rate_hz=10.0), np.random.default_rng(4))
    p = tmp_path / "log.mcap"
    _write_mcap(p, log)
    rc, text, _ = run(capsys, "estimate", p, "--model", "usv3dof", "--out", tmp_path / "m", "--json", "--no-figures")
    assert rc == 0
    d = json.loads(text)
    assert d["N_r"] == pytest.approx(3907.9, rel=0.1) and d["X_uu"] == pytest.approx(315.45, rel=0.1)
    # Without rpm/nozzle topics the transfer functions cannot be identified: a clear error.
    rc, _, err = run(capsys, "estimate", p, "--model", "tf", "--out", tmp_path / "t")
    assert rc == 2 and "column n_rpm: not a finite number" in err


def _write_mcap(path, log):
    """A ROS 2 MCAP log (CDR, ros2msg schemas) with the paper's joystick topics and the odometry."""
    from mcap.writer import Writer

    from seatandem import messages as m
    from seatandem.io import ros2

    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="seatandem-tests")
        chans = {}
        for i in range(log.n):
            ns = int(round(log.t[i] * 1e9))
            for topic, msg in (("/Joy_u", m.JoystickCommand(log.t[i], "", log.joy_u[i], np.nan)),
                               ("/Joy_r", m.JoystickCommand(log.t[i], "", np.nan, log.joy_r[i])),
                               ("/usv/odometry", m.Odometry(log.t[i], "ned", log.north[i], log.east[i], 0.0, 0.0, 0.0,
                                                            log.yaw[i], log.u[i], log.v[i], 0.0, log.r[i]))):
                tn, data = ros2.encode(msg, topic if topic.startswith("/Joy") else None)
                if topic not in chans:
                    sid = w.register_schema(name=tn, encoding="ros2msg", data=ros2.schema_text(tn).encode())
                    chans[topic] = w.register_channel(topic=topic, message_encoding="cdr", schema_id=sid)
                w.add_message(channel_id=chans[topic], log_time=ns, data=data, publish_time=ns)
        w.finish()


def test_reads_the_simulate_usv_log_of_the_foundation(capsys, tmp_path):
    # Compatibility with `seatandem simulate usv` (the lead's log writer): u, v through the water.
    rng = np.random.default_rng(6)
    t = np.arange(0, 240, 6.0)
    ju = np.where(np.arange(t.size) % 2, 950, 450) + rng.integers(-50, 50, t.size)
    jr = rng.choice([-300, -150, 0, 150, 300], t.size)
    joy = tmp_path / "joy.csv"
    joy.write_text("t,joy_u,joy_r\n" + "".join(f"{a},{b},{c}\n" for a, b, c in zip(t, ju, jr)))
    log = tmp_path / "sim.csv"
    rc, _, err = run(capsys, "simulate", "usv", "--joystick", joy, "--out", log, "--noise-u", "0.05",
                     "--noise-r", "0.005", "--seed", "1")
    assert rc == 0, err
    rc, text, err = run(capsys, "estimate", log, "--model", "usv3dof", "--out", tmp_path / "e", "--json",
                        "--no-figures")
    assert rc == 0, err
    d = json.loads(text)
    assert d["N_r"] == pytest.approx(3907.9, rel=0.05) and d["X_uu"] == pytest.approx(315.45, rel=0.05)
    assert d["current_ned_mps"] == [0.0, 0.0]
    rc, text, err = run(capsys, "estimate", log, "--model", "tf", "--out", tmp_path / "t", "--json", "--no-figures")
    assert rc == 0, err
    d = json.loads(text)
    assert d["fit_n_rpm_pct"] >= 95 and abs(d["delay_p_nozzle_s"] - 0.25) <= 0.02
