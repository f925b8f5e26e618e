"""report: the mission figures (Figs 7, 8, 15-19 analogues and the map) and report.html from a short run."""

from __future__ import annotations

import csv
import math

import pytest

from seatandem.io.csv_export import export_series
from seatandem.report import mission_figures, mission_html
from seatandem.sim.runner import MissionRunner
from seatandem.sim.scenario import load_scenario


@pytest.fixture(scope="module")
def short_result():
    sc = load_scenario("pyhajarvi").with_(time={"dt_s": 0.05, "max_duration_s": 12.0, "hold_s": 1.0})
    r = MissionRunner(sc, 0)
    return r.run()


def test_figures_and_html(short_result, tmp_path):
    figs = mission_figures(short_result, tmp_path)
    for name in ("map", "fig15_auv_track", "fig16_auv_heading_depth", "fig17_usv_track", "fig18_usv_heading",
                 "fig19_usv_cte", "fig08_lidar"):
        assert name in figs and (tmp_path / figs[name]).stat().st_size > 5000
    assert "fig07_sonar" not in figs  # no confirmed target in 12 s: the figure is left out, not faked
    mission_html(short_result.summary, figs, tmp_path, tmp_path / "report.html")
    html = (tmp_path / "report.html").read_text()
    assert "pyhajarvi" in html and "timeout" in html and html.count("<figure>") == len(figs)


def test_csv_export_has_units_and_states(short_result, tmp_path):
    p = tmp_path / "m.csv"
    export_series(short_result.series, p)
    rows = list(csv.DictReader(open(p)))
    assert len(rows) == len(short_result.series["t"])
    assert {"t_s", "usv_north_m", "auv_depth_m", "auv_heading_deg", "joy_u", "rc5_pwm_us", "usv_state", "auv_state"} \
        <= set(rows[0])
    assert rows[-1]["usv_state"] == "DP_WAIT" and rows[-1]["auv_state"] == "COVERAGE"
    assert math.isclose(float(rows[-1]["auv_heading_deg"]), math.degrees(short_result.series["auv_psi"][-1]),
                        rel_tol=1e-5)
