"""Issue 6 Must-show: every built-in scenario ends with its expected outcome for seeds 0-19.

100 whole missions (every sensor at its native rate) on a pool of two processes, the campaign's
fast path (no recording, no log); a target_reached run must also locate the target within 1 m.
"""

from __future__ import annotations

import multiprocessing as mp
from concurrent.futures import ProcessPoolExecutor

from seatandem.sim.scenario import builtin_names

SEEDS = range(20)


def _one(job):
    from seatandem.sim.runner import run_mission
    from seatandem.sim.scenario import load_scenario

    name, seed = job
    sc = load_scenario(name)
    s = run_mission(sc, seed, record=False).summary
    return name, seed, sc.expect.outcome, s["outcome"], s["target_error_m"]


def test_every_builtin_scenario_ends_with_its_expected_outcome_for_seeds_0_to_19():
    names = builtin_names()
    assert {"pyhajarvi", "harbour-obstacles", "no-target", "strong-current", "lawnmower"} <= set(names)
    jobs = [(n, s) for n in names for s in SEEDS]
    with ProcessPoolExecutor(2, mp_context=mp.get_context("spawn")) as ex:
        results = list(ex.map(_one, jobs))
    bad = [(n, s, want, got) for n, s, want, got, _ in results if got != want]
    far = [(n, s, round(err, 2)) for n, s, want, got, err in results if got == "target_reached" and not err <= 1.0]
    print(f"{len(results) - len(bad) - len(far)}/{len(results)} missions as expected")
    assert not bad, f"unexpected outcomes (scenario, seed, expected, got): {bad}"
    assert not far, f"target located more than 1 m off (scenario, seed, error m): {far}"
