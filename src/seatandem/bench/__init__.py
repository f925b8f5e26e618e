"""The benchmark suite behind `seatandem bench`.

Each module of this package registers its benchmarks with `@benchmark`; they are found
automatically. A benchmark is a function ``f(quick: bool) -> float`` returning the measured
value in its unit; ``quick=True`` must run in about a second (CI runs it only to keep the
benchmarks working, never as a timing check). Timing uses medians over repeats, because the
machines are noisy.
"""

from __future__ import annotations

import importlib
import pkgutil
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Benchmark:
    name: str
    unit: str
    target: float
    better: str  # "lower" or "higher"
    func: Callable[[bool], float]
    description: str = ""

    def met(self, value: float) -> bool:
        if value != value:  # NaN
            return False
        return value <= self.target if self.better == "lower" else value >= self.target


REGISTRY: dict[str, Benchmark] = {}
IMPORT_ERRORS: dict[str, str] = {}  # bench module -> the error that kept it from loading


def benchmark(name: str, unit: str, target: float, better: str = "lower", description: str = ""):
    """Register ``f(quick) -> value`` as benchmark `name` with its target."""
    if better not in ("lower", "higher"):
        raise ValueError(f"better must be 'lower' or 'higher', got {better!r}")

    def deco(func: Callable[[bool], float]) -> Callable[[bool], float]:
        if name in REGISTRY:
            raise ValueError(f"benchmark {name!r} registered twice")
        REGISTRY[name] = Benchmark(name, unit, target, better, func, description or (func.__doc__ or "").strip())
        return func

    return deco


def discover() -> dict[str, Benchmark]:
    for info in pkgutil.iter_modules(__path__):
        if not info.name.startswith("_"):
            try:
                importlib.import_module(f"{__name__}.{info.name}")
            except Exception as exc:  # reported by `seatandem bench`; the other benchmarks still run
                IMPORT_ERRORS[info.name] = f"{type(exc).__name__}: {exc}"
    return REGISTRY


def median_time_us(fn: Callable[[], object], number: int, repeat: int = 7) -> float:
    """Median over `repeat` runs of the mean time of `number` calls of `fn` [us]."""
    fn()  # warm-up (JIT compilation, caches)
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - t0) / number * 1e6)
    return statistics.median(samples)
