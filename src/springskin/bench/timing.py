"""Timing helpers shared by the benchmarks: alternating blocks and a summary row."""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

__all__ = ["alternate", "environment", "kernel_row", "summary"]


def alternate(
    fns: Sequence[Callable[[Any], object]],
    inputs: Sequence[Any],
    warmup: int,
    block: int = 50,
    clock: Callable[[], int] = time.perf_counter_ns,
) -> list[np.ndarray]:
    """Per-call durations [ns] of each fn over ``inputs``, the fns taking turns every block.

    Every fn sees the same inputs under the same conditions (load, clock, cache state), so
    ratios between them hold within one run; blocks rather than single calls keep one fn from
    evicting the other's working set between two of its calls.

    Args:
        fns: the functions, each called as ``fn(inputs[i])``.
        inputs: one input per timed call.
        warmup: untimed calls of each fn first (cycling through ``inputs``).
        block: calls per turn.
        clock: the clock [ns]: wall-clock time, or ``time.thread_time_ns`` for the CPU time
            of the calls alone (what preemption by other processes does not add to).
    """
    n = len(inputs)
    for i in range(warmup):
        for fn in fns:
            fn(inputs[i % n])
    out = [np.empty(n, dtype=np.int64) for _ in fns]
    for start in range(0, n, block):
        for fn, ns in zip(fns, out, strict=True):
            for i in range(start, min(start + block, n)):
                x = inputs[i]
                t0 = clock()
                fn(x)
                ns[i] = clock() - t0
    return out


def summary(ns: np.ndarray, target: float | None) -> dict[str, float | int | bool | None]:
    """Median, p99 and minimum [µs] of durations in ns, and whether the median meets a target."""
    median = float(np.median(ns)) / 1e3
    return {
        "median_us": median,
        "p99_us": float(np.percentile(ns, 99)) / 1e3,
        "min_us": float(ns.min()) / 1e3,
        "calls": int(len(ns)),
        "target_us": target,
        "met": None if target is None else median <= target,
    }


def kernel_row(samples: list[np.ndarray], target: float | None) -> dict[str, Any]:
    """The row of a compiled kernel timed against its numpy reference.

    Args:
        samples: ``[kernel_ns, numpy_ns]``, as :func:`alternate` returns them.
        target: the kernel's target median [µs], or None.

    Returns:
        ``{"kernel": summary, "numpy": summary, "speedup": numpy median / kernel median}``.
    """
    kernel, ref = summary(samples[0], target), summary(samples[1], None)
    return {"kernel": kernel, "numpy": ref, "speedup": ref["median_us"] / kernel["median_us"]}


def environment() -> dict[str, Any]:
    """The machine and the library versions."""
    import matplotlib
    import mujoco
    import numpy as np

    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    try:
        import numba
    except ImportError:
        numba = None
    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
        "numba": None if numba is None else numba.__version__,
        "matplotlib": matplotlib.__version__,
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "load_average": list(load),
        "platform": platform.platform(),
    }
