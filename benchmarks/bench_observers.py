"""Time the closing-speed observers, the latency margin and the NSB step's options, per call.

``springskin bench`` has no rows for the two options of the springs nor for the pose task,
the joint weights or the closing springs in the NSB step; this script times
:meth:`ClosingSpeed.apply <springskin.control.closing.ClosingSpeed.apply>`,
:meth:`LatencyMargin.apply <springskin.control.latency.LatencyMargin.apply>` and the
``nsb-linear`` step (position task; pose task; pose task with joint weights, the escape and
the closing springs) on both backends for N sensors and the youBot's n = 8 joints, each
backend timed on its own (taking turns with the numpy reference, far slower where it loops in
Python, would leave the kernel's caches cold and time that instead), and writes
``OUT/bench.json`` in the layout that ``compare_bench.py`` reads::

    PYTHONPATH=OLD/src python benchmarks/bench_observers.py --out runs/obs/old1
    PYTHONPATH=NEW/src python benchmarks/bench_observers.py --out runs/obs/new1
    python benchmarks/compare_bench.py runs/obs/old1 -- runs/obs/new1

Inputs: a third of the sensors see nothing (inf, zero direction), the others approach at up
to 1 m/s while the sensors move; the ages are those of a 60 Hz sensor with 20 ms latency.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from springskin.bench.controller import _limits, _tick
from springskin.bench.timing import alternate, summary
from springskin.control import TickInput, make_controller
from springskin.control.closing import ClosingSpeed
from springskin.control.latency import LatencyMargin

N_JOINTS = 8
DT = 0.001


def _ticks(rng: np.random.Generator, N: int, count: int) -> list[TickInput]:
    n = N_JOINTS
    d0 = rng.uniform(0.2, 2.0, N)
    speed = rng.uniform(-1.0, 1.0, N)
    none = rng.random(N) < 1 / 3
    drift = rng.normal(0.0, 0.3, (N, 3))
    direction = rng.normal(size=(N, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    direction[none] = 0.0
    base = TickInput(
        q=np.zeros(n),
        sensor_pos=np.zeros((N, 3)),
        sensor_jac=rng.normal(size=(N, 3, n)) * 0.3,
        distance=d0,
        direction=direction,
        valid=np.ones(N, dtype=bool),
        rest_length=np.full(N, 0.5),
        threshold=np.full(N, 0.3),
        enabled=np.ones(N, dtype=bool),
        x=np.zeros(3),
        R=np.eye(3),
        jac_g=np.zeros((6, n)),
        x_d=np.zeros(3),
        R_d=np.eye(3),
        xdot_d=np.zeros(6),
    )
    out = []
    for i in range(count):
        distance = d0 - speed * DT * i + rng.normal(0.0, 0.002, N)
        distance[none] = np.inf
        out.append(replace(base, distance=distance, sensor_pos=drift * DT * i, t=DT * i))
    return out


#: The NSB steps timed: label -> make_controller keywords.
NSB_CASES = {
    "position": {},
    "pose": {"task": "pose"},
    "pose+weights+escape+closing": {
        "task": "pose",
        "joint_weights": [4.0, 4.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        "escape_gain": 1.0,
        "closing_gain": 0.5,
    },
}


def bench(Ns: tuple[int, ...] = (17, 100, 1000), ticks: int = 5000, warmup: int = 500) -> dict:
    """``{"closing": {N: {"kernel": stats, "numpy": stats}}, "latency": {...}, "nsb/...": ...}``."""
    rng = np.random.default_rng(0)
    out: dict = {"closing": {}, "latency": {}} | {f"nsb/{c}": {} for c in NSB_CASES}
    for N in Ns:
        pool = [_tick(rng, N, "active") for _ in range(64)]
        for i, tick in enumerate(pool):
            tick.t = DT * i
            tick.R_d = _rotation(rng.normal(size=3), 0.3)
        steps = [pool[i % len(pool)] for i in range(ticks)]
        for label, kw in NSB_CASES.items():
            fns = [
                make_controller(
                    "nsb-linear", n=N_JOINTS, limits=_limits(), dt=DT, jit=jit, **kw
                ).step
                for jit in (True, False)
            ]
            k, r = _each(fns, steps, warmup)
            out[f"nsb/{label}"][N] = {"kernel": summary(k, None), "numpy": summary(r, None)}
        inputs = _ticks(rng, N, ticks)
        obs = [ClosingSpeed(0.5, 10.0, DT, jit=jit) for jit in (True, False)]
        fns = [o.apply for o in obs]
        k, r = _each(fns, inputs, warmup)
        out["closing"][N] = {"kernel": summary(k, None), "numpy": summary(r, None)}
        qdot = rng.normal(size=N_JOINTS)
        age = rng.uniform(0.02, 0.02 + 1 / 60, N)
        margins = [LatencyMargin(0.3, 0.5, jit=jit) for jit in (True, False)]

        def call(m: LatencyMargin, qdot=qdot, age=age):
            return lambda x: m.apply(
                x.threshold, x.rest_length, x.direction, x.sensor_jac, qdot, age, x.valid
            )

        k, r = _each([call(m) for m in margins], inputs, warmup)
        out["latency"][N] = {"kernel": summary(k, None), "numpy": summary(r, None)}
    return out


def _each(fns: list, inputs: list, warmup: int) -> list[np.ndarray]:
    """Per-call durations [ns] of each fn, timed one after the other (not taking turns)."""
    return [alternate([fn], inputs, warmup)[0] for fn in fns]


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def main() -> None:
    """Time both and write OUT/bench.json."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/bench-observers"))
    parser.add_argument("--ticks", type=int, default=5000)
    args = parser.parse_args()
    res = bench(ticks=args.ticks)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench.json").write_text(json.dumps(res, indent=1))
    for part, rows in res.items():
        for N, row in rows.items():
            k, r = row["kernel"]["median_us"], row["numpy"]["median_us"]
            print(f"{part:<34} N = {N:>4}: kernel {k:8.2f} µs, numpy {r:9.2f} µs")


if __name__ == "__main__":
    main()
