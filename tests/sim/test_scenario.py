"""sim.scenario: built-ins load, every mistake is one ConfigError line naming the key."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from seatandem.errors import ConfigError
from seatandem.sim.scenario import DEFAULT_SCENARIO, builtin_names, builtin_text, load_scenario, parse_scenario

BUILTINS = ("harbour-obstacles", "lawnmower", "no-target", "pyhajarvi", "strong-current")


def test_builtins_load_and_round_trip():
    assert tuple(builtin_names()) == BUILTINS and DEFAULT_SCENARIO == "pyhajarvi"
    for n in BUILTINS:
        sc = load_scenario(n)
        assert sc.name == n
        again = parse_scenario(yaml.safe_load(yaml.safe_dump(sc.model_dump(mode="json"))))
        assert again == sc
    assert load_scenario("no-target").expect.outcome == "no_target"
    assert load_scenario("no-target").targets == []


def test_pyhajarvi_is_the_field_test():
    """Section 4.3: Pyhajarvi (61.49 N, 23.74 E), current to the south, SW wind 6 m/s, depth 1.5 m, three waypoints."""
    sc = load_scenario(None)
    assert (sc.origin.lat_deg, sc.origin.lon_deg) == (61.49, 23.74)
    assert sc.environment.current.toward_deg == 180.0
    assert (sc.environment.wind.speed_mps, sc.environment.wind.from_deg) == (6.0, 225.0)
    assert sc.auv.depth_m == 1.5 and len(sc.auv.coverage.waypoints) == 3
    assert sc.targets[0].kind == "buoy"


def _err(data) -> str:
    with pytest.raises(ConfigError) as ei:
        parse_scenario(data)
    msg = str(ei.value)
    assert "\n" not in msg
    return msg


@pytest.mark.parametrize("data, expect", [
    ({"nonsense": 1}, "scenario.nonsense: unknown key"),
    ({"auv": {"start": {"north": 1}}}, "scenario.auv.start.north: unknown key"),
    ({"targets": [{"north_m": 1, "east_m": 2, "radius_m": -0.5}]}, "scenario.targets[0].radius_m: must be > 0"),
    ({"targets": [{"kind": "sphere", "north_m": 1, "east_m": 2, "down_m": 7.0}]}, "scenario.targets[0].down_m:"),
    ({"usv": {"acceptance_radius_m": 16.0}}, "scenario.usv.acceptance_radius_m: 16.0 m must be smaller than "
                                             "usv.waypoint_spacing_m"),
    ({"usv": {"acceptance_radius_m": 10.0, "waypoint_spacing_m": 10.0}}, "scenario.usv.acceptance_radius_m"),
    ({"auv": {"coverage": {"waypoints": [[0, 0], [1, 0]]}}}, "scenario.auv.acceptance_radius_m"),
    ({"environment": {"current": {"speed_mps": -1}}}, "scenario.environment.current.speed_mps: must be >= 0"),
    ({"environment": {"wind": {"speed_mps": "fast"}}}, "scenario.environment.wind.speed_mps: must be a number"),
    ({"time": {"dt_s": 0.03}}, "scenario.time.dt_s: must divide the 0.25 s nozzle dead time"),
    ({"link": {"loss": 1.0}}, "scenario.link.loss: must be < 1"),
    ({"link": {"outages": [{"start_s": 5, "end_s": 2}]}}, "scenario.link.outages[0].end_s"),
    ({"sensors": {"sonar": {"rang_m": 3}}}, "scenario.sensors.sonar.rang_m: unknown key"),
    ({"detection": {"treshold": 3}}, "scenario.detection.treshold: unknown key"),
    ({"events": [{"t_s": 1, "command": "explode"}]}, "scenario.events[0].command: must be one of"),
    ({"events": [{"t_s": 1}]}, "scenario.events[0]: give exactly one of command or manual"),
    ({"obstacles": [{"kind": "pile", "north_m": 0.5, "east_m": 0.0}]}, "scenario.obstacles[0]: overlaps"),
    ([1, 2], "scenario: the file must be a YAML mapping"),
])
def test_bad_values_name_the_key(data, expect):
    assert expect in _err(data)


def test_target_below_the_bottom_with_slope():
    msg = _err({"environment": {"bottom": {"depth_m": 5.0, "slope_north": 0.1}},
                "targets": [{"kind": "sphere", "north_m": -20, "east_m": 0, "down_m": 3.5}]})
    assert msg.startswith("scenario.targets[0]")


def test_files_and_yaml_errors(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(builtin_text("pyhajarvi").replace("hold_s: 30", "hold_s: 30, bogus: 1"))
    with pytest.raises(ConfigError, match=r"scenario.time.bogus: unknown key"):
        load_scenario(p)
    p.write_text("name: [unclosed")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_scenario(p)
    with pytest.raises(ConfigError, match="no such file and no such built-in"):
        load_scenario(tmp_path / "missing.yaml")


@pytest.mark.parametrize("args", [["scenario", "list"], ["scenario", "list", "--json"], ["scenario", "show", "no-target"],
                                  ["scenario", "show", "pyhajarvi", "--json"]])
def test_scenario_cli(args):
    out = subprocess.run([sys.executable, "-m", "seatandem", *args], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    if args[1] == "show" and "--json" not in args:
        assert parse_scenario(yaml.safe_load(out.stdout)).name == "no-target"


def test_scenario_cli_bad_name_exits_2():
    out = subprocess.run([sys.executable, "-m", "seatandem", "scenario", "show", "atlantis"], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1


def test_builtin_name_wins_over_a_directory_of_that_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "pyhajarvi").mkdir()  # e.g. an --out directory named after the scenario
    assert load_scenario("pyhajarvi").name == "pyhajarvi"
