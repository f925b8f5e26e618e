"""Benchmarks of the AUV model (issue 4): one 6-DOF RK4 step with the ArduSub mixing, the T200
curve and the thrust allocation, and the batch throughput of the same fused kernel."""

from __future__ import annotations

from . import benchmark, median_time_us


def _auv(batch=None):
    from ..vehicles.auv import Auv, AuvParams

    auv = Auv(AuvParams.bluerov2(), dt=0.05, batch=batch)
    auv.reset(down=1.5, psi=0.3, nu_r=(0.4, 0.02, 0.01, 0.0, 0.01, 0.05))
    return auv


@benchmark("auv_step_us", "us", 50, "lower")
def bench_auv_step(quick: bool) -> float:
    """One 6-DOF RK4 step of one BlueROV2 from RC PWMs (ArduSub mixing, T200 curve, allocation B)."""
    auv = _auv()
    return median_time_us(lambda: auv.step_rc(1447.0, 1530.0, 1570.0, 1500.0), 200 if quick else 5000,
                          3 if quick else 7)


@benchmark("auv_batch_steps_per_s", "steps/s", 1e6, "higher")
def bench_auv_batch(quick: bool) -> float:
    """Vehicle-steps per second of a 10 000-vehicle batch (the same fused kernel, one core)."""
    import numpy as np

    n = 1000 if quick else 10000
    auv = _auv(batch=n)
    ch4 = np.linspace(1400.0, 1600.0, n)
    us = median_time_us(lambda: auv.step_rc(1447.0, ch4, 1570.0, 1500.0), 3 if quick else 20, 3 if quick else 7)
    return n / (us * 1e-6)
