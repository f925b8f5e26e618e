"""Benchmarks of the AUV navigation (issue 5): the filter's update cost and the navigation quality.

- ``ekf_update_us``: one USBL fix fused by `navigation.ekf.AuvPositionFilter.on_usbl` in steady
  state, measured at its MEASUREMENT time 0.45 s in the past (the scenario's delays: 0.1 s
  device output + 0.3 s link + the travel time), so each update includes restoring the history
  and re-propagating about five 10 Hz steps with their heading and depth updates. Target
  <= 50 us (issue 5). Median over the timed updates.
- ``ekf_step_us``: one 10 Hz step (prediction, heading and depth updates, the Odometry out).
- ``nav_ekf_over_usbl``: pooled filter RMSE / raw USBL RMSE over seeds 0-9 of the paper AUV
  test (`sim.nav_scenario`), target <= 0.5 (issue 5 "Must show"); quick: seeds 0-1.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from . import benchmark


def _warm_filter():
    from ..messages import Attitude, Depth, Odometry, RcCommand
    from ..navigation.ekf import AuvPositionFilter

    f = AuvPositionFilter()
    rng = np.random.default_rng(0)
    cov = np.full((6, 6), np.nan)
    cov[:3, :3] = np.diag([0.5, 0.5, 0.0004])
    state = {"t": 0.0, "n": 20.0, "e": -20.0, "k": 0}

    def tick():
        t = state["t"]
        state["n"] += 0.05 * math.cos(0.3)
        state["e"] += 0.05 * math.sin(0.3)
        f.on_command(RcCommand(t, "auv", ch5_pwm_us=1650))
        f.on_attitude(Attitude(t, "auv", 0.0, 0.0, 0.3 + 0.01 * rng.standard_normal(), r=0.0))
        f.on_depth(Depth(t, "auv", 1.5 + 0.01 * rng.standard_normal()))
        t0 = time.perf_counter()
        f.step(t)
        dt_us = (time.perf_counter() - t0) * 1e6
        state["t"] = t + 0.1
        state["k"] += 1
        return dt_us

    def fix(age: float = 0.45):
        t = state["t"] - 0.1 - age
        return Odometry(t, "ned", state["n"] + 0.7 * rng.standard_normal(), state["e"] + 0.7 * rng.standard_normal(),
                        1.5, covariance=cov)

    f.on_usbl(fix(0.0))
    tick()
    f.on_usbl(Odometry(state["t"], "ned", state["n"], state["e"], 1.5, covariance=cov))
    for _ in range(200):
        tick()
        if state["k"] % 10 == 0:
            f.on_usbl(fix())
    return f, tick, fix


@benchmark("ekf_update_us", "us", 50.0, "lower",
           "one delayed USBL fix fused at its measurement time (history re-propagation included)")
def bench_ekf_update(quick: bool) -> float:
    f, tick, fix = _warm_filter()
    n = 50 if quick else 600
    samples = []
    for _ in range(n):
        for _ in range(10):
            tick()
        m = fix()
        t0 = time.perf_counter()
        f.on_usbl(m)
        samples.append((time.perf_counter() - t0) * 1e6)
    return statistics.median(samples)


@benchmark("ekf_step_us", "us", 50.0, "lower", "one 10 Hz filter step with heading and depth updates")
def bench_ekf_step(quick: bool) -> float:
    f, tick, fix = _warm_filter()
    n = 200 if quick else 3000
    samples = []
    for k in range(n):
        samples.append(tick())
        if k % 10 == 0:
            f.on_usbl(fix())
    return statistics.median(samples)


@benchmark("nav_ekf_over_usbl", "ratio", 0.5, "lower",
           "pooled EKF / raw USBL horizontal RMSE, paper AUV test, seeds 0-9")
def bench_nav_ratio(quick: bool) -> float:
    from ..cli.navigate import pooled
    from ..sim.nav_scenario import load_scenario, run_scenario

    cfg = load_scenario(None)
    seeds = range(2) if quick else range(10)
    return pooled([run_scenario(cfg, s, effects=False) for s in seeds])["ratio"]
