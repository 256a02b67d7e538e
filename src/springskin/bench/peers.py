"""Time ``qp-damper`` beside ``nsb-linear``, and mink, in one run.

Run as a script (``python benchmarks/bench_peers.py [--no-mink]``) or call :func:`bench_peers`.
Three comparisons, every one a median and a p99 [µs] after a warm-up:

1. **Controller step** on one stream of synthetic youBot ticks (n = 8; the ``active`` inputs of
   :mod:`springskin.bench.controller`: springs compressed, path far off so the speed limits
   bind), N = 17 and 100 sensors: ``nsb-linear``, ``qp-damper`` (DAQP's own API) and
   ``qp-damper`` through ``qpsolvers``. The controllers take turns in rounds on the same
   inputs, so a change of machine load touches all alike.
2. **Controller step in the loop**: the ``ctrl_us`` the simulator records in a kinematic run
   of case 1 (base sensors, N = 8; the damper active for part of the run).
3. **Full tick against mink** (``peers=True``): springskin's kinematics + simulated sensing +
   controller on case 1's world with the robot 0.55 m from the sphere
   (:func:`springskin.bench.full.bench_full_tick`), and mink's ``solve_ik`` +
   ``integrate_inplace`` on the same world (:func:`springskin.bench.mink.bench_mink`), once from the
   path's start (the collision limit idle) and once from the same pose near the sphere (the
   limit live). mink computes forward kinematics, Jacobians and exact geometry distances
   itself, so its step compares with springskin's full tick, not with the controller step.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import numpy as np

from springskin.bench.controller import N_JOINTS, _limits, _tick
from springskin.bench.mink import bench_mink
from springskin.control import make_controller
from springskin.errors import SpringskinError

#: The controllers of the step comparison: label -> (registry name, extra parameters).
STEP_CONTROLLERS: dict[str, tuple[str, dict[str, Any]]] = {
    "nsb-linear": ("nsb-linear", {}),
    "qp-damper": ("qp-damper", {}),
    "qp-damper/qpsolvers": ("qp-damper", {"via_qpsolvers": True}),
}
#: Case 1's robot 0.55 m from the sphere (as in the full-tick benchmark), and the path time
#: at which the path passes there.
NEAR_SPHERE_Q = (2.0, 2.2, 0.9, 0.0, 1.4, 1.0, 0.5, 0.0)
NEAR_SPHERE_T = 9.37


def _stats(us: np.ndarray) -> dict[str, float]:
    return {
        "median_us": float(np.median(us)),
        "p99_us": float(np.percentile(us, 99)),
        "mean_us": float(np.mean(us)),
    }


def _ratio(a: dict[str, float], b: dict[str, float]) -> dict[str, float]:
    return {
        "median": a["median_us"] / b["median_us"],
        "p99": a["p99_us"] / b["p99_us"],
    }


def bench_steps(
    Ns: tuple[int, ...] = (17, 100),
    ticks: int = 5000,
    *,
    warmup: int = 500,
    rounds: int = 5,
    seed: int = 0,
) -> dict[str, Any]:
    """Controller steps of :data:`STEP_CONTROLLERS` on one input stream per N."""
    rng = np.random.default_rng(seed)
    per_round = max(1, ticks // rounds)
    clock = time.perf_counter_ns
    out: dict[str, Any] = {}
    for N in Ns:
        inputs = [_tick(rng, N, "active") for _ in range(64)]
        ctrls = {
            label: make_controller(name, n=N_JOINTS, limits=_limits(), dt=0.001, **extra)
            for label, (name, extra) in STEP_CONTROLLERS.items()
        }
        for ctrl in ctrls.values():
            for i in range(warmup):
                ctrl.step(inputs[i % 64])
        samples = {label: [] for label in ctrls}
        for r in range(rounds):
            for label, ctrl in ctrls.items():
                step = ctrl.step
                ns = np.empty(per_round)
                for i in range(per_round):
                    inp = inputs[(r * per_round + i) % 64]
                    t0 = clock()
                    step(inp)
                    ns[i] = clock() - t0
                samples[label].append(ns / 1000.0)
        rows = {label: _stats(np.concatenate(s)) for label, s in samples.items()}
        lams = [ctrls["qp-damper"].step(inp).diagnostics for inp in inputs]
        rows["qp-damper"]["damper_active_fraction"] = float(np.mean([d.lam for d in lams]))
        rows["qp-damper"]["limited_fraction"] = float(
            np.mean([d.limited is not None for d in lams])
        )
        rows["ratio qp-damper / nsb-linear"] = _ratio(rows["qp-damper"], rows["nsb-linear"])
        rows["ratio qpsolvers / daqp API"] = _ratio(rows["qp-damper/qpsolvers"], rows["qp-damper"])
        out[str(N)] = rows
    return out


def bench_in_loop(duration: float = 10.0) -> dict[str, Any]:
    """The controller step as the simulator records it, case 1 in kinematic mode."""
    from springskin.sim.runner import simulate
    from springskin.sim.scenario import resolve_scenario

    scn = resolve_scenario("case1")
    out: dict[str, Any] = {}
    for name in ("nsb-linear", "qp-damper"):
        rec = simulate(scn, controller=name, kinematic=True, duration=duration)
        run = rec.robots[0]
        row = _stats(run.rec["ctrl_us"][100:])
        row["damper_or_avoidance_fraction"] = float(np.mean(run.rec["lam"] > 0))
        out[name] = row
    out["ratio qp-damper / nsb-linear"] = _ratio(out["qp-damper"], out["nsb-linear"])
    return out


def bench_against_mink(ticks: int = 2000, warmup: int = 200, rounds: int = 3) -> dict[str, Any]:
    """The full tick of springskin (N = 8 and 17) and mink's step on case 1's world.

    The two take turns: ``rounds`` times springskin's full ticks then mink's steps, each round
    ``ticks / rounds`` timed ticks, so that a change of machine load touches both. Reported:
    the medians of each round's medians, and each ratio as the median of the rounds' ratios.
    """
    from springskin.bench.full import bench_full_tick

    per = max(1, ticks // rounds)
    names = ("nsb-linear", "qp-damper")
    fulls, starts, nears = [], [], []
    for _ in range(rounds):
        fulls.append(bench_full_tick(Ns=(8, 17), controllers=names, ticks=per, warmup=warmup))
        try:
            starts.append(bench_mink("case1", per, warmup=warmup))
            nears.append(
                bench_mink("case1", per, warmup=warmup, initial_q=NEAR_SPHERE_Q, t0=NEAR_SPHERE_T)
            )
        except SpringskinError as err:
            starts = nears = []
            mink_error = str(err)
    out: dict[str, Any] = {
        "rounds": rounds,
        "springskin_full_tick": {
            name: {str(N): _median_rows([f[name][N] for f in fulls]) for N in (8, 17)}
            for name in names
        },
    }
    if not nears:
        out["mink"] = {"error": mink_error}
        return out
    out["mink_path_start"] = _median_rows(starts)
    out["mink_near_sphere"] = _median_rows(nears)
    for name in names:
        for N in (8, 17):
            ratios = [_ratio(m, f[name][N]) for m, f in zip(nears, fulls, strict=True)]
            out[f"ratio mink near sphere / springskin {name} full tick N={N}"] = {
                key: float(np.median([r[key] for r in ratios])) for key in ("median", "p99")
            }
    return out


def _median_rows(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per numeric key, the median over rounds of the rounds' statistics (others: round 1's)."""
    out = {}
    for key, first in rows[0].items():
        numeric = isinstance(first, (int, float)) and not isinstance(first, bool)
        out[key] = float(np.median([r[key] for r in rows])) if numeric else first
    return out


def bench_peers(
    peers: bool = True,
    *,
    ticks: int = 5000,
    Ns: tuple[int, ...] = (17, 100),
    mink_ticks: int = 2000,
    loop_seconds: float = 10.0,
) -> dict[str, Any]:
    """Time qp-damper against nsb-linear and, with ``peers``, against mink, in one run.

    Args:
        peers: also run the full tick and mink on case 1's world (mink optional: when it is
            missing, ``"mink": {"error": ...}`` says so).
        ticks: timed controller steps per controller and N.
        Ns: sensor counts of the step comparison.
        mink_ticks: timed ticks of the full-tick and mink comparison.
        loop_seconds: simulated time of the in-loop comparison (0 to skip).

    Returns:
        ``{"step": {N: {controller: stats, ratios}}, "in_loop": ..., "against_mink": ...}``;
        stats are ``median_us``, ``p99_us``, ``mean_us``.
    """
    res: dict[str, Any] = {"n": N_JOINTS, "step": bench_steps(Ns, ticks)}
    if loop_seconds > 0:
        res["in_loop"] = bench_in_loop(loop_seconds)
    if peers:
        res["against_mink"] = bench_against_mink(mink_ticks)
    return res


def _print(res: dict[str, Any]) -> None:
    print(f"controller step, n = {res['n']} (active inputs), median / p99 [us]")
    for N, rows in res["step"].items():
        for label, row in rows.items():
            if label.startswith("ratio"):
                print(f"  N={N:>4} {label:<30} {row['median']:8.2f} {row['p99']:8.2f}")
            else:
                print(f"  N={N:>4} {label:<30} {row['median_us']:8.1f} {row['p99_us']:8.1f}")
    if "in_loop" in res:
        print("controller step in a case 1 run (kinematic), median / p99 [us]")
        for label, row in res["in_loop"].items():
            if label.startswith("ratio"):
                print(f"  {label:<35} {row['median']:8.2f} {row['p99']:8.2f}")
            else:
                print(f"  {label:<35} {row['median_us']:8.1f} {row['p99_us']:8.1f}")
    if "against_mink" in res:
        print("case 1 world, full tick / mink step, median / p99 [us]")
        print(json.dumps(res["against_mink"], indent=2))


def main() -> None:
    """Print the timings."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=5000)
    parser.add_argument("--mink-ticks", type=int, default=2000)
    parser.add_argument("--no-mink", action="store_true", help="skip the full tick and mink")
    parser.add_argument("--json", help="also write the results to this file")
    args = parser.parse_args()
    res = bench_peers(not args.no_mink, ticks=args.ticks, mink_ticks=args.mink_ticks)
    _print(res)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)


if __name__ == "__main__":
    main()
