"""The full control tick on the youBot: kinematics + simulated sensing + control.

One tick is what the simulator (and a real robot's loop) does every t_s: read the sensors, take
the sensor points, their Jacobians and the controlled point from the kinematics, step the
controller. The scene is case 1's world with the robot placed 0.55 m from the sphere so that
springs are compressed; N = 8 and 17 are the presets, larger N an even layout over every link.
Also measured: the simulation's realtime factor for case 1 with dynamics and in kinematic mode.
"""

from __future__ import annotations

import time

import numpy as np

from springskin.control import TickInput
from springskin.robot.skin import auto_layout, preset
from springskin.sim.runner import Simulation, simulate
from springskin.sim.scenario import resolve_scenario

__all__ = [
    "bench_full_tick",
    "bench_realtime",
    "bench_tof_tick",
    "LAYOUT_LINKS",
    "TOF_BENCH_MODELS",
]

LAYOUT_LINKS = ("base_link", "arm_link_1", "arm_link_2", "arm_link_3", "arm_link_4", "gripper")


def _stats(ns: np.ndarray) -> dict[str, float]:
    us = ns / 1e3
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99))}


def bench_full_tick(
    Ns: tuple[int, ...] = (8, 17, 100, 1000),
    controllers: tuple[str, ...] = ("nsb-linear", "nsb-arctan", "apf"),
    ticks: int = 3000,
    warmup: int = 300,
) -> dict[str, dict[int, dict[str, float]]]:
    """Median and p99 of one full tick [µs] per controller and sensor count N."""
    scn = resolve_scenario("case1")
    robot = scn.robot[0].model_copy(update={"initial_q": [2.0, 2.2, 0.9, 0, 1.4, 1.0, 0.5, 0]})
    scn = scn.model_copy(update={"robot": [robot]})
    out: dict[str, dict[int, dict[str, float]]] = {}
    for name in controllers:
        sim = Simulation(scn, controller=name, kinematic=True)
        run = sim.runs[0]
        d = sim.world.data
        info = run.kin.info
        out[name] = {}
        for N in Ns:
            if N == 8:
                skin = preset("base8", info.link_names)
            elif N == 17:
                skin = preset("full17", info.link_names)
            else:
                skin = auto_layout(
                    run.kin.model,
                    LAYOUT_LINKS,
                    N,
                    seed=0,
                    rest_length=0.9,
                    threshold=0.4,
                    range=1.0,
                )
            run.skin = skin
            run.sensors = sim._make_sensors(run.world, skin)
            q = d.qpos[run.world.qpos_adr].copy()
            x_d3, _ = run.path(0.0)
            samples = np.empty(ticks + warmup, np.int64)
            for k in range(ticks + warmup):
                t0 = time.perf_counter_ns()
                sp, fp = run.kin.tick(q, skin, run.frame)
                rd = run.sensors.read(d, sp.pos, sp.normal, 0.0)
                inp = TickInput(
                    q=q,
                    sensor_pos=sp.pos,
                    sensor_jac=sp.jac,
                    distance=rd.distance,
                    direction=rd.direction,
                    valid=rd.valid,
                    rest_length=skin.rest_length,
                    threshold=skin.threshold,
                    enabled=skin.enabled,
                    x=fp.pos,
                    R=fp.R,
                    jac_g=fp.jac,
                    x_d=x_d3,
                    R_d=run.R_d,
                    xdot_d=np.zeros(6),
                    t=0.0,
                )
                run.controller.step(inp)
                samples[k] = time.perf_counter_ns() - t0
            out[name][N] = _stats(samples[warmup:])
    return out


def bench_realtime(duration: float = 8.0, repeats: int = 3) -> dict[str, float]:
    """Realtime factor (simulated over wall-clock time) of case 1, dynamic and kinematic.

    ``case1_<mode>`` is the factor of the control loop, as ``realtime_factor`` in a run's
    ``metrics.json``; ``case1_<mode>_with_setup`` also counts building the world, the robot and
    its controller. Each is the median of ``repeats`` runs of ``duration`` simulated seconds.
    """
    scn = resolve_scenario("case1")
    out = {}
    for mode, kin in (("dynamic", False), ("kinematic", True)):
        loop, total = [], []
        for _ in range(repeats):
            t0 = time.perf_counter()
            rec = simulate(scn, kinematic=kin, duration=duration)
            total.append(duration / (time.perf_counter() - t0))
            loop.append(duration / rec.wall_time_s)
        out[f"case1_{mode}"] = float(np.median(loop))
        out[f"case1_{mode}_with_setup"] = float(np.median(total))
    return out


#: The sensor models of the time-of-flight tick benchmark, with their labels.
TOF_BENCH_MODELS: tuple[tuple[str, str, dict], ...] = (
    ("ideal", "ideal", {}),
    ("vl53l5cx-4x4", "vl53l5cx-4x4", {}),
    ("vl53l5cx-8x8", "vl53l5cx-8x8", {}),
    ("vl53l1x", "vl53l1x", {}),
    ("vl53l5cx-4x4 every tick", "vl53l5cx-4x4", {"rate_hz": 1000.0}),
)


def bench_tof_tick(ticks: int = 3000, warmup: int = 300, controller: str = "nsb-linear") -> dict:
    """The full tick of case 1's world with 17 sensors, per sensor model, side by side.

    The robot stands 0.55 m from the sphere (as :func:`bench_full_tick`) with the ``full17``
    skin; each call is one tick at t = k t_s (1 ms): kinematics, ``read(data, pos, normal,
    t)`` of the sensor system, the controller step. The time-of-flight models cast the rays of
    the sensors whose frame starts in that tick (at 60 Hz about one sensor in 17 per tick);
    ``every tick`` runs the 4x4 model at 1 kHz, so all 17 sensors cast 64 rays every tick
    (the worst case). ``mj_multiRay`` times MuJoCo's own ray casting for the same 17 x 64 rays
    from Python (one call per sensor), the path the compiled kernel replaces. The models take
    turns every 50 ticks.

    Returns:
        ``{label: {median_us, p99_us, min_us, calls, ...}}``, ``ratio_4x4_to_ideal`` and
        ``env``-free figures.
    """
    import mujoco

    from springskin.bench.timing import alternate, summary
    from springskin.sensing.system import with_sensor_model

    base = resolve_scenario("case1")
    robot = base.robot[0].model_copy(
        update={"initial_q": [2.0, 2.2, 0.9, 0, 1.4, 1.0, 0.5, 0], "skin": "full17"}
    )
    base = base.model_copy(update={"robot": [robot]})
    fns = []
    labels = []
    for label, kind, over in TOF_BENCH_MODELS:
        scn = with_sensor_model(base, kind, **over)
        sim = Simulation(scn, controller=controller, kinematic=True)
        run = sim.runs[0]
        d = sim.world.data
        q = d.qpos[run.world.qpos_adr].copy()
        x_d3, _ = run.path(0.0)
        skin = run.skin

        def tick(k: int, run=run, d=d, q=q, x_d3=x_d3, skin=skin) -> None:
            t = k * 0.001
            sp, fp = run.kin.tick(q, skin, run.frame)
            rd = run.sensors.read(d, sp.pos, sp.normal, t)
            run.controller.step(
                TickInput(
                    q=q,
                    sensor_pos=sp.pos,
                    sensor_jac=sp.jac,
                    distance=rd.distance,
                    direction=rd.direction,
                    valid=rd.valid,
                    rest_length=skin.rest_length,
                    threshold=skin.threshold,
                    enabled=skin.enabled,
                    x=fp.pos,
                    R=fp.R,
                    jac_g=fp.jac,
                    x_d=x_d3,
                    R_d=run.R_d,
                    xdot_d=np.zeros(6),
                    t=t,
                )
            )

        fns.append(tick)
        labels.append(label)
    # MuJoCo's own ray casting of the same rays, one mj_multiRay per sensor.
    scn = with_sensor_model(base, "vl53l5cx-4x4")
    sim = Simulation(scn, controller=controller, kinematic=True)
    run = sim.runs[0]
    m, d = sim.world.model, sim.world.data
    q = d.qpos[run.world.qpos_adr].copy()
    sp, _ = run.kin.tick(q, run.skin, run.frame)
    from springskin.sensing.system import _basis

    n_rays = run.sensors.rays.shape[0]
    vecs = [np.ascontiguousarray((run.sensors.rays @ _basis(n)).reshape(-1)) for n in sp.normal]
    geomid = np.zeros(n_rays, np.int32)
    dist = np.zeros(n_rays)

    def multiray(_k: int) -> None:
        for p, v in zip(sp.pos, vecs, strict=True):
            mujoco.mj_multiRay(m, d, p, v, None, 1, -1, geomid, dist, None, n_rays, 1.0)

    fns.append(multiray)
    labels.append("mj_multiRay, 17 x 64 rays")
    samples = alternate(fns, list(range(ticks)), warmup)
    out: dict = {label: summary(ns, None) for label, ns in zip(labels, samples, strict=True)}
    ideal = out["ideal"]["median_us"]
    out["ratio_4x4_to_ideal"] = out["vl53l5cx-4x4"]["median_us"] / ideal
    out["target"] = {"median_us": 60.0, "ratio": 3.0}
    out["met"] = bool(out["vl53l5cx-4x4"]["median_us"] <= 60.0 and out["ratio_4x4_to_ideal"] <= 3)
    return out
