"""`seatandem follow`: JSON keys, the cross-current result per law, path files, user errors."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from seatandem.cli import main
from seatandem.cli.follow import read_path_file
from seatandem.errors import InputError

KEYS = {"cte_rms_m", "cte_max_m", "cte_last50m_max_m", "time_s", "reached"}


def _follow(capsys, *argv):
    rc = main(["follow", *argv, "--json"])
    out = capsys.readouterr().out
    assert rc == 0
    return json.loads(out)


def test_usv_cross_current_alos_vs_proportional(tmp_path, capsys):
    # the check, as printed by the CLI: 0.2 m/s cross current on the 200 m leg
    alos = _follow(capsys, "usv", "--current", "0.2,90", "--law", "alos", "--out", str(tmp_path / "a"))
    prop = _follow(capsys, "usv", "--current", "0.2,90", "--law", "proportional", "--out", str(tmp_path / "p"))
    assert KEYS <= set(alos) and KEYS <= set(prop)
    assert alos["reached"] and prop["reached"]
    assert alos["cte_last50m_max_m"] <= 0.2
    assert prop["cte_last50m_max_m"] > 0.5  # Delta tan(beta) = 8 tan(asin(0.1)) = 0.80 m
    files = {p.name for p in (tmp_path / "a").iterdir()}
    assert {"trajectory.png", "heading.png", "cte.png", "metrics.json", "trajectory.csv"} <= files
    saved = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert saved["cte_last50m_max_m"] == pytest.approx(alos["cte_last50m_max_m"])


def test_usv_ilos_from_csv_path(tmp_path, capsys):
    f = tmp_path / "leg.csv"
    f.write_text("# a 120 m leg east\nnorth_m,east_m\n" + "".join(f"0,{10 * k}\n" for k in range(13)))
    m = _follow(capsys, "usv", "--path", str(f), "--current", "0.2,0", "--law", "ilos", "--out", str(tmp_path / "o"))
    assert m["reached"] and m["cte_last50m_max_m"] <= 0.2


def test_auv_runs_and_writes_depth(tmp_path, capsys):
    m = _follow(capsys, "auv", "--out", str(tmp_path / "auv"), "--seed", "3")
    assert KEYS <= set(m) and m["vehicle"] == "auv"
    assert (tmp_path / "auv" / "depth.png").is_file()


def test_yaml_path_formats(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("waypoints:\n  - [0, 0]\n  - {north_m: 10, east_m: 5}\n")
    assert read_path_file(f) == [[0.0, 0.0], [10.0, 5.0]]
    f.write_text("waypoints:\n  - [0, 0, 1.5]\n  - [10, 5, 1.5]\n")
    assert read_path_file(f) == [[0.0, 0.0, 1.5], [10.0, 5.0, 1.5]]


@pytest.mark.parametrize("name, text, words", [
    ("bad.csv", "0,0\n10,abc\n", ["bad.csv:2", "east_m", "abc"]),
    ("one.csv", "0,0\n", ["at least two"]),
    ("cols.csv", "0,0,0,0\n1,1,1,1\n", ["cols.csv:1", "2 or 3 columns"]),
    ("k.yaml", "waypoints: [[0, 0], [1, 1]]\nspeed: 3\n", ["speed"]),
    ("m.yaml", "waypoints: [[0, 0], {north: 1}]\n", ["waypoint 1"]),
    ("p.txt", "0,0\n", [".txt"]),
])
def test_bad_path_files_raise_input_error(tmp_path, name, text, words):
    f = tmp_path / name
    f.write_text(text)
    with pytest.raises(InputError) as exc:
        read_path_file(f)
    for w in words:
        assert w in str(exc.value)


def test_user_errors_exit_2_and_write_nothing(tmp_path, capsys):
    f = tmp_path / "rep.csv"
    f.write_text("0,0\n0,0\n10,0\n")  # repeated waypoint
    out = tmp_path / "out"
    assert main(["follow", "usv", "--path", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "repeated" in err and err.count("\n") == 1
    assert not out.exists()
    assert main(["follow", "usv", "--current", "0.2", "--out", str(out)]) == 2
    assert "--current" in capsys.readouterr().err
    assert main(["follow", "usv", "--path", str(tmp_path / "missing.csv"), "--out", str(out)]) == 2
    assert main(["follow", "auv", "--dp-hold", "10", "--out", str(out)]) == 2
    assert not out.exists()


def test_help():
    r = subprocess.run([sys.executable, "-m", "seatandem", "follow", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "--law" in r.stdout and "--out" in r.stdout
