"""Timing of the simulated proximity sensors (``ProximitySensors.read``).

Scene: a floor plane and nine primitive obstacles of mixed types (spheres, boxes, cylinders,
capsules) around sensors placed in a 1 m cube above the floor. Measures the median and the
99th percentile of one ``read`` (geometry, field of view, exclusion, range, noise, dropout)
for N = 17 sensors (the thesis' case 5) and N = 1000, and of the bare geometry pass.

Run: ``python benchmarks/bench_sensing.py`` (or through ``springskin bench``).
"""

from __future__ import annotations

import json
import time

import mujoco
import numpy as np

from springskin.sensing import PrimitiveDistance, ProximitySensors, SensorModel

SCENE = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 .1"/>
    <geom type="sphere" size=".15" pos="1 1 .5"/>
    <geom type="sphere" size=".2" pos="-1 1 .5"/>
    <geom type="box" size=".3 .2 .4" pos="1 -1 .4" euler="0 0 30"/>
    <geom type="box" size=".5 .2 .4" pos="0 2 .4"/>
    <geom type="box" size=".1 .1 .1" pos="1.2 0.2 .9" euler="10 20 30"/>
    <geom type="cylinder" size=".2 .5" pos="-1 -1 .5"/>
    <geom type="cylinder" size=".1 .3" pos="2 0 .3" euler="90 0 0"/>
    <geom type="capsule" size=".1 .4" pos="-2 0 .8"/>
    <geom type="capsule" size=".15 .2" pos="0 -2 .8" euler="0 90 0"/>
  </worldbody>
</mujoco>
"""


def _time(fn, calls: int, warmup: int) -> dict[str, float]:
    for _ in range(warmup):
        fn()
    samples = np.empty(calls)
    clock = time.perf_counter_ns
    for i in range(calls):
        t0 = clock()
        fn()
        samples[i] = clock() - t0
    return {
        "median_us": float(np.median(samples) / 1e3),
        "p99_us": float(np.percentile(samples, 99) / 1e3),
        "calls": calls,
    }


def bench_sensing(calls: int = 5000, seed: int = 0) -> dict[str, dict[str, float]]:
    """Time ``ProximitySensors.read`` and the geometry pass.

    Args:
        calls: timed calls for N = 17 (a tenth of them, at least 200, for N = 1000).
        seed: seed of the sensor placement.

    Returns:
        ``{case: {"median_us", "p99_us", "calls"}}`` for the cases ``read_n17``,
        ``read_n17_noise_dropout``, ``geometry_n17``, ``read_n1000`` and ``geometry_n1000``.
    """
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    seen = np.arange(model.ngeom)
    rng = np.random.default_rng(seed)
    out: dict[str, dict[str, float]] = {}
    for n in (17, 1000):
        positions = np.column_stack(
            [rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.5, n), rng.uniform(0.2, 1.2, n)]
        )
        normals = rng.normal(size=(n, 3))
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        exclude = np.zeros((n, seen.size), dtype=bool)
        k = calls if n == 17 else max(200, calls // 10)
        warm = max(100, k // 10)
        plain = ProximitySensors(model, seen, exclude, SensorModel(range=1.0))
        out[f"read_n{n}"] = _time(
            lambda s=plain, p=positions, q=normals: s.read(data, p, q), k, warm
        )
        if n == 17:
            noisy = ProximitySensors(
                model, seen, exclude, SensorModel(range=1.0, noise_std=0.005, dropout=0.01)
            )
            out["read_n17_noise_dropout"] = _time(
                lambda s=noisy, p=positions, q=normals: s.read(data, p, q), k, warm
            )
        shapes = PrimitiveDistance(model.geom_type[seen], model.geom_size[seen])
        pos = data.geom_xpos[seen].copy()
        rot = data.geom_xmat[seen].reshape(-1, 3, 3).copy()
        out[f"geometry_n{n}"] = _time(
            lambda s=shapes, p=positions, x=pos, r=rot: s(p, x, r), k, warm
        )
    return out


def main() -> None:
    """Print the timings as a table and as JSON."""
    res = bench_sensing()
    for case, r in res.items():
        print(f"{case:24s} median {r['median_us']:8.1f} us   p99 {r['p99_us']:8.1f} us")
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
