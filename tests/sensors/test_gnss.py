"""GPS-compass simulator (issue 5; paper Sections 2.1, 4.2): rate, noise by fix quality, heading, outages."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.drivers import nmea
from seatandem.errors import ConfigError
from seatandem.frames import ssa
from seatandem.geodesy import LocalNed
from seatandem.messages import GnssFix, Heading
from seatandem.sensors.gnss import QUALITY_CODES, GnssParams, GpsCompass
from seatandem.sensors.truth import VehicleTruth

ORIGIN = LocalNed(61.4930, 23.7420)
TRUTH = VehicleTruth(0.0, 12.0, -7.0, 0.0, yaw=math.radians(30.0), u=1.0)


def _run(params, duration=10.0, dt=0.01, seed=0, truth=TRUTH):
    g = GpsCompass(params, ORIGIN)
    rng = np.random.default_rng(seed)
    out = []
    for k in range(int(round(duration / dt))):
        m = g.sample(k * dt, truth, rng)
        if m is not None:
            out.append(m)
    return out


def test_rate_is_10_hz_and_each_output_is_a_fix_and_a_heading():
    out = _run(GnssParams.rtk(), duration=10.0)
    assert len(out) == 100
    assert all(isinstance(a, GnssFix) and isinstance(b, Heading) for a, b in out)
    assert out[1][0].stamp - out[0][0].stamp == pytest.approx(0.1)
    assert out[0][0].fix_quality == 4 and out[0][0].frame_id == "usv/gnss"


def test_noise_free_position_round_trips_through_local_ned():
    out = _run(GnssParams(quality="rtk", sigma_m=0.0, heading_noise_deg=0.0), duration=0.5)
    fix, hdg = out[0]
    n, e, _ = ORIGIN.to_ned(fix.lat_deg, fix.lon_deg)
    assert float(n) == pytest.approx(12.0, abs=1e-6) and float(e) == pytest.approx(-7.0, abs=1e-6)
    assert hdg.heading == pytest.approx(math.radians(30.0), abs=1e-12)
    assert fix.speed_mps == pytest.approx(1.0) and fix.course == pytest.approx(math.radians(30.0))


@pytest.mark.parametrize("quality", sorted(QUALITY_CODES))
def test_position_noise_follows_the_fix_quality(quality):
    """Per-axis std of the error = the quality's sigma (decorrelated here with tau = 0.05 s)."""
    p = GnssParams(quality=quality, tau_s=0.05)
    out = _run(p, duration=100.0, dt=0.1)
    ne = np.array([[float(a) for a in ORIGIN.to_ned(f.lat_deg, f.lon_deg)[:2]] for f, _ in out])
    err = ne - [TRUTH.north, TRUTH.east]
    assert np.std(err[:, 0]) == pytest.approx(p.horizontal_sigma_m, rel=0.15)
    assert np.std(err[:, 1]) == pytest.approx(p.horizontal_sigma_m, rel=0.15)
    assert all(f.fix_quality == QUALITY_CODES[quality] for f, _ in out)


def test_position_error_is_time_correlated():
    """Gauss-Markov with tau = 30 s: lag-one (0.1 s) autocorrelation exp(-0.1/30) ~ 0.997."""
    out = _run(GnssParams(quality="dgps", tau_s=30.0), duration=60.0, dt=0.1)
    n = np.array([float(ORIGIN.to_ned(f.lat_deg, f.lon_deg)[0]) for f, _ in out]) - TRUTH.north
    d = n - n.mean()
    rho = float(np.sum(d[1:] * d[:-1]) / np.sum(d * d))
    assert rho > 0.95


def test_heading_noise_and_bias():
    out = _run(GnssParams(heading_noise_deg=0.1, heading_bias_deg=0.5), duration=100.0, dt=0.1)
    err = np.degrees([ssa(h.heading - TRUTH.yaw) for _, h in out])
    assert np.mean(err) == pytest.approx(0.5, abs=0.03)
    assert np.std(err) == pytest.approx(0.1, rel=0.15)


def test_heading_wraps_at_north():
    t = VehicleTruth(0.0, 0.0, 0.0, yaw=math.radians(-179.99))
    out = _run(GnssParams(heading_noise_deg=1.0), duration=10.0, dt=0.1, truth=t)
    assert all(-math.pi <= h.heading < math.pi for _, h in out)


def test_listed_outage_gives_quality_0_and_no_heading():
    out = _run(GnssParams(outages=((2.0, 4.0),)), duration=6.0)
    bad = [(f, h) for f, h in out if 2.0 <= f.stamp < 4.0]
    good = [(f, h) for f, h in out if not 2.0 <= f.stamp < 4.0]
    assert len(bad) == 20
    assert all(f.fix_quality == 0 and math.isnan(f.lat_deg) and not h.valid for f, h in bad)
    assert all(f.fix_quality == 4 and h.valid for f, h in good)


def test_random_outages_happen_at_the_stated_rate():
    out = _run(GnssParams(outage_rate_per_h=360.0, outage_mean_s=2.0), duration=200.0, dt=0.1, seed=3)
    frac = np.mean([f.fix_quality == 0 for f, _ in out])
    assert 0.2 < frac < 0.8  # ~20 outages of ~2 s in 200 s: 1 - 1/(1 + 0.2) ~ 0.17-0.5 with gaps


def test_same_seed_same_stream():
    a = _run(GnssParams(quality="gps"), duration=2.0, seed=7)
    b = _run(GnssParams(quality="gps"), duration=2.0, seed=7)
    assert [(f.lat_deg, h.heading) for f, h in a] == [(f.lat_deg, h.heading) for f, h in b]


def test_messages_survive_the_nmea_driver():
    """The simulator emits what the NMEA GPS-compass driver decodes (GGA + HDT)."""
    fix, hdg = _run(GnssParams(quality="rtk"), duration=0.2)[0]
    dec = nmea.decode(nmea.encode(fix, sentence="GGA") + nmea.encode(hdg))
    f2 = next(m for m in dec if isinstance(m, GnssFix))
    h2 = next(m for m in dec if isinstance(m, Heading))
    assert f2.lat_deg == pytest.approx(fix.lat_deg, abs=1e-7) and f2.lon_deg == pytest.approx(fix.lon_deg, abs=1e-7)
    assert f2.fix_quality == fix.fix_quality
    assert abs(ssa(h2.heading - hdg.heading)) < 1e-3  # HDT carries 0.01 deg


@pytest.mark.parametrize("kw, field", [(dict(quality="ppp"), "quality"), (dict(rate_hz=0.0), "rate_hz"),
                                       (dict(heading_noise_deg=-1.0), "heading_noise_deg"),
                                       (dict(outages=((5.0, 1.0),)), "outages"), (dict(sigma_m=-1.0), "sigma_m")])
def test_invalid_parameters_name_the_field(kw, field):
    with pytest.raises(ConfigError, match=field):
        GnssParams(**kw)
