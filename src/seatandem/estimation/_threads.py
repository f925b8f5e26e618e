"""Run the estimators with single-threaded BLAS (a context manager, restored on exit).

The fits make thousands of small BLAS/LAPACK calls (12 000 x 3 products, 3 x 3 matrix
exponentials). On a shared two-core machine a multi-threaded OpenBLAS spends most of its time
waking and waiting for its helper threads: measured here, one identification took 18 s with the
default threads and 0.8 s with one. `threadpoolctl` is not a dependency, so this calls OpenBLAS's
own `*_set_num_threads` entry points (numpy and scipy each bundle one) through ctypes, for the
duration of the block only. Anything unexpected (no OpenBLAS, another BLAS) makes it a no-op.
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Iterator

_SET = ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads", "openblas_set_num_threads64_",
        "openblas_set_num_threads")
_GET = ("scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads", "openblas_get_num_threads64_",
        "openblas_get_num_threads")


def _openblas_libs() -> list[tuple]:
    out = []
    try:
        with open("/proc/self/maps") as f:
            paths = {line.split()[-1] for line in f
                     if "openblas" in line.split()[-1].rsplit("/", 1)[-1] and ".so" in line.split()[-1]}
    except OSError:
        return out
    for p in sorted(paths):
        try:
            lib = ctypes.CDLL(p)
        except OSError:
            continue
        get = next((getattr(lib, n) for n in _GET if hasattr(lib, n)), None)
        set_ = next((getattr(lib, n) for n in _SET if hasattr(lib, n)), None)
        if get is not None and set_ is not None:
            get.restype = ctypes.c_int
            set_.argtypes = [ctypes.c_int]
            out.append((get, set_))
    return out


@contextlib.contextmanager
def single_thread_blas() -> Iterator[None]:
    """Limit the loaded OpenBLAS libraries to one thread inside the block."""
    import numpy  # noqa: F401  (make sure the libraries are loaded)
    import scipy.linalg  # noqa: F401

    saved = []
    try:
        for get, set_ in _openblas_libs():
            try:
                n = int(get())
                set_(1)
                saved.append((set_, n))
            except Exception:  # pragma: no cover - a foreign BLAS: leave it alone
                continue
    except Exception:  # pragma: no cover
        saved = []
    try:
        yield
    finally:
        for set_, n in saved:
            with contextlib.suppress(Exception):
                set_(n)
