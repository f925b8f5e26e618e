"""The AUV position filter (issue 5): numerical core vs a textbook EKF, delayed fixes, gate, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.messages import Attitude, Depth, Odometry, RcCommand
from seatandem.navigation import ekf
from seatandem.navigation.ekf import AuvFilterParams, AuvPositionFilter, speed_from_pwm

P0 = AuvFilterParams()


# ----------------------------------------------------------------------------- textbook reference
def ref_predict(x, P, dt, uc, vc, r, tu, tv, q):
    """Continuous-discrete EKF prediction written with matrices (Simon 2006, Sec 13.2), Euler for
    the kinematics and the exact exponential for the first-order speeds."""
    n, e, d, psi, u, v, cn, ce, k = x
    c, s = math.cos(psi), math.sin(psi)
    au, av = math.exp(-dt / tu), math.exp(-dt / tv)
    xn = np.array([n + (u * c - v * s + cn) * dt, e + (u * s + v * c + ce) * dt, d,
                   (psi + r * dt + math.pi) % (2 * math.pi) - math.pi, k * uc + (u - k * uc) * au,
                   k * vc + (v - k * vc) * av, cn, ce, k])
    F = np.eye(9)
    F[0, 3], F[0, 4], F[0, 5], F[0, 6] = (-u * s - v * c) * dt, c * dt, -s * dt, dt
    F[1, 3], F[1, 4], F[1, 5], F[1, 7] = (u * c - v * s) * dt, s * dt, c * dt, dt
    F[4, 4], F[5, 5] = au, av
    F[4, 8], F[5, 8] = uc * (1 - au), vc * (1 - av)
    return xn, F @ P @ F.T + np.diag(q) * dt


def ref_update(x, P, H, z, R, angle_rows=()):
    nu = z - H @ x
    for i in angle_rows:
        nu[i] = (nu[i] + math.pi) % (2 * math.pi) - math.pi
    S = H @ P @ H.T + R
    K = P @ H.T @ np.linalg.inv(S)
    return x + K @ nu, (np.eye(9) - K @ H) @ P, float(nu @ np.linalg.solve(S, nu))


def _random_state(rng):
    x = np.array([10.0, -5.0, 1.5, 0.7, 0.5, 0.05, 0.1, -0.05, 1.0]) + 0.1 * rng.standard_normal(9)
    A = rng.standard_normal((9, 9))
    return x, A @ A.T * 0.1 + np.eye(9) * 0.01


@pytest.mark.parametrize("jit", [True, False], ids=["numba", "python"])
def test_kernels_match_the_textbook_ekf(jit):
    """The hand-written kernels (numba and their plain-Python py_func) equal the matrix form."""
    rng = np.random.default_rng(1)
    pred = ekf._predict if jit else ekf._predict.py_func
    upos = ekf._update_pos if jit else ekf._update_pos.py_func
    usc = ekf._update_scalar if jit else ekf._update_scalar.py_func
    F, T, K = np.zeros((9, 9)), np.zeros((9, 9)), np.zeros(9)
    q = P0.q
    for _ in range(20):
        x, P = _random_state(rng)
        xr, Pr = ref_predict(x, P, 0.1, 0.6, -0.1, 0.05, 1.0, 1.5, q)
        pred(x, P, 0.1, 0.6, -0.1, 0.05, 1.0, 1.5, q, F, T)
        np.testing.assert_allclose(x, xr, atol=1e-12)
        np.testing.assert_allclose(P, Pr, atol=1e-12)
        # position fix
        z = x[:2] + rng.standard_normal(2) * 0.5
        R = np.array([[0.4, 0.1], [0.1, 0.3]])
        H = np.zeros((2, 9))
        H[0, 0] = H[1, 1] = 1.0
        xr, Pr, d2r = ref_update(x, P, H, z, R)
        d2 = upos(x, P, z[0], z[1], 0.4, 0.1, 0.3, 1e9, K, T)
        assert d2 == pytest.approx(d2r, rel=1e-10)
        np.testing.assert_allclose(x, xr, atol=1e-12)
        np.testing.assert_allclose(P, Pr, atol=1e-12)
        # heading (an angle, across the +-pi seam) and depth
        Hs = np.zeros((1, 9))
        Hs[0, 3] = 1.0
        zpsi = float((x[3] + math.pi - 0.01 + math.pi) % (2 * math.pi) - math.pi)  # near the seam
        xr, Pr, d2r = ref_update(x, P, Hs, np.array([zpsi]), np.array([[0.02]]), angle_rows=(0,))
        xr[3] = (xr[3] + math.pi) % (2 * math.pi) - math.pi
        d2 = usc(x, P, 3, zpsi, 0.02, True, 1e9, K)
        assert d2 == pytest.approx(d2r, rel=1e-9)
        np.testing.assert_allclose(x, xr, atol=1e-12)
        np.testing.assert_allclose(P, Pr, atol=1e-12)


def test_speed_map_worked_values():
    """U = u_max sqrt((|x| - 36) / 364) (module docstring): dead band, full and half thrust."""
    assert speed_from_pwm(1500, 1.0, 0.8) == 0.0
    assert speed_from_pwm(1536, 1.0, 0.8) == 0.0  # inside the T200 dead band (PAPER_NOTES "AUV")
    assert speed_from_pwm(1900, 1.0, 0.8) == pytest.approx(1.0)
    assert speed_from_pwm(1100, 1.0, 0.8) == pytest.approx(-0.8)
    assert speed_from_pwm(1718, 1.0, 0.8) == pytest.approx(math.sqrt(0.5))  # (218 - 36) / 364 = 0.5
    assert speed_from_pwm(2500, 1.0, 0.8) == pytest.approx(1.0)  # clipped


# ----------------------------------------------------------------------------- a synthetic run
class Truth:
    """A simple AUV: the filter's own speed map, a heading schedule and a constant current."""

    def __init__(self, current=(0.0, -0.1), pwm=1700):
        self.n, self.e, self.psi = 20.0, -20.0, 0.3
        self.u = speed_from_pwm(pwm, P0.u_max_fwd_mps, P0.u_max_rev_mps)
        self.c = current
        self.pwm = pwm

    def r(self, t):
        return 0.15 if 40 <= t < 50 or 90 <= t < 100 else 0.0

    def advance(self, t, dt):
        c, s = math.cos(self.psi), math.sin(self.psi)
        self.n += (self.u * c + self.c[0]) * dt
        self.e += (self.u * s + self.c[1]) * dt
        self.psi = (self.psi + self.r(t) * dt + math.pi) % (2 * math.pi) - math.pi


def _cov(sig=0.7):
    cov = np.full((6, 6), np.nan)
    cov[:3, :3] = np.diag([sig ** 2, sig ** 2, 0.0004])
    return cov


def run_synthetic(duration=120.0, delay=0.45, seed=0, outage=None, fix_hook=None, params=None, early=False):
    """Feed a filter at 10 Hz; fixes at 1 Hz measured at t_m, delivered `delay` later (or, with
    ``early``, just before the step that passes t_m, so no re-propagation is needed).
    Returns (filter, list of (t, est n, est e, true n, true e, std))."""
    rng = np.random.default_rng(seed)
    f = AuvPositionFilter(params or P0)
    tr = Truth()
    dt_sim = 0.01
    hist = {}  # time -> (n, e)
    pending = []  # (deliver_t, fix)
    out = []
    t = 0.0
    k = 0
    while t <= duration + 1e-9:
        hist[round(t, 2)] = (tr.n, tr.e)
        if k % 100 == 37:  # a fix measured at t (not on the 10 Hz grid)
            if outage is None or not (outage[0] <= t < outage[1]):
                z = Odometry(t, "ned", tr.n + 0.7 * rng.standard_normal(), tr.e + 0.7 * rng.standard_normal(), 1.5,
                             covariance=_cov())
                if fix_hook is not None:
                    z = fix_hook(t, z)
                if z is not None:
                    # the first two (initialising) fixes come early in both modes: same start
                    ahead = early or t < 2.0
                    pending.append(((math.floor(t * 10) / 10 + 1e-6) if ahead else t + delay, z))
        if k % 10 == 0:
            tk = round(t, 2)
            f.on_command(RcCommand(tk, "auv", ch5_pwm_us=tr.pwm))
            f.on_attitude(Attitude(tk, "auv", 0.0, 0.0, tr.psi + 0.005 * rng.standard_normal(), r=tr.r(t)))
            f.on_depth(Depth(tk, "auv", 1.5 + 0.01 * rng.standard_normal()))
            for item in [p for p in pending if p[0] <= tk + 1e-9]:
                f.on_usbl(item[1])
                pending.remove(item)
            o = f.step(tk)
            if o is not None:
                out.append((tk, o.north, o.east, tr.n, tr.e, f.horizontal_std_m))
            if early or t < 2.0:  # deliver the fixes measured before the next tick now, ahead of time
                for item in [p for p in pending if p[0] <= tk + 0.1 - 1e-3]:
                    f.on_usbl(item[1])
                    pending.remove(item)
        tr.advance(t, dt_sim)
        k += 1
        t = k * dt_sim
    return f, np.array(out)


def test_delayed_fix_equals_the_fix_applied_at_its_measurement_time():
    """Re-propagation is exact: fixes delivered 0.45 s late give the same posterior as the same
    fixes applied at their measurement time (Gopalakrishnan et al. 2011, Sec 3.1)."""
    fa, oa = run_synthetic(duration=60.0, delay=0.45)
    fb, ob = run_synthetic(duration=60.0, early=True)
    assert fa.stats["fixes_used"] == fb.stats["fixes_used"] >= 55
    np.testing.assert_allclose(fa.x, fb.x, atol=1e-9)
    np.testing.assert_allclose(fa.P, fb.P, atol=1e-9)


def test_applying_fixes_at_arrival_time_would_be_worse():
    """The reason for the history: treating a 1.5 s old fix as current biases the track."""
    _, o_ok = run_synthetic(duration=120.0, delay=1.5)

    def restamp(t, z):
        return Odometry(t + 1.5 - 1e-6, z.frame_id, z.north, z.east, z.down, covariance=z.covariance)

    _, o_bad = run_synthetic(duration=120.0, delay=1.5, fix_hook=restamp)
    err = lambda o: float(np.sqrt(np.mean((o[20:, 1] - o[20:, 3]) ** 2 + (o[20:, 2] - o[20:, 4]) ** 2)))  # noqa
    assert err(o_ok) < 0.7 * err(o_bad)


def test_filter_beats_raw_fixes_and_learns_the_current():
    f, o = run_synthetic(duration=150.0)
    err = np.hypot(o[100:, 1] - o[100:, 3], o[100:, 2] - o[100:, 4])
    assert float(np.sqrt(np.mean(err ** 2))) < 0.45  # raw fixes: 0.7 m per axis, 0.99 m horizontal
    cn, ce = f.current_ne
    assert abs(cn - 0.0) < 0.05 and abs(ce + 0.1) < 0.05  # the true current (0, -0.1) m/s


def test_a_gross_outlier_is_gated_out_and_changes_nothing():
    f, _ = run_synthetic(duration=60.0)
    x, P = f.x.copy(), f.P.copy()
    t_m = f.t - 0.45
    z = Odometry(t_m, "ned", f.x[0] + 10.0, f.x[1] - 5.0, 1.5, covariance=_cov())
    assert f.on_usbl(z) is False
    assert f.stats["outliers_rejected"] == 1
    np.testing.assert_array_equal(f.x, x)
    np.testing.assert_array_equal(f.P, P)


@pytest.mark.parametrize("offset_m", [1.0, 2.0, 3.0, 4.0, 6.0, 10.0, 30.0])
def test_an_outlier_never_moves_the_estimate_more_than_1_m(offset_m):
    """Issue 5 Must show: a fix displaced by any amount moves the steady-state estimate < 1 m,
    now and over the following 20 s (compared with the run where that fix never came)."""
    bad_t = []

    def corrupt(t, z):
        if 70.0 <= t < 71.0:
            bad_t.append(t)
            return Odometry(z.stamp, z.frame_id, z.north + offset_m * 0.6, z.east + offset_m * 0.8, z.down,
                            covariance=z.covariance)
        return z

    def drop(t, z):
        return None if 70.0 <= t < 71.0 else z

    _, o_bad = run_synthetic(duration=95.0, fix_hook=corrupt)
    _, o_ref = run_synthetic(duration=95.0, fix_hook=drop)
    assert len(bad_t) == 1
    d = np.hypot(o_bad[:, 1] - o_ref[:, 1], o_bad[:, 2] - o_ref[:, 2])
    assert float(d.max()) < 1.0


def test_after_a_30_s_outage_uncertainty_grows_and_the_first_fixes_jump_less_than_2_m():
    jumps = []
    f, o = run_synthetic(duration=130.0, outage=(60.0, 90.0))
    t, std = o[:, 0], o[:, 5]
    s_start, s_end = np.interp(60.0, t, std), np.interp(90.0, t, std)
    assert s_end > 2.0 * s_start
    i_out = (t >= 61) & (t <= 90.3)
    assert np.all(np.diff(std[i_out]) > 0)  # grows monotonically without fixes
    # the estimate's change across each 10 Hz step after the outage stays small
    est = o[:, 1:3]
    after = (t > 90.0) & (t < 95.0)
    step_moves = np.hypot(*np.diff(est, axis=0).T)[after[1:]]
    jumps.extend(step_moves.tolist())
    assert max(jumps) < 2.0


def _steady():
    f, _ = run_synthetic(duration=30.0)
    return f


@pytest.mark.parametrize("make, reason", [
    (lambda f: Odometry(f.t - 0.4, "ned", float("nan"), 0.0, covariance=_cov()), "usbl_invalid"),
    (lambda f: Odometry(float("nan"), "ned", 0.0, 0.0, covariance=_cov()), "usbl_invalid"),
    (lambda f: Odometry(f.t - 0.4, "ned", f.x[0], f.x[1]), "usbl_invalid"),  # NaN covariance
    (lambda f: Odometry(f.t - 0.4, "ned", f.x[0], f.x[1], covariance=_cov(0.0)), "usbl_covariance"),
    (lambda f: Odometry(f.t - 3.0, "ned", f.x[0], f.x[1], covariance=_cov()), "usbl_out_of_order"),
    (lambda f: Odometry(f.t + 5.0, "ned", f.x[0], f.x[1], covariance=_cov()), "usbl_future"),
])
def test_bad_fixes_are_rejected_counted_and_never_fused(make, reason):
    f = _steady()
    x, P = f.x.copy(), f.P.copy()
    assert f.on_usbl(make(f)) is False
    assert f.stats[reason] == 1
    np.testing.assert_array_equal(f.x, x)
    np.testing.assert_array_equal(f.P, P)


def test_fix_older_than_the_history_is_too_old():
    f = _steady()
    f._last_fix_t = -math.inf  # not out of order, only older than the 10 s history
    x = f.x.copy()
    assert f.on_usbl(Odometry(f.t - 15.0, "ned", f.x[0], f.x[1], covariance=_cov())) is False
    assert f.stats["usbl_too_old"] == 1
    np.testing.assert_array_equal(f.x, x)


def test_out_of_order_sensor_messages_are_counted_not_used():
    f = _steady()
    t = f.t
    f.on_attitude(Attitude(t - 5.0, "auv", 0, 0, 2.0))
    f.on_depth(Depth(t - 5.0, "auv", 9.0))
    f.on_depth(Depth(t, "auv", float("nan")))
    f.on_command(RcCommand(t - 5.0, "auv", ch5_pwm_us=1900))
    assert f.stats["attitude_out_of_order"] == 1
    assert f.stats["depth_out_of_order"] == 1
    assert f.stats["depth_invalid"] == 1
    assert f.stats["command_out_of_order"] == 1
    o = f.step(t + 0.1)
    assert abs(o.down - 1.5) < 0.1 and abs(o.u - speed_from_pwm(1700, 1.0, 0.8)) < 0.2
    n_before = f.stats["step_out_of_order"]
    f.step(t - 1.0)
    assert f.stats["step_out_of_order"] == n_before + 1


def test_first_fix_outlier_does_not_seed_the_filter():
    f = AuvPositionFilter()
    f.on_attitude(Attitude(0.0, "auv", 0, 0, 0.0, r=0.0))
    f.on_usbl(Odometry(0.0, "ned", 100.0, 100.0, covariance=_cov()))  # a reflection
    f.on_usbl(Odometry(1.0, "ned", 20.0, -20.0, covariance=_cov()))
    assert not f.initialized and f.stats["init_discarded"] == 1
    f.on_usbl(Odometry(2.0, "ned", 20.3, -19.8, covariance=_cov()))
    assert f.initialized
    assert f.step(2.1).north == pytest.approx(20.3, abs=0.5)


def test_odometry_output_and_covariance():
    f = _steady()
    o = f.step(f.t + 0.1)
    assert o.frame_id == "ned" and o.stamp == pytest.approx(f.t)
    c = o.covariance
    pos_yaw = c[np.ix_([0, 1, 2, 5], [0, 1, 2, 5])]
    np.testing.assert_allclose(pos_yaw, pos_yaw.T)
    assert np.all(np.linalg.eigvalsh(pos_yaw) > 0)
    assert f.step(f.t + 0.1) is not None


def test_no_output_before_initialisation():
    assert AuvPositionFilter().step(1.0) is None


def test_params_validation_names_the_field():
    with pytest.raises(ConfigError, match="filter.rate_hz"):
        AuvFilterParams(rate_hz=0.0)
    with pytest.raises(ConfigError, match="filter.q_u"):
        AuvFilterParams(q_u=-1.0)
    with pytest.raises(ConfigError, match="gate_prob"):
        AuvFilterParams(gate_prob=1.0)
    assert AuvFilterParams().gate_chi2 == pytest.approx(13.8155, abs=1e-3)  # chi2_2(0.999)
    assert ekf._chi2_1dof(0.999) == pytest.approx(10.8276, abs=1e-3)  # chi2_1(0.999)


def test_lock_out_recovery_after_a_consistent_track_of_rejected_fixes():
    """If the estimate has left the fixes (here the fixes jump 8 m for good at t = 60 s, as after a
    wrong initialisation), four consistent gated-out fixes re-lock the filter onto them."""
    def shift(t, z):
        if t >= 60.0:
            return Odometry(z.stamp, z.frame_id, z.north + 8.0, z.east, z.down, covariance=z.covariance)
        return z

    f, o = run_synthetic(duration=90.0, fix_hook=shift)
    assert f.stats["relocks"] == 1
    assert f.stats["outliers_rejected"] == 3  # the fourth was fused by the re-lock
    late = o[o[:, 0] > 75.0]
    assert np.all(np.abs(late[:, 1] - (late[:, 3] + 8.0)) < 1.0)  # following the (shifted) fixes


def test_scattered_outliers_never_trigger_a_relock():
    rng = np.random.default_rng(5)

    def scatter(t, z):
        if 60.0 <= t < 66.0:  # six reflections in a row, each somewhere else
            a = rng.uniform(-math.pi, math.pi)
            return Odometry(z.stamp, z.frame_id, z.north + 15 * math.cos(a), z.east + 15 * math.sin(a), z.down,
                            covariance=z.covariance)
        return z

    f, o = run_synthetic(duration=80.0, fix_hook=scatter)
    assert f.stats["relocks"] == 0 and f.stats["outliers_rejected"] == 6
    err = np.hypot(o[:, 1] - o[:, 3], o[:, 2] - o[:, 4])
    assert err[o[:, 0] > 60].max() < 1.0


# ------------------------------------------------------------------------------ property tests
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_f = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-1e3, 1e3))
_STEADY = None


@settings(max_examples=150, deadline=None)
@given(dt=st.floats(-10, 10), n=_f, e=_f, c00=_f, c01=_f, c11=_f)
def test_any_usbl_input_keeps_the_filter_finite(dt, n, e, c00, c01, c11):
    """Whatever arrives, the filter either fuses it or counts it, and its state stays finite and P symmetric."""
    global _STEADY
    if _STEADY is None:
        _STEADY = run_synthetic(duration=20.0)[0]
    import copy

    f = copy.deepcopy(_STEADY)
    cov = np.full((6, 6), np.nan)
    cov[0, 0], cov[0, 1], cov[1, 0], cov[1, 1] = c00, c01, c01, c11
    before = sum(f.stats.values())
    f.on_usbl(Odometry(f.t + dt, "ned", n, e, covariance=cov))
    for _ in range(15):  # past future_tol_s: a fix queued for its time has been dealt with
        o = f.step(f.t + 0.1)
    assert sum(f.stats.values()) == before + 1 or f.stats["relocks"] > 0
    assert np.all(np.isfinite(f.x)) and np.all(np.isfinite(f.P))
    np.testing.assert_allclose(f.P, f.P.T, atol=1e-9)
    assert math.isfinite(o.north) and math.isfinite(o.east)
