"""Benchmarks of the co-operative mission (issue 6): speed and memory of the default scenario.

- ``mission_realtime_factor``: simulated seconds per wall-clock second of the default scenario
  (pyhajarvi) with every sensor at its native rate (LiDAR 50 telegrams/s x 1101 rays x 3 echoes,
  sonar every ping, GNSS 10 Hz, USBL 1 Hz, depth/AHRS 10 Hz), both vehicle models and both stacks;
  no MCAP, no figures (the campaign path). Median of 3 runs of the first ``SIM_S`` seconds
  (numba compilation excluded).
- ``mission_peak_rss_mb``: peak resident memory of a process that runs the whole default
  mission with the MCAP log, measured in a fresh subprocess (ru_maxrss).
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time

from . import benchmark

SIM_S = 40.0


def _rtf(sim_s: float) -> float:
    from ..sim.runner import MissionRunner
    from ..sim.scenario import load_scenario

    sc = load_scenario("pyhajarvi")
    r = MissionRunner(sc, 0, record=False)
    r.step()  # warm-up (JIT caches, first sensor samples)
    n = int(round(sim_s / r.dt))
    t0 = time.perf_counter()
    for _ in range(n):
        if r.done:
            break
        r.step()
    wall = time.perf_counter() - t0
    return (r.t - r.dt) / wall


@benchmark("mission_realtime_factor", "x", 50.0, better="higher",
           description="sim s per wall s, default mission, every sensor at native rate (median of 3)")
def mission_realtime_factor(quick: bool) -> float:
    if quick:
        return _rtf(1.0)
    return statistics.median(_rtf(SIM_S) for _ in range(3))


_CHILD = r"""
import resource, sys, tempfile, os
from seatandem.sim.scenario import load_scenario
from seatandem.sim.runner import MissionRunner
from seatandem.io.mcap_log import McapLogger
sc = load_scenario("pyhajarvi")
d = tempfile.mkdtemp()
log = McapLogger(os.path.join(d, "m.mcap"))
r = MissionRunner(sc, 0, logger=log)
limit = float(sys.argv[1])
while not r.done and r.t < limit:
    r.step()
r.result()
log.close()
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
"""


@benchmark("mission_peak_rss_mb", "MB", 500.0, better="lower",
           description="peak RSS of a process running the whole default mission with the MCAP log")
def mission_peak_rss_mb(quick: bool) -> float:
    limit = 2.0 if quick else 1e9
    out = subprocess.run([sys.executable, "-c", _CHILD, str(limit)], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])
