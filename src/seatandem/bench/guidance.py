"""Guidance benchmarks: the LOS update (paper Eqs 19-24) must stay cheap enough for a 100 Hz loop."""

from __future__ import annotations

from . import benchmark, median_time_us


@benchmark("los_update_us", "us", 10.0, "lower",
           "one LineOfSight.update (ALOS, 20 waypoints, 2-D position tuple)")
def los_update_us(quick: bool) -> float:
    from ..guidance.los import LineOfSight

    wps = [(10.0 * k, 0.0) for k in range(21)]
    los = LineOfSight(wps, 3.0, 5.0, law="alos", gamma=0.01)
    pos = [0.0, 1.0]
    state = {"n": 0.0}

    def call() -> None:
        state["n"] += 0.001
        if state["n"] > 190.0:
            state["n"] = 0.0
            los.reset()
        pos[0] = state["n"]
        los.update(pos, 0.05)

    return median_time_us(call, 2000 if quick else 20000, repeat=5 if quick else 9)
