"""The full control tick on the youBot: kinematics + simulated sensing + control.

One tick is what the simulator (and a real robot's loop) does every t_s: the
:class:`~springskin.controller.SkinController` gives the sensor poses, the sensors are read
there, the controller steps. :func:`bench_controller_object` times the SkinController's own
step (kinematics + control) beside the hand-written tick it replaced. The scene is case 1's
world with the robot placed 0.55 m from the sphere so that
springs are compressed; N = 8 and 17 are the presets, larger N an even layout over every link.
Also measured: the simulation's realtime factor for case 1 with dynamics and in kinematic mode.
"""

from __future__ import annotations

import time

import numpy as np

from springskin.bench.timing import alternate, summary
from springskin.control import TickInput, make_controller
from springskin.controller import SkinController, Target
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.skin import Skin, auto_layout, preset
from springskin.sim.runner import Simulation, simulate
from springskin.sim.scenario import resolve_scenario

__all__ = [
    "bench_full_tick",
    "bench_controller_object",
    "bench_realtime",
    "bench_tof_tick",
    "LAYOUT_LINKS",
    "TOF_BENCH_MODELS",
    "ROW_64",
    "P99_64_US",
]

LAYOUT_LINKS = ("base_link", "arm_link_1", "arm_link_2", "arm_link_3", "arm_link_4", "gripper")


def _stats(ns: np.ndarray) -> dict[str, float]:
    us = ns / 1e3
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99))}


def _bench_scene():
    scn = resolve_scenario("case1")
    robot = scn.robot[0].model_copy(update={"initial_q": [2.0, 2.2, 0.9, 0, 1.4, 1.0, 0.5, 0]})
    return scn.model_copy(update={"robot": [robot]})


def _skin_for(N: int, model, links: tuple[str, ...]) -> Skin:
    if N == 8:
        return preset("base8", links)
    if N == 17:
        return preset("full17", links)
    return auto_layout(model, LAYOUT_LINKS, N, seed=0, rest_length=0.9, threshold=0.4, range=1.0)


def _controller(run, name: str, skin: Skin) -> SkinController:
    """A SkinController like the simulation's, on another skin."""
    ctl = run.ctl
    out = SkinController(
        ctl.robot,
        skin,
        name,
        params=ctl.params,
        task=ctl.task,
        frame=ctl.frame,
        limits=ctl.limits,
        dt=ctl.dt,
    )
    out.hold_orientation(run.R_d)
    return out


def bench_full_tick(
    Ns: tuple[int, ...] = (8, 17, 100, 1000),
    controllers: tuple[str, ...] = ("nsb-linear", "nsb-arctan", "apf"),
    ticks: int = 3000,
    warmup: int = 300,
) -> dict[str, dict[int, dict[str, float]]]:
    """Median and p99 of one full tick [µs] per controller and sensor count N.

    A tick is the simulator's: :meth:`SkinController.prepare`, the simulated sensors read at
    the returned poses, :meth:`SkinController.step`.
    """
    scn = _bench_scene()
    out: dict[str, dict[int, dict[str, float]]] = {}
    for name in controllers:
        sim = Simulation(scn, controller=name, kinematic=True)
        run = sim.runs[0]
        d = sim.world.data
        out[name] = {}
        for N in Ns:
            skin = _skin_for(N, run.kin.model, run.kin.info.link_names)
            ctl = _controller(run, name, skin)
            sensors = sim._make_sensors(run.world, skin)
            q = d.qpos[run.world.qpos_adr].copy()
            target = Target(run.path(0.0)[0], np.zeros(6))
            samples = np.empty(ticks + warmup, np.int64)
            for k in range(ticks + warmup):
                t0 = time.perf_counter_ns()
                sp = ctl.prepare(q)
                rd = sensors.read(d, sp.pos, sp.normal, 0.0)
                ctl.step(rd.distance, rd.direction, rd.valid, target, 0.0)
                samples[k] = time.perf_counter_ns() - t0
            out[name][N] = _stats(samples[warmup:])
    return out


def bench_controller_object(
    N: int = 17, name: str = "nsb-linear", ticks: int = 5000, warmup: int = 500
) -> dict[str, dict[str, float]]:
    """The SkinController's step against the tick as the simulator wrote it before, in turns.

    Both compute kinematics + control at the same q on the same readings (case 1's world,
    springs compressed): ``skin_controller`` is :meth:`SkinController.prepare` then
    :meth:`SkinController.step`; ``glue`` is the earlier hand-written tick
    (``MujocoKinematics.tick``, a 16-field :class:`TickInput`, the registry controller's
    ``step``). They take turns in blocks (:func:`springskin.bench.timing.alternate`).

    Returns:
        ``{"skin_controller": stats, "glue": stats, "ratio": skin_controller / glue median}``.
    """
    scn = _bench_scene()
    sim = Simulation(scn, controller=name, kinematic=True)
    run = sim.runs[0]
    d = sim.world.data
    skin = _skin_for(N, run.kin.model, run.kin.info.link_names)
    ctl = _controller(run, name, skin)
    sensors = sim._make_sensors(run.world, skin)
    q = d.qpos[run.world.qpos_adr].copy()
    rd = sensors.read(d, *(lambda sp: (sp.pos, sp.normal))(ctl.prepare(q)))
    x_d = run.path(0.0)[0]
    twist = np.zeros(6)
    target = Target(x_d, twist)
    kin = MujocoKinematics(ctl.robot)
    ref = make_controller(
        name,
        n=kin.n,
        limits=ctl.limits,
        dt=ctl.dt,
        task=ctl.task,
        params=ctl.params,
    )
    frame, R_d = ctl.frame, run.R_d

    def glue(_: object) -> None:
        sp, fp = kin.tick(q, skin, frame)
        inp = TickInput(
            q,
            sp.pos,
            sp.jac,
            rd.distance,
            rd.direction,
            rd.valid,
            skin.rest_length,
            skin.threshold,
            skin.enabled,
            fp.pos,
            fp.R,
            fp.jac,
            x_d,
            R_d,
            twist,
            0.0,
        )
        ref.step(inp)

    def skin_controller(_: object) -> None:
        ctl.prepare(q)
        ctl.step(rd.distance, rd.direction, rd.valid, target, 0.0)

    ns = alternate([skin_controller, glue], [None] * ticks, warmup)
    new, old = summary(ns[0], None), summary(ns[1], None)
    return {
        "N": N,
        "controller": name,
        "skin_controller": new,
        "glue": old,
        "ratio": new["median_us"] / old["median_us"],
    }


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
    ("vl53l5cx-4x4 every tick", "vl53l5cx-4x4", {"rate_hz": 1000.0, "read_s": 0.0}),
    ("vl53l5cx-4x4 + memory", "vl53l5cx-4x4", {"memory": True}),
    ("vl53l5cx-8x8, N = 64", "vl53l5cx-8x8", {"skin": "auto:64"}),
    ("vl53l5cx-8x8, N = 64 + memory", "vl53l5cx-8x8", {"skin": "auto:64", "memory": True}),
)
#: The row of the 1 kHz-loop figure: 64 sensors in 8x8 mode at 15 Hz with the memory.
ROW_64 = "vl53l5cx-8x8, N = 64 + memory"
#: Its target: p99 under 1 ms [µs], a 1 kHz loop holds.
P99_64_US = 1000.0


def bench_tof_tick(ticks: int = 3000, warmup: int = 300, controller: str = "nsb-linear") -> dict:
    """The full tick of case 1's world with 17 sensors, per sensor model, side by side.

    The robot stands 0.55 m from the sphere (as :func:`bench_full_tick`) with the ``full17``
    skin; each call is one tick at t = k t_s (1 ms): kinematics, ``read(data, pos, normal,
    t)`` of the sensor system, the controller step. The time-of-flight models cast the rays of
    the sensors whose frame starts in that tick (at 60 Hz about one sensor in 17 per tick);
    ``every tick`` runs the 4x4 model at 1 kHz, so all 17 sensors cast 64 rays every tick
    (the worst case); ``+ memory`` adds the skin's memory and its whole-body springs (the
    zone frames fed to the controller; every other row runs without it). ``N = 64``: 64
    sensors spread over every link (``auto:64``, the robot where the 17-sensor rows have it) in
    8x8 mode at 15 Hz, without and with the memory (:data:`ROW_64`: p99 under
    :data:`P99_64_US`, ``met_64``; timed once more on the thread's CPU clock, ``met_64_cpu``,
    as a shared machine's wall-clock p99 is the time other processes hold the core).
    ``mj_multiRay``
    times MuJoCo's own ray casting for the same 17 x 64 rays from Python (one call per
    sensor), the path the compiled kernel replaces. The models take turns every 50 ticks.

    Returns:
        ``{label: {median_us, p99_us, min_us, calls, ...}}``, ``ratio_4x4_to_ideal``,
        ``ratio_memory``, ``met_64``, ``met_64_cpu`` and ``env``-free figures.
    """
    import mujoco

    from springskin.bench.timing import alternate, summary
    from springskin.sim.variants import with_sensor_model

    base = resolve_scenario("case1")
    robot = base.robot[0].model_copy(
        update={"initial_q": [2.0, 2.2, 0.9, 0, 1.4, 1.0, 0.5, 0], "skin": "full17"}
    )
    base = base.model_copy(update={"robot": [robot]})
    fns = []
    labels = []
    what: dict[str, dict] = {}  # per row: how many sensors, whether the memory runs
    for label, kind, over in TOF_BENCH_MODELS:
        over = dict(over)
        memory = bool(over.pop("memory", False))
        skin = over.pop("skin", None)
        scn = with_sensor_model(base, kind, **over)
        if skin is not None:
            robot = scn.robot[0].model_copy(update={"skin": skin})
            scn = scn.model_copy(update={"robot": [robot]})
        sim = Simulation(scn, controller=controller, kinematic=True, memory=memory)
        run = sim.runs[0]
        d = sim.world.data
        q = d.qpos[run.world.qpos_adr].copy()
        x_d3, _ = run.path(0.0)
        target = Target(x_d3, np.zeros(6))

        def tick(k: int, run=run, d=d, q=q, target=target) -> None:
            t = k * 0.001
            sp = run.ctl.prepare(q)
            rd = run.sensors.read(d, sp.pos, sp.normal, t)
            frames = None if run.ctl.memory is None else run.sensors.zone_frames()
            run.ctl.step(rd.distance, rd.direction, rd.valid, target, t, frames=frames)

        fns.append(tick)
        labels.append(label)
        what[label] = {"sensors": len(run.skin), "memory": run.ctl.memory is not None}
    # MuJoCo's own ray casting of the same rays, one mj_multiRay per sensor.
    scn = with_sensor_model(base, "vl53l5cx-4x4")
    sim = Simulation(scn, controller=controller, kinematic=True)
    run = sim.runs[0]
    m, d = sim.world.model, sim.world.data
    q = d.qpos[run.world.qpos_adr].copy()
    sp = run.ctl.prepare(q)
    from springskin.sensing.system import sensor_frame

    n_rays = run.sensors.rays.shape[0]
    rays = run.sensors.rays
    vecs = [np.ascontiguousarray((rays @ sensor_frame(n)).reshape(-1)) for n in sp.normal]
    geomid = np.zeros(n_rays, np.int32)
    dist = np.zeros(n_rays)

    def multiray(_k: int) -> None:
        for p, v in zip(sp.pos, vecs, strict=True):
            mujoco.mj_multiRay(m, d, p, v, None, 1, -1, geomid, dist, None, n_rays, 1.0)

    fns.append(multiray)
    labels.append("mj_multiRay, 17 x 64 rays")
    samples = alternate(fns, list(range(ticks)), warmup)
    out: dict = {label: summary(ns, None) for label, ns in zip(labels, samples, strict=True)}
    for label, row in what.items():
        out[label].update(row)
    # the 64-sensor row once more on the thread's CPU clock: its own compute, without the
    # time other processes take the core away (which a shared machine's p99 is made of)
    fn64 = fns[labels.index(ROW_64)]
    cpu = alternate([fn64], list(range(ticks, 2 * ticks)), 0, clock=time.thread_time_ns)[0]
    out[ROW_64 + " (CPU time)"] = summary(cpu, None) | what[ROW_64]
    ideal = out["ideal"]["median_us"]
    out["ratio_4x4_to_ideal"] = out["vl53l5cx-4x4"]["median_us"] / ideal
    out["ratio_memory"] = (
        out["vl53l5cx-4x4 + memory"]["median_us"] / out["vl53l5cx-4x4"]["median_us"]
    )
    out["target"] = {"median_us": 60.0, "ratio": 3.0, "p99_64_us": P99_64_US}
    out["met"] = bool(out["vl53l5cx-4x4"]["median_us"] <= 60.0 and out["ratio_4x4_to_ideal"] <= 3)
    out["met_64"] = bool(out[ROW_64]["p99_us"] < P99_64_US)
    out["met_64_cpu"] = bool(out[ROW_64 + " (CPU time)"]["p99_us"] < P99_64_US)
    return out
