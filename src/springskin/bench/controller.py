"""Time one controller step for the youBot's n = 8 joints and N sensors.

Run as a script (``python benchmarks/bench_controller.py``) or call :func:`bench_controller`.

Each tick is drawn from a pool of 64 pre-built inputs (so the controller cannot profit from
seeing the same arrays twice). In the ``active`` scenario about a fifth of the springs are
compressed and the margin sits inside the linear ramp, so every stage of the control law runs
(spring task, both behaviours, blending, limits). In ``idle`` nothing is within range.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from springskin.bench.timing import alternate, kernel_row
from springskin.control import Limits, TickInput, make_controller

N_JOINTS = 8
CONTROLLERS = ("nsb-linear", "nsb-arctan", "apf")


def _limits() -> Limits:
    q_max = np.array([np.inf, np.inf, np.inf, 2.95, 1.57, 2.55, 1.78, 2.88])
    return Limits(np.full(N_JOINTS, 1.0), -q_max, q_max)


def _tick(rng: np.random.Generator, N: int, scenario: str) -> TickInput:
    n = N_JOINTS
    rest = np.full(N, 0.5)
    if scenario == "active":
        distance = rng.uniform(0.1, 2.5, N)
        distance[rng.random(N) < 0.3] = np.inf
        distance[0] = rng.uniform(0.15, 0.45)  # at least one spring compressed
        # the closest sensor's threshold inside the ramp: 0 < lambda < 1
        threshold = np.full(N, float(np.min(distance)) + rng.uniform(-0.05, 0.05))
    elif scenario == "idle":
        distance = np.full(N, np.inf)
        threshold = np.full(N, 0.4)
    else:
        raise ValueError(f"unknown scenario {scenario!r}; valid: active, idle")
    direction = rng.normal(size=(N, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    q = rng.uniform(-0.5, 0.5, n)
    return TickInput(
        q=q,
        sensor_pos=rng.normal(size=(N, 3)),
        sensor_jac=rng.normal(size=(N, 3, n)) * 0.3,
        distance=distance,
        direction=direction,
        valid=np.ones(N, dtype=bool),
        rest_length=rest,
        threshold=threshold,
        enabled=np.ones(N, dtype=bool),
        x=rng.normal(size=3),
        R=np.eye(3),
        jac_g=rng.normal(size=(6, n)) * 0.4,
        x_d=rng.normal(size=3),
        R_d=np.eye(3),
        xdot_d=rng.normal(size=6) * 0.1,
    )


def reference_op_us(repeats: int = 20000) -> float:
    """Median time of one small numpy ufunc call [µs], to compare machines."""
    a = np.ones(N_JOINTS)
    clock = time.perf_counter_ns
    samples = np.empty(repeats)
    for i in range(repeats):
        t0 = clock()
        np.add(a, a)
        samples[i] = clock() - t0
    return float(np.median(samples)) / 1000.0


def bench_controller(
    Ns: tuple[int, ...] = (8, 17, 100, 1000),
    ticks: int = 5000,
    *,
    controllers: tuple[str, ...] = CONTROLLERS,
    scenario: str = "active",
    warmup: int = 500,
    seed: int = 0,
) -> dict:
    """Time controller steps.

    Args:
        Ns: sensor counts N to time.
        ticks: timed steps per controller and N.
        controllers: registry names.
        scenario: ``active`` (springs compressed, 0 < lambda < 1) or ``idle``.
        warmup: untimed steps first.
        seed: seed of the random inputs.

    Returns:
        ``{"n": 8, "scenario": ..., "ticks": ..., "reference_op_us": ...,
        "results": {controller: {N: {"median_us", "p99_us", "mean_us"}}}}``.
    """
    rng = np.random.default_rng(seed)
    results: dict[str, dict[int, dict[str, float]]] = {}
    for name in controllers:
        results[name] = {}
        for N in Ns:
            inputs = [_tick(rng, N, scenario) for _ in range(64)]
            ctrl = make_controller(name, n=N_JOINTS, limits=_limits(), dt=0.001)
            pool = [inputs[i % len(inputs)] for i in range(ticks)]
            us = alternate([ctrl.step], pool, warmup)[0] / 1000.0
            results[name][N] = {
                "median_us": float(np.median(us)),
                "p99_us": float(np.percentile(us, 99)),
                "mean_us": float(us.mean()),
            }
    return {
        "n": N_JOINTS,
        "scenario": scenario,
        "ticks": ticks,
        "reference_op_us": reference_op_us(),
        "results": results,
        "kernel_vs_numpy": kernel_vs_numpy(Ns, ticks, scenario=scenario, warmup=warmup),
    }


def kernel_vs_numpy(
    Ns: tuple[int, ...] = (8, 17, 100, 1000),
    ticks: int = 5000,
    *,
    name: str = "nsb-linear",
    scenario: str = "active",
    warmup: int = 500,
    seed: int = 1,
) -> dict[int, dict]:
    """The compiled step against the numpy reference, taking turns on the same inputs.

    Returns:
        ``{N: {"kernel": stats, "numpy": stats, "speedup": numpy / kernel median}}``.
    """
    rng = np.random.default_rng(seed)
    out: dict[int, dict] = {}
    for N in Ns:
        pool = [_tick(rng, N, scenario) for _ in range(64)]
        inputs = [pool[i % len(pool)] for i in range(ticks)]
        fast, ref = (
            make_controller(name, n=N_JOINTS, limits=_limits(), dt=0.001, jit=jit).step
            for jit in (True, False)
        )
        out[N] = kernel_row(alternate([fast, ref], inputs, warmup), None)
    return out


def main() -> None:
    """Print the timings as a table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=5000)
    parser.add_argument("--scenario", choices=("active", "idle"), default="active")
    parser.add_argument("--N", type=int, nargs="+", default=[8, 17, 100, 1000])
    args = parser.parse_args()
    report = bench_controller(tuple(args.N), args.ticks, scenario=args.scenario)
    print(
        f"controller step, n = {report['n']}, scenario {report['scenario']}, "
        f"{report['ticks']} ticks; one small numpy call takes {report['reference_op_us']:.2f} us"
    )
    print(f"{'controller':<12} {'N':>5} {'median us':>10} {'p99 us':>8}")
    for name, rows in report["results"].items():
        for N, row in rows.items():
            print(f"{name:<12} {N:>5} {row['median_us']:>10.1f} {row['p99_us']:>8.1f}")
    print("nsb-linear, compiled kernel against the numpy reference (taking turns), median us")
    for N, row in report["kernel_vs_numpy"].items():
        k, r = row["kernel"]["median_us"], row["numpy"]["median_us"]
        print(f"{N:>5} kernel {k:8.1f} numpy {r:8.1f} speedup {row['speedup']:5.1f}x")


if __name__ == "__main__":
    main()
