"""The memory's self springs per tick: ``SkinController._self_rows`` and the controller step.

Two scenes, each timed per call (wall clock and the thread's CPU clock): the soak's
(:mod:`soak`: the youBot with the ``full17`` skin in ``vl53l5cx-8x8`` mode, the memory and
its self springs on, the arm stowed near the chassis, dynamic mode, three obstacles circling)
and the 64-sensor 8x8 row of ``springskin bench`` with the memory
(:data:`springskin.bench.full.ROW_64`: case 1's world, the robot 0.55 m from the sphere,
kinematic ticks at one q), as the row runs (without self springs: case 1's sensors see no
own links) and with ``self_springs = true``. Per scene: the number of self pairs, the median
and p99 [µs] of ``_self_rows`` and of the step that holds it (wall and CPU clock), and (the
soak) how many pairs reach ``mj_geomDistance`` per tick.

Run: ``python benchmarks/self_rows.py [--seconds 10] [--ticks 3000] [--json out.json]``
(the same script measures another checkout when ``PYTHONPATH`` points at its ``src``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _timed(ctl) -> dict[str, list[int]]:
    """Wrap the controller's step and ``_self_rows`` with clocks; returns the samples."""
    rec: dict[str, list[int]] = {"self_rows": [], "self_rows_cpu": [], "step": [], "step_cpu": []}
    rows, step = ctl._self_rows, ctl.step
    wall, cpu = time.perf_counter_ns, time.thread_time_ns

    def self_rows(*a):
        t0, c0 = wall(), cpu()
        rows(*a)
        rec["self_rows_cpu"].append(cpu() - c0)
        rec["self_rows"].append(wall() - t0)

    def timed_step(*a, **k):
        t0, c0 = wall(), cpu()
        out = step(*a, **k)
        rec["step_cpu"].append(cpu() - c0)
        rec["step"].append(wall() - t0)
        return out

    ctl._self_rows, ctl.step = self_rows, timed_step
    return rec


def _stats(rec: dict[str, list[int]], skip: int) -> dict[str, float]:
    out = {}
    for key, ns in rec.items():
        if len(ns) <= skip:  # no self pairs: no _self_rows
            continue
        us = np.asarray(ns[skip:], float) / 1e3
        out[f"{key}_median_us"] = float(np.median(us))
        out[f"{key}_p99_us"] = float(np.percentile(us, 99))
    return out


def _count_exact(ctl):
    """Count the ``mj_geomDistance`` calls of each ``_self_rows`` (by wrapping MuJoCo's).

    Returns the per-call counts (filled as it runs) and a function that undoes the wrap.
    """
    import mujoco

    import springskin.controller as mod

    calls = [0]
    real = mujoco.mj_geomDistance

    class Counting:
        def __getattr__(self, name):
            return getattr(mujoco, name)

        @staticmethod
        def mj_geomDistance(*a):  # noqa: N802 - MuJoCo's name
            calls[0] += 1
            return real(*a)

    per: list[int] = []
    rows = ctl._self_rows

    def counted(*a):
        calls[0] = 0
        rows(*a)
        per.append(calls[0])

    mod.mujoco = Counting()
    ctl._self_rows = counted
    return per, lambda: setattr(mod, "mujoco", mujoco)


def soak_scene(seconds: float, warmup: int) -> dict:
    """The soak's first ``seconds`` of simulated time."""
    from soak import scenario
    from springskin.sim.runner import Simulation

    sim = Simulation(scenario(seconds / 60.0, 1))
    ctl = sim.runs[0].ctl
    rec = _timed(ctl)
    for _ in sim.blocks(block=1000):
        pass
    out = {"pairs": len(ctl._pairs[0]), "ticks": len(rec["step"])} | _stats(rec, warmup)
    # once more (short), counting the exact distances per tick
    sim = Simulation(scenario(min(seconds, 2.0) / 60.0, 1))
    per, undo = _count_exact(sim.runs[0].ctl)
    for _ in sim.blocks(block=1000):
        pass
    undo()
    out["exact_per_tick_median"] = float(np.median(per))
    return out


def row64_scene(ticks: int, warmup: int, self_springs: bool | None = None) -> dict:
    """The 64-sensor 8x8 row with the memory, as ``bench_tof_tick`` ticks it.

    ``self_springs``: the memory's ``self_springs`` (None: the row's own, as the sensor
    model's ``self_sensing``).
    """
    from springskin.bench.full import ROW_64, TOF_BENCH_MODELS
    from springskin.controller import Target
    from springskin.sim.runner import Simulation
    from springskin.sim.scenario import resolve_scenario
    from springskin.sim.variants import with_sensor_model

    base = resolve_scenario("case1")
    robot = base.robot[0].model_copy(
        update={"initial_q": [2.0, 2.2, 0.9, 0, 1.4, 1.0, 0.5, 0], "skin": "full17"}
    )
    base = base.model_copy(update={"robot": [robot]})
    _, kind, over = next(r for r in TOF_BENCH_MODELS if r[0] == ROW_64)
    over = dict(over)
    over.pop("memory")
    skin = over.pop("skin")
    scn = with_sensor_model(base, kind, **over)
    robot = scn.robot[0]
    update: dict = {"skin": skin}
    if self_springs is not None:
        update["memory"] = robot.memory.model_copy(update={"self_springs": self_springs})
    scn = scn.model_copy(update={"robot": [robot.model_copy(update=update)]})
    sim = Simulation(scn, controller="nsb-linear", kinematic=True, memory=True)
    run = sim.runs[0]
    d = sim.world.data
    q = d.qpos[run.world.qpos_adr].copy()
    target = Target(run.path(0.0)[0], np.zeros(6))
    rec = _timed(run.ctl)
    for k in range(ticks + warmup):
        t = k * 0.001
        sp = run.ctl.prepare(q)
        rd = run.sensors.read(d, sp.pos, sp.normal, t)
        frames = run.sensors.zone_frames()
        run.ctl.step(rd.distance, rd.direction, rd.valid, target, t, frames=frames)
    pairs = 0 if run.ctl._pairs is None else len(run.ctl._pairs[0])
    return {"pairs": pairs, "sensors": len(run.skin), "ticks": ticks} | _stats(rec, warmup)


def main() -> None:
    """Command line: ``--seconds``, ``--ticks``, ``--json``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated soak seconds")
    ap.add_argument("--ticks", type=int, default=3000, help="ticks of the 64-sensor row")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    out = {
        "soak": soak_scene(args.seconds, 500),
        "row_64": row64_scene(args.ticks, 300),
        "row_64_self_springs": row64_scene(args.ticks, 300, self_springs=True),
    }
    text = json.dumps(out, indent=1)
    print(text)
    if args.json is not None:
        args.json.write_text(text + "\n")


if __name__ == "__main__":
    main()
