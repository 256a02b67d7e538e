"""What the skin's health checks cost per tick: SkinController.step with and without them.

Run ``python benchmarks/bench_health.py [--ticks 20000]``: the youBot with the ``base8``
skin (8 sensors, the planar task of case 1), one sensor seeing 0.6 m, the others nothing;
the median over 5 rounds of the mean step time, without the checks, with them (compiled
tick) and with the numpy reference (``jit=False``).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from springskin.control.health import HealthParams, SkinHealth
from springskin.controller import SkinController, Target


def step_us(ctl: SkinController, ticks: int) -> float:
    q = np.zeros(ctl.n)
    q[0] = 0.5
    d = np.full(ctl.N, np.inf)
    d[1] = 0.6
    v = np.tile([1.0, 0.0, 0.0], (ctl.N, 1))
    ok = np.ones(ctl.N, bool)
    age = np.zeros(ctl.N)
    target = Target(np.array([0.6, 0.5, 0.0]))
    ctl.prepare(q)
    for i in range(200):
        ctl.step(d, v, ok, target, i * 1e-3, age=age)
    rounds = []
    for r in range(5):
        t0 = time.perf_counter()
        for i in range(ticks):
            ctl.step(d, v, ok, target, (200 + r * ticks + i) * 1e-3, age=age)
        rounds.append((time.perf_counter() - t0) / ticks * 1e6)
    return statistics.median(rounds)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--ticks", type=int, default=20000)
    args = ap.parse_args()
    kw = {"skin": "base8", "task": "planar", "controller": "nsb-arctan"}
    plain = step_us(SkinController("youbot", **kw), args.ticks)
    checked = step_us(SkinController("youbot", **kw, health=True), args.ticks)
    ref = SkinController("youbot", **kw, health=True)
    ref.health_checks = SkinHealth(ref.N, HealthParams(), jit=False)
    numpy_ref = step_us(ref, args.ticks // 10)
    print(f"step without the checks:      {plain:7.1f} us")
    print(f"step with them (compiled):    {checked:7.1f} us  (+{checked - plain:.1f})")
    print(f"step with them (numpy):       {numpy_ref:7.1f} us  (+{numpy_ref - plain:.1f})")


if __name__ == "__main__":
    main()
