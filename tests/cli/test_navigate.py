"""`seatandem navigate` (issue 5): outputs, JSON keys, the seeds 0-9 figures, user errors (exit 2, one line)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from seatandem.cli import main


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_help():
    r = subprocess.run([sys.executable, "-m", "seatandem", "navigate", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "--scenario" in r.stdout and "--seed" in r.stdout and "--json" in r.stdout


def test_one_seed_writes_json_figure_and_tracks(tmp_path, capsys):
    out = tmp_path / "nav"
    rc, text, _ = run(capsys, "navigate", "--seed", "2", "--out", str(out), "--json")
    assert rc == 0
    d = json.loads(text)
    for k in ("usbl_rmse_m", "ekf_rmse_m", "outliers_rejected", "fixes_used", "usbl_rmse_inliers_m",
              "outlier_max_effect_m", "invalid_rejected"):
        assert k in d
    assert d["ekf_rmse_m"] <= 0.5 * d["usbl_rmse_m"]
    assert {p.name for p in out.iterdir()} == {"navigate.json", "navigation.png", "track_seed2.csv", "usbl_seed2.csv"}
    saved = json.loads((out / "navigate.json").read_text())
    assert saved["runs"][0]["seed"] == 2 and saved["summary"]["fixes_used"] == d["fixes_used"]
    assert (out / "navigation.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    header = (out / "track_seed2.csv").read_text().splitlines()[0]
    assert header.startswith("t_s,truth_north_m")


def test_seeds_0_to_9_print_the_must_show_ratio(tmp_path, capsys):
    """Issue 5 Must show, as the command prints it: pooled and per-seed EKF RMSE <= half the raw USBL RMSE."""
    rc, text, _ = run(capsys, "navigate", "--seeds", "0-9", "--out", str(tmp_path / "n"), "--no-figure",
                      "--no-effects", "--json")
    assert rc == 0
    d = json.loads(text)
    assert d["summary"]["seeds"] == list(range(10))
    assert d["summary"]["ratio"] <= 0.5 and d["summary"]["ratio_max"] <= 0.5
    assert all(r["ekf_rmse_m"] <= 0.5 * r["usbl_rmse_m"] for r in d["runs"])
    rc, text, _ = run(capsys, "navigate", "--seeds", "0,1", "--out", str(tmp_path / "t"), "--no-figure",
                      "--no-effects")
    assert rc == 0 and "pooled:" in text and "usbl_rmse_m" in text and "ekf_rmse_m" in text


def test_show_scenario_round_trips(tmp_path, capsys):
    rc, text, _ = run(capsys, "navigate", "--show-scenario")
    assert rc == 0 and "usbl:" in text and "azimuth_noise_deg: 1.0" in text
    f = tmp_path / "s.yaml"
    f.write_text(text.replace("duration_s: 240.0", "duration_s: 30.0"))
    rc, text, _ = run(capsys, "navigate", "--scenario", str(f), "--out", str(tmp_path / "o"), "--no-figure", "--json")
    assert rc == 0 and json.loads(text)["duration_s"] <= 30.0


@pytest.mark.parametrize("content, words", [
    ("usbl:\n  azimuth_noise: 1.0\n", "unknown key usbl.azimuth_noise"),
    ("auv:\n  depth_m: -3\n", "auv.depth_m"),
    ("- a\n", "mapping"),
])
def test_bad_scenarios_exit_2_with_one_line_and_write_nothing(tmp_path, capsys, content, words):
    f = tmp_path / "bad.yaml"
    f.write_text(content)
    out = tmp_path / "out"
    rc, _, err = run(capsys, "navigate", "--scenario", str(f), "--out", str(out))
    assert rc == 2 and words in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("argv, words", [
    (["--seeds", "9-3"], "backwards"),
    (["--seeds", "a,b"], "--seeds"),
    (["--seed", "-1"], "--seed"),
])
def test_bad_options_exit_2(tmp_path, capsys, argv, words):
    rc, _, err = run(capsys, "navigate", *argv, "--out", str(tmp_path / "o"))
    assert rc == 2 and words in err
    assert not (tmp_path / "o").exists()


def test_out_is_required_to_run(capsys):
    rc, _, err = run(capsys, "navigate")
    assert rc == 2 and "--out" in err
