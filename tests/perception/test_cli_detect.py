"""`seatandem detect sonar|lidar` (issue 3, Build item 6): outputs, scene validation, atomicity."""

from __future__ import annotations

import json

import pytest

from seatandem.cli import main


def test_help(capsys):
    with pytest.raises(SystemExit) as e:
        main(["detect", "sonar", "--help"])
    assert e.value.code == 0
    assert "--scenario" in capsys.readouterr().out


def test_sonar_default_scene_writes_fig7_and_json(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["detect", "sonar", "--out", str(out), "--seed", "3", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["targets"] == 1 and summary["max_error_m"] < 0.3
    assert (out / "fig7_sonar.png").stat().st_size > 10_000
    data = json.loads((out / "detections.json").read_text())
    assert data["sensor"] == "sonar" and len(data["sweeps"]) == 5 and data["truth"][0]["type"] == "buoy"
    assert data["errors"][0]["error_m"] < 0.3


def test_lidar_scene_file_writes_fig8_obstacles_and_errors(tmp_path, capsys):
    scene = tmp_path / "scene.yaml"
    scene.write_text("""
world:
  solids:
    - {type: box, north: 30, east: -4, down: -0.5, half_length_m: 3, half_width_m: 1.2, half_height_m: 1.0,
       yaw_deg: 60, optical: 0.8}
vehicle: {heading_deg: 10, speed_mps: 1.0}
lidar: {frames: 4, rain_prob: 0.05}
detection: {lidar_echo: last}
""")
    out = tmp_path / "l"
    assert main(["detect", "lidar", "--scenario", str(scene), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    # the hull may come out as one target per visible face (Eq 17 origins > merge distance apart): all on it
    assert summary["targets"] >= 1 and summary["max_error_m"] <= 0.5
    data = json.loads((out / "detections.json").read_text())
    assert len(data["frames"]) == 4 and len(data["obstacles"]) == 1
    assert (out / "fig8_lidar.png").is_file()


@pytest.mark.parametrize("text, key", [
    ("world: {depth_m: 4, colour: red}", "world.colour"),
    ("world: {solids: [{type: rock, north: 1, east: 2}]}", "world.solids.0"),
    ("world: {solids: [{type: buoy, north: 1}]}", "world.solids.0.buoy.east"),
    ("world: {solids: [{type: buoy, north: 1, east: 2, float_radius_m: -1}]}", "world.solids.0"),
    ("sonar: {range_m: 200}", "sonar"),
    ("sonar: {beam_colour: 3}", "sonar.beam_colour"),
    ("sonar: {sweeps: 0}", "sonar.sweeps"),
    ("detection: {threshold: high}", "detection.threshold"),
    ("detection: {confirm_k: 9}", "confirm_k"),
    ("vehicle: {speed_mps: -1}", "vehicle.speed_mps"),
    ("[1, 2]", "mapping"),
    ("world: {depth_m: [", "YAML"),
])
def test_bad_scene_is_a_one_line_error_naming_the_key_and_writes_nothing(tmp_path, capsys, text, key):
    scene = tmp_path / "bad.yaml"
    scene.write_text(text)
    out = tmp_path / "o"
    assert main(["detect", "sonar", "--scenario", str(scene), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert key in err and err.count("\n") == 1
    assert not out.exists()


def test_missing_scene_file(tmp_path, capsys):
    assert main(["detect", "lidar", "--scenario", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "o")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_misspelt_scene_key_is_named_as_unknown(tmp_path):
    from seatandem.cli import main

    f = tmp_path / "scene.yaml"
    f.write_text("world:\n  depht_m: 8\n")
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = main(["detect", "sonar", "--scenario", str(f), "--out", str(tmp_path / "out")])
    assert rc == 2 and "world.depht_m: unknown key" in err.getvalue()
    assert not (tmp_path / "out").exists()
