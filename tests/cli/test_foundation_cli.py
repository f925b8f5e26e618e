"""CLI of the foundation: geo, model usv, simulate usv, bench; errors exit 2 with one line."""

import json
import subprocess
import sys

import numpy as np
import pytest

from seatandem.cli import main
from seatandem.io.csvlog import USV_LOG_COLUMNS, read_usv_log


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_every_command_has_help():
    out = subprocess.run([sys.executable, "-m", "seatandem", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "COMMAND" in out.stdout
    for cmd in (["geo", "tm35fin"], ["model", "usv"], ["simulate", "usv"], ["bench"]):
        r = subprocess.run([sys.executable, "-m", "seatandem", *cmd, "--help"], capture_output=True, text=True)
        assert r.returncode == 0 and "usage" in r.stdout


def test_geo_commands_json(capsys):
    rc, out, _ = run(capsys, "geo", "tm35fin", "60.385106872", "19.848136769", "--json")
    d = json.loads(out)
    assert rc == 0 and abs(d["northing_m"] - 6715706.377) < 0.01 and abs(d["easting_m"] - 106256.360) < 0.01
    rc, out, _ = run(capsys, "geo", "wgs84", "6715706.37708", "106256.35961", "--json")
    d = json.loads(out)
    assert abs(d["lat_deg"] - 60.385106872) < 1e-7
    rc, out, _ = run(capsys, "geo", "ned", "--origin", "61.49,23.74", "61.49", "23.75", "--json")
    d = json.loads(out)
    assert abs(d["north_m"]) < 0.1 and 530 < d["east_m"] < 534


def test_geo_bad_origin_is_a_user_error(capsys):
    rc, out, err = run(capsys, "geo", "ned", "--origin", "61.49", "61.5", "23.7")
    assert rc == 2 and out == "" and "--origin" in err and len(err.strip().splitlines()) == 1


def test_model_usv_json(capsys):
    rc, out, _ = run(capsys, "model", "usv", "--json")
    d = json.loads(out)
    assert rc == 0 and abs(d["I_z"] - 11284.608) < 0.01
    assert abs(d["u_ss_full_mps"] - 3.276) / 3.276 < 0.01
    assert abs(d["r_ss_full_nozzle_radps"] - 0.304) / 0.304 < 0.02
    assert d["surge_t63_s"] < d["surge_t95_s"]


def _joystick(tmp_path, rows, header="t,joy_u,joy_r"):
    p = tmp_path / "joy.csv"
    p.write_text(header + "\n" + "\n".join(rows) + "\n")
    return p


def test_simulate_usv_writes_the_documented_log(tmp_path, capsys):
    rows = [f"{t},{400 if t < 10 else 1000},{0 if t < 20 else 200}" for t in range(0, 31)]
    joy = _joystick(tmp_path, rows)
    out = tmp_path / "log.csv"
    rc, stdout, _ = run(capsys, "simulate", "usv", "--joystick", str(joy), "--out", str(out),
                        "--current", "0.2,180", "--json")
    assert rc == 0 and json.loads(stdout)["rows"] == 601
    log = read_usv_log(out)
    assert list(log.columns)[: len(USV_LOG_COLUMNS)] == list(USV_LOG_COLUMNS)
    t = log["t"]
    assert np.allclose(np.diff(t), 0.05, atol=1e-6)
    assert log["u"][-1] > 2.5 and log["r"][-1] > 0  # full joystick, then a starboard turn
    assert log["p_nozzle"][-1] < 0  # Eq 12's sign: a starboard command reads negative
    assert log["n_rpm"][int(15 / 0.05)] > 1700


@pytest.mark.parametrize("header,rows,needle", [
    ("t,joy_u", ["0,400", "1,500"], "line 1: missing column(s) joy_r"),
    ("t,joy_u,joy_r", ["0,400,0", "1,nan,0"], "line 3, column joy_u"),
    ("t,joy_u,joy_r", ["0,400,0", "1,400,0", "1,500,0"], "line 4, column t"),
    ("t,joy_u,joy_r", ["0,400,0", "1,1400,0"], "line 3, column joy_u: 1400.0 outside"),
    ("t,joy_u,joy_r", ["0,400,0", "1,400,-2000"], "line 3, column joy_r"),
    ("t,joy_u,joy_r", ["0,400,0", "1,abc,0"], "line 3, column joy_u: not a number"),
])
def test_simulate_usv_bad_input(tmp_path, capsys, header, rows, needle):
    joy = _joystick(tmp_path, rows, header)
    out = tmp_path / "log.csv"
    rc, stdout, err = run(capsys, "simulate", "usv", "--joystick", str(joy), "--out", str(out))
    assert rc == 2
    assert needle in err and len(err.strip().splitlines()) == 1
    assert not out.exists() and not list(tmp_path.glob("*.part"))


def test_simulate_usv_missing_file(tmp_path, capsys):
    rc, _, err = run(capsys, "simulate", "usv", "--joystick", str(tmp_path / "none.csv"), "--out", str(tmp_path / "o.csv"))
    assert rc == 2 and "no such file" in err


def test_bench_quick_runs_the_usv_benchmarks(capsys):
    rc, out, _ = run(capsys, "bench", "--quick", "-k", "usv*", "--json")
    d = json.loads(out)
    names = {b["name"]: b for b in d["benchmarks"]}
    assert rc == 0 and {"usv_step_us", "usv_batch_steps_per_s"} <= set(names)
    assert all(b["error"] is None and b["value"] > 0 for b in names.values())


def test_bench_unknown_selection_is_a_user_error(capsys):
    rc, _, err = run(capsys, "bench", "-k", "no_such_bench*")
    assert rc == 2 and "no benchmark" in err
