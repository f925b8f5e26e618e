"""Hull coefficients from logs (estimation.hull): issue 9's "Must show" items on synthetic logs of
the paper's model (vehicles.usv, Table 4 in the consistent sign reading of PAPER_NOTES.md)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from seatandem.errors import EstimationError
from seatandem.estimation.fieldtest import FieldTestConfig, make_fieldtest_log
from seatandem.estimation.hull import (PAPER_SIGN, estimate_current, estimate_hull, fossen_to_paper,
                                       predict_velocities, validation_fit, waterjet_drive)
from seatandem.estimation.transfer import nrmse_fit
from seatandem.vehicles.usv import Usv, UsvParams
from seatandem.vehicles.waterjet import WaterjetParams

from .conftest import calm_fit, calm_log

P = UsvParams.paper()
TRUE = {"M11": P.mass_surge, "X_uu": P.X_uu, "M33": P.inertia_yaw, "N_r": P.N_r, "N_rr": P.N_rr, "X_u": P.X_u}


def test_must_show_recovers_table4_within_5_percent(must_show_fit):
    # Must show: m - X_udot, X_|u|u, I_z - N_rdot, N_r, N_|r|r within 5 % (paper Table 4 + Table 3,
    # I_z from Eq 5), from 10 min at 20 Hz with u noise 0.05 m/s and r noise 0.005 rad/s.
    v = must_show_fit.values
    for k in ("M11", "X_uu", "M33", "N_r", "N_rr"):
        assert v[k] == pytest.approx(TRUE[k], rel=0.05), k


def test_must_show_x_u_inside_its_95_interval(must_show_fit):
    # X_u = -10.586 is small and strongly correlated with X_|u|u: it must lie inside its interval.
    v, ci = must_show_fit.values, must_show_fit.ci95
    assert abs(v["X_u"] - P.X_u) <= ci["X_u"]
    assert abs(must_show_fit.correlation_surge[1, 2]) > 0.9  # the reported strong correlation
    assert any("corr(X_u, X_uu)" in s and "strongly" in s for s in must_show_fit.identifiability)


def test_json_summary_uses_the_papers_names_and_signs(must_show_fit):
    s = must_show_fit.summary()
    for k in ("X_u", "X_udot", "X_uu", "N_r", "N_rdot", "N_rr", "fit_u_pct", "fit_r_pct"):
        assert k in s
    # Table 4 prints X_|u|u = 315.45, N_r = 3907.9, N_|r|r = 3459.6 positive, X_u, X_udot, N_rdot negative.
    assert s["X_uu"] == pytest.approx(315.45, rel=0.05) and s["N_r"] == pytest.approx(3907.9, rel=0.05)
    assert s["N_rr"] == pytest.approx(3459.6, rel=0.05) and s["X_udot"] == pytest.approx(-3277, rel=0.05)
    assert s["X_u"] < 0
    for k in ("X_u", "X_udot", "X_uu", "N_r", "N_rdot", "N_rr"):
        lo, hi = s["ci95"][k]
        assert lo <= s[k] <= hi
        assert s["fossen"][k] * PAPER_SIGN[k] == pytest.approx(s[k])
    assert fossen_to_paper("N_rr", -3459.6) == 3459.6 and fossen_to_paper("X_u", -10.586) == -10.586


def test_added_inertia_is_not_identifiable_alone(must_show_fit):
    # I_z - N_rdot is identified; N_rdot = -36.555 is 0.3 % of it and cannot be told from zero.
    v, ci = must_show_fit.values, must_show_fit.ci95
    assert ci["N_rdot"] == ci["M33"] and ci["N_rdot"] > 0.5 * abs(P.N_rdot)
    assert any("N_rdot alone only given I_z" in s for s in must_show_fit.identifiability)


def test_output_error_beats_the_simpler_si_model(must_show_fit):
    # Fig 5: the parameter-estimation model fits better than the first-order SI models.
    f = must_show_fit
    assert f.fit_u_pct > f.si_fit_u_pct + 10 and f.fit_r_pct > f.si_fit_r_pct + 10
    assert f.fit_r_pct >= 90.0
    # The raw surge fit is capped by the noise: 100 (1 - sigma / std(u)); the model reaches it.
    log = calm_log(1)
    cap = 100 * (1 - 0.05 / np.std(log.u))
    assert f.fit_u_pct >= cap - 1.0
    assert nrmse_fit(log.extra["u_true"], f.u_hat) >= 98.0  # against the noise-free truth
    assert nrmse_fit(log.extra["r_true"], f.r_hat) >= 98.0


@pytest.mark.parametrize("seed", [11, 12])
def test_must_show_predicts_unseen_logs_other_seeds(must_show_fit, seed):
    # Must show: on logs it has not seen the estimated model predicts u and r with fit >= 90 %
    # (against the 1 Hz zero-phase filtered measurement, Fig 5's "filtered"; the raw-u fit is
    # capped near 89 % by 0.05 m/s of noise on this boat's speed spread, checked against the cap).
    log = calm_log(seed, minutes=5.0)
    fits = validation_fit(must_show_fit.params, log)
    assert fits["fit_u_filtered_pct"] >= 90.0 and fits["fit_r_filtered_pct"] >= 90.0
    assert fits["fit_r_pct"] >= 90.0
    assert fits["fit_u_pct"] >= 100 * (1 - 0.05 / np.std(log.u)) - 1.5
    uh, rh = predict_velocities(must_show_fit.params, log)
    assert nrmse_fit(log.extra["u_true"], uh) >= 97.0 and nrmse_fit(log.extra["r_true"], rh) >= 97.0


def test_must_show_predicts_unseen_logs_other_inputs(must_show_fit):
    # Other inputs: slow sinusoidal sweeps of both sticks (not steps), at the GPS rate of 10 Hz.
    n = 3001
    t = np.arange(n) * 0.1
    ju = np.round(700 + 300 * np.sin(2 * np.pi * t / 90.0))
    jr = np.round(350 * np.sin(2 * np.pi * t / 37.0))
    log = make_fieldtest_log(FieldTestConfig.calm(minutes=5.0, rate_hz=10.0, truth=True),
                             np.random.default_rng(21), joystick=(ju, jr))
    fits = validation_fit(must_show_fit.params, log)
    assert fits["fit_u_pct"] >= 90.0 and fits["fit_r_pct"] >= 90.0
    assert fits["fit_u_filtered_pct"] >= 90.0 and fits["fit_r_filtered_pct"] >= 90.0


def test_drive_reproduces_the_simulators_waterjets():
    # The known thrust chain (Table 2, Eq 10, Eq 12 with its dead time) computed exactly by
    # waterjet_drive equals the simulator's rpm and nozzle at the log rows.
    log = calm_log(1)
    d = waterjet_drive(log.slice(0, 2000), P)
    wj = P.waterjet
    boat = Usv(P, dt=0.05)
    boat.reset(joy_u=log.joy_u[0], joy_r=log.joy_r[0])
    a_sim = []
    for i in range(1999):
        boat.step(log.joy_u[i], log.joy_r[i])
        n_end = boat.rpm[0]  # left limit at the end of the step
        eta = np.exp(wj.eff_b * abs(boat.nozzle[0]))
        a_sim.append(2 * (n_end / wj.thrust_n_ref_rpm) ** 2 * eta)
    # The simulator integrates the nozzle's 10 1/s pole by RK4 at h = 0.05 s (h lambda = 0.5: RK4's
    # one-step factor 0.6068 against exp(-0.5) = 0.6065), the drive exactly: they agree to 1e-3.
    a_sim = np.array(a_sim)
    assert np.allclose(d.a[:, 2], a_sim, rtol=1e-3)
    assert np.median(np.abs(d.a[:, 2] / a_sim - 1)) < 1e-8


def test_thrust_scale_error_scales_every_coefficient():
    # Identifiability: with the true thrust 0.9 x the model's, every estimated coefficient is the
    # true one / 0.9 (the equations are homogeneous in tau, M, D).
    k = 0.9
    wj = WaterjetParams.paper()
    weak = P.with_(waterjet=dataclasses.replace(wj, table1_kt_n=tuple((kt, k * f) for kt, f in wj.table1_kt_n)))
    log = make_fieldtest_log(FieldTestConfig.calm(minutes=6.0), np.random.default_rng(5), params=weak)
    fit = estimate_hull(log, si=False, rng=np.random.default_rng(0))
    for name in ("M11", "X_uu", "M33", "N_r", "N_rr"):
        assert fit.values[name] == pytest.approx(TRUE[name] / k, rel=0.04), name


def test_current_is_estimated_from_sway_over_ground():
    # A 0.3 m/s current to the south (fieldtest: GPS velocities over ground): the regression on
    # v = -V_N sin psi + V_E cos psi recovers it and the hull estimate stays within 5 %.
    cfg = FieldTestConfig(minutes=8.0, rate_hz=10.0, current_mps=0.3, current_toward_deg=180.0, wind_mps=0.0)
    log = make_fieldtest_log(cfg, np.random.default_rng(8))
    cn, ce = estimate_current(log)
    assert cn == pytest.approx(-0.3, abs=0.01) and ce == pytest.approx(0.0, abs=0.01)
    fit = estimate_hull(log, si=False)
    for name in ("M11", "X_uu", "M33", "N_r", "N_rr"):
        assert fit.values[name] == pytest.approx(TRUE[name], rel=0.05), name
    assert estimate_current(log, "none") == (0.0, 0.0)


def test_default_fieldtest_with_wind_estimates_the_wind_and_the_hull():
    # The default field test has the Section 4.3 wind (3.7 m/s from 202.5 deg) and a current. With
    # the wind estimated (its yaw moment, known windage) the hull is within 5 % and the wind's air
    # velocity (3.42, 1.42) m/s is recovered up to its sense (the moment is even in the wind).
    log = make_fieldtest_log(FieldTestConfig(minutes=8.0), np.random.default_rng(9))
    fit = estimate_hull(log, si=False)
    for name in ("M11", "X_uu", "M33", "N_r", "N_rr"):
        assert fit.values[name] == pytest.approx(TRUE[name], rel=0.05), name
    w = np.array(fit.wind_air_ned_mps) * np.sign(fit.wind_air_ned_mps[0])
    assert np.allclose(w, [3.418, 1.416], atol=0.2)
    assert fit.summary()["wind"]["from_deg_mod_180"] == pytest.approx(22.5, abs=3.0)
    # Ignoring the wind, its moment is what N_|r|r explains at low yaw rates: biased by 10-30 %.
    fit_nw = estimate_hull(log, si=False, wind="none")
    assert abs(fit_nw.values["N_rr"] / TRUE["N_rr"] - 1) > 0.05
    assert fit_nw.values["M11"] == pytest.approx(TRUE["M11"], rel=0.05)


def test_wind_moment_model_matches_the_simulator():
    # The estimator's wind yaw moment must be the one vehicles.usv integrates (Fossen 2021 10.1.1).
    from seatandem.estimation.hull import _n_wind
    from seatandem.vehicles.usv import NU, NX, usv_dynamics

    rng = np.random.default_rng(0)
    for _ in range(5):
        x = np.zeros(NX)
        x[2], x[3] = rng.uniform(-np.pi, np.pi), rng.uniform(0.5, 3.0)
        u = np.zeros(NU)
        u[6:8] = rng.normal(0, 3, 2)
        n_sim = usv_dynamics(0.0, x, u, P)[5] * P.inertia_yaw
        n_est = _n_wind.py_func(P.windage.kn, np.cos(x[2]), np.sin(x[2]), u[6], u[7])
        assert n_est == pytest.approx(n_sim, rel=1e-9, abs=1e-9)


def test_signs_stay_physical_and_multiple_starts_agree(must_show_fit):
    p = must_show_fit.params
    for k in ("X_u", "X_udot", "X_uu", "N_r", "N_rdot", "N_rr"):
        assert getattr(p, k) <= 0.0
    for axis in ("surge", "yaw"):
        costs = must_show_fit.start_costs[axis]
        assert len(costs) == 4 and max(costs) <= 1.001 * min(costs)  # all starts reach the same optimum
    # The equation-error guess is in the right region (it seeds the output-error fit).
    g = must_show_fit.initial_guess
    assert g["M11"] == pytest.approx(TRUE["M11"], rel=0.3) and g["N_r"] == pytest.approx(TRUE["N_r"], rel=0.3)


def _with(log, **cols):
    return dataclasses.replace(log, **cols)


def test_no_excitation_in_yaw_is_a_clear_error():
    log = calm_log(1).slice(0, 3000)
    with pytest.raises(EstimationError, match="no excitation in yaw: .*the yaw coefficients cannot be identified"):
        estimate_hull(_with(log, joy_r=np.full(log.n, 150.0)))


def test_no_excitation_in_surge_is_a_clear_error():
    log = calm_log(1).slice(0, 3000)
    with pytest.raises(EstimationError, match="no excitation in surge"):
        estimate_hull(_with(log, joy_u=np.full(log.n, 700.0)))


def test_too_short_a_log_is_a_clear_error():
    with pytest.raises(EstimationError, match="at least 60 s"):
        estimate_hull(calm_log(1).slice(0, 400))


@pytest.mark.slow
def test_x_u_interval_coverage_over_seeds():
    # The 95 % interval of X_u should cover the truth in about 95 % of logs (>= 8 of 10 here).
    hits = 0
    for seed in range(30, 40):
        fit = estimate_hull(calm_log(seed), si=False)
        hits += abs(fit.values["X_u"] - P.X_u) <= fit.ci95["X_u"]
        for k in ("M11", "X_uu", "M33", "N_r", "N_rr"):
            assert fit.values[k] == pytest.approx(TRUE[k], rel=0.05)
    assert hits >= 8


def test_thrust_from_measured_rpm_and_nozzle_is_close():
    # thrust="measured": the logged n_rpm and p_nozzle drive the thrust model instead of the
    # joystick; approximate (the sampled rpm misses its jumps at command instants), within 5 %.
    log = calm_log(3, minutes=5.0)
    fit = estimate_hull(log, thrust="measured", si=False)
    assert fit.thrust == "measured"
    for name in ("M11", "X_uu", "N_r"):
        assert fit.values[name] == pytest.approx(TRUE[name], rel=0.05), name


def test_sign_bounds_are_reported_only_when_active(must_show_fit):
    # The physical sign bounds (X_udot <= 0, i.e. m - X_udot >= m) are named only when active.
    assert "X_u" not in must_show_fit.at_bound and "X_uu" not in must_show_fit.at_bound
    # A log of a boat of 1500 kg without added mass, estimated with the paper's m = 3500 kg: the
    # data ask for m - X_udot = 1500 < m, i.e. X_udot > 0; the bound holds it at 0 and says so.
    light = P.with_(X_udot=0.0, m=1500.0)
    log = make_fieldtest_log(FieldTestConfig.calm(minutes=2.5), np.random.default_rng(1), params=light)
    fit = estimate_hull(log, si=False)
    assert "X_udot" in fit.at_bound and fit.values["X_udot"] == pytest.approx(0.0, abs=1e-6)
