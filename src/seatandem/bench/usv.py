"""Benchmarks of the USV model (issue 2): one boat and a batch of 10 000 boats, fused RK4."""

from __future__ import annotations

import time

from . import benchmark, median_time_us


@benchmark("usv_step_us", "us/step", 10.0, "lower")
def usv_step_us(quick: bool) -> float:
    """One boat, one RK4 step of hull + both waterjets (Table 2 lookups, dead time), via Usv.step."""
    from ..vehicles.environment import Current, Wind
    from ..vehicles.usv import Usv

    boat = Usv(dt=0.05, current=Current(0.2, 180.0), wind=Wind(6.0, 225.0))
    boat.reset(u=2.0, joy_u=800.0)
    return median_time_us(lambda: boat.step(800.0, 120.0), number=200 if quick else 5000,
                          repeat=3 if quick else 7)


@benchmark("usv_batch_steps_per_s", "boat-steps/s", 5e6, "higher")
def usv_batch_steps_per_s(quick: bool) -> float:
    """10 000 boats stepped together on one core (structure-of-arrays numba kernel)."""
    from ..vehicles.environment import Current, Wind
    from ..vehicles.usv import Usv

    n = 1000 if quick else 10_000
    boats = Usv(dt=0.05, batch=n, current=Current(0.2, 180.0), wind=Wind(6.0, 225.0))
    boats.reset(u=2.0, joy_u=800.0)
    boats.step(800.0, 120.0)
    rates = []
    for _ in range(3 if quick else 7):
        steps = 5 if quick else 40
        t0 = time.perf_counter()
        for _ in range(steps):
            boats.step(800.0, 120.0)
        rates.append(n * steps / (time.perf_counter() - t0))
    rates.sort()
    return rates[len(rates) // 2]
