"""Timing of the simulated proximity sensors (``ProximitySensors.read``).

Scene: a floor plane and nine primitive obstacles of mixed types (spheres, boxes, cylinders,
capsules) around sensors placed in a 1 m cube above the floor. Measures one ``read`` (geometry,
field of view, exclusion, range, noise, dropout) for N = 17 sensors (the thesis' case 5) and
N = 1000, and the bare geometry pass (``PrimitiveDistance``), each with the compiled kernels
(``jit=True``) and with the numpy reference (``jit=False``). The two take turns every 50 calls
on the same inputs, so their ratio comes from one run under the same conditions. Every case is
warmed up first (which also loads or compiles the kernels); medians, 99th percentiles and
minima are in microseconds.

Target: the kernel's ``read`` for N = 17 at most 10 us median (30 us is the hard limit).

Run: ``python benchmarks/bench_sensing.py`` (or through ``springskin bench``).
"""

from __future__ import annotations

import json

import mujoco
import numpy as np

from springskin.bench.timing import alternate, environment, kernel_row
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

#: The cases, in order.
CASES = ("read_n17", "read_n17_noise_dropout", "geometry_n17", "read_n1000", "geometry_n1000")
#: Median targets [us] of the kernel path.
TARGETS_US: dict[str, float | None] = {
    "read_n17": 10.0,
    "read_n17_noise_dropout": None,
    "geometry_n17": None,
    "read_n1000": None,
    "geometry_n1000": None,
}


def bench_sensing(calls: int = 5000, seed: int = 0, warmup: int | None = None) -> dict:
    """Time ``ProximitySensors.read`` and the geometry pass, kernel against numpy.

    Args:
        calls: timed calls per path for N = 17 (a tenth of them, at least 200, for N = 1000).
        seed: seed of the sensor placement.
        warmup: untimed calls per path first; None: a tenth of the timed calls, at least 100.

    Returns:
        ``{case: {"kernel": s, "numpy": s, "speedup": numpy median / kernel median}}`` for the
        cases of :data:`CASES`, with s = ``{median_us, p99_us, min_us, calls, target_us,
        met}``; and ``env`` (versions and machine).
    """
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    seen = np.arange(model.ngeom)
    rng = np.random.default_rng(seed)
    out: dict = {}
    for n in (17, 1000):
        positions = np.column_stack(
            [rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.5, n), rng.uniform(0.2, 1.2, n)]
        )
        normals = rng.normal(size=(n, 3))
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        exclude = np.zeros((n, seen.size), dtype=bool)
        k = calls if n == 17 else max(200, calls // 10)
        warm = max(100, k // 10) if warmup is None else warmup
        models = {f"read_n{n}": SensorModel(range=1.0)}
        if n == 17:
            models["read_n17_noise_dropout"] = SensorModel(range=1.0, noise_std=0.005, dropout=0.01)
        for case, sm in models.items():
            fns = []
            for jit in (True, False):
                sensors = ProximitySensors(model, seen, exclude, sm, jit=jit)
                fns.append(lambda _, s=sensors, p=positions, q=normals: s.read(data, p, q))
            out[case] = kernel_row(alternate(fns, range(k), warm), TARGETS_US[case])
        pos = data.geom_xpos[seen].copy()
        rot = data.geom_xmat[seen].reshape(-1, 3, 3).copy()
        fns = []
        for jit in (True, False):
            shapes = PrimitiveDistance(model.geom_type[seen], model.geom_size[seen], jit=jit)
            fns.append(lambda _, s=shapes, p=positions, x=pos, r=rot: s(p, x, r))
        case = f"geometry_n{n}"
        out[case] = kernel_row(alternate(fns, range(k), warm), TARGETS_US[case])
    out["env"] = environment()
    return out


def main() -> None:
    """Print the timings as a table and as JSON."""
    res = bench_sensing()
    print("ProximitySensors.read and the geometry pass, median / p99 [us]")
    print(f"{'case':<24}{'kernel':>18}{'numpy':>18}{'speedup':>10}{'target':>10}  met")
    for case in CASES:
        row = res[case]
        k, r = row["kernel"], row["numpy"]
        target = "-" if k["target_us"] is None else f"{k['target_us']:.0f} us"
        met = "-" if k["met"] is None else ("yes" if k["met"] else "NO")
        print(
            f"{case:<24}{k['median_us']:>9.2f} / {k['p99_us']:>6.1f}{r['median_us']:>9.2f} / "
            f"{r['p99_us']:>6.1f}{row['speedup']:>9.1f}x{target:>10}  {met}"
        )
    print(" ".join(f"{key}={v}" for key, v in res["env"].items()))
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
