"""Compile every kernel ahead of use (``springskin warmup``), or before a command's first use.

springskin's numba kernels are compiled once per machine (about 50 s of CPU time on an empty
cache, see the README's Speed section) and cached next to their modules afterwards.
:func:`warmup` compiles the whole set: it runs a tiny scene that touches every hot path (the
full skin, every primitive the sensors can see, each built-in controller, both simulation
modes) and a user's own control loop, which compiles each kernel with the signatures a run or
a library call uses, and leaves a note of what it cached (:func:`springskin._jit.
write_ready_note`). :func:`ensure_kernels` runs it, with a progress bar, when a command that
needs the kernels finds the note missing or the cache short of what it names, so the first
such command compiles everything once and says so once. With the kernels cached the warmup
takes a few seconds.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from rich.console import Console

from springskin.progress import phase

__all__ = ["WarmupResult", "ensure_kernels", "kernels_ready", "warmup", "WARMUP_SCENE"]

#: The scene :func:`warmup` runs: the full skin near one primitive of each type.
WARMUP_SCENE = {
    "name": "warmup",
    "t_s": 0.01,
    "duration": 0.03,
    "physics_dt": 0.005,
    "sensor_model": {"fov_deg": 180.0},
    "robot": [
        {
            "skin": "full17",
            "initial_q": [0.0, 0.0, 0.0, 0.0, 0.6, -1.0, 0.9, 0.0],
            "task": "position",
            "path": {"points": [[0.45, 0.0, 0.35], [0.45, 0.1, 0.35]], "speed": 0.1},
            "allow_unfinished_path": True,  # three ticks load the kernels, no path ends
        }
    ],
    "obstacle": [
        {"name": "sphere", "type": "sphere", "size": [0.05], "pos": [0.7, 0.0, 0.3]},
        {"name": "box", "type": "box", "size": [0.05, 0.05, 0.05], "pos": [0.0, 0.7, 0.1]},
        {"name": "cyl", "type": "cylinder", "size": [0.05, 0.2], "pos": [-0.7, 0.0, 0.2]},
        {"name": "cap", "type": "capsule", "size": [0.05, 0.2], "pos": [0.0, -0.7, 0.25]},
        {
            "name": "wall",
            "type": "plane",
            "size": [1.0, 1.0],
            "pos": [1.2, 0.0, 0.5],
            "euler": [0.0, -90.0, 0.0],
        },
        {
            "name": "mover",
            "type": "sphere",
            "size": [0.05],
            "pos": [0.6, 0.4, 0.3],
            "motion": {"waypoints": [[0.6, 0.5, 0.3]], "speed": 0.1},
        },
    ],
}


def _library_calls() -> None:
    """The kernels a library user reaches outside a simulation.

    Sensor poses, nearest points, and the controller's step in a loop of their own.
    """
    import numpy as np

    from springskin.robot.kinematics import MujocoKinematics
    from springskin.robot.skin import preset
    from springskin.sensing.geometry import PrimitiveDistance

    kin = MujocoKinematics("youbot")
    kin.sensor_points(np.zeros(kin.n), preset("full17", kin.info.link_names))
    shapes = PrimitiveDistance(np.array([2, 6]), np.array([[0.1, 0.0, 0.0], [0.1, 0.1, 0.1]]))
    shapes(np.ones((3, 3)), np.zeros((2, 3)), np.tile(np.eye(3), (2, 1, 1)))
    # whole-body springs on points of one's own (the runs use the memory's arrays directly)
    from springskin.sensing.body import BodyGeoms

    geoms = kin.collision_geoms()
    body = BodyGeoms(kin.model, geoms, 0.3)
    data = kin.data
    rot = data.geom_xmat[geoms].reshape(-1, 3, 3)
    body.nearest(np.ones((2, 3)), np.zeros(2), data.geom_xpos[geoms], rot)
    _own_loop()


def _own_loop() -> None:
    """A user's own loop (examples/minimal.py): SkinController.step on the user's own arrays.

    Their arrays are contiguous where the simulator hands over views, so the kernels take
    other signatures here.
    """
    import numpy as np

    from springskin.controller import SkinController, Target

    for controller in ("nsb-linear", "apf"):
        for task in ("position", "pose"):
            ctl = SkinController(
                "youbot", skin="full17", task=task, controller=controller,
                health=controller == "nsb-linear",
            )  # fmt: skip
            q = np.zeros(ctl.n)
            for seen in (np.inf, 0.2):
                ctl.prepare(q)
                distance = np.full(ctl.N, seen)
                direction = np.tile([1.0, 0.0, 0.0], (ctl.N, 1))
                valid = np.ones(ctl.N, bool)
                cmd = ctl.step(
                    distance, direction, valid, Target(np.array([0.45, 0.1, 0.35])),
                    age=np.zeros(ctl.N),
                )  # fmt: skip
                q = q + cmd.qdot * ctl.dt


@dataclass(frozen=True)
class WarmupResult:
    """What :func:`warmup` did.

    Attributes:
        kernels: springskin kernels that exist.
        compiled: how many were compiled now (the others came from the cache).
        seconds: wall time [s].
        jit: False when the kernels are switched off (``SPRINGSKIN_NO_JIT=1``): nothing to do.
    """

    kernels: int
    compiled: int
    seconds: float
    jit: bool


def warmup(
    progress: Callable[[str], None] | None = None,
    stage: Callable[[int, int], None] | None = None,
) -> WarmupResult:
    """Compile (or load from the cache) every springskin kernel.

    Afterwards :func:`kernels_ready` is true until the cache is emptied or a kernel's source
    changes.

    Args:
        progress: called with a short text at each stage and with the name of each kernel as
            it compiles.
        stage: called as ``stage(done, total)`` after each stage (for a progress bar).

    Returns:
        The counts and the time taken.
    """
    import springskin._jit as _jit

    t0 = time.perf_counter()
    if not _jit.jit_enabled():
        return WarmupResult(0, 0, 0.0, False)
    say = progress or (lambda text: None)
    before = _jit.compiled_count()
    stages = _stages()

    def compiling(name: str) -> None:
        say(f"compiling kernel {_jit.compiled_count() - before} ({name})")

    with _jit.on_compile(compiling):
        for i, (text, run) in enumerate(stages):
            say(text)
            run()
            if stage is not None:
                stage(i + 1, len(stages))
    _jit.write_ready_note()
    done = _jit.kernels()
    return WarmupResult(len(done), _jit.compiled_count() - before, time.perf_counter() - t0, True)


def _stages() -> list[tuple[str, Callable[[], object]]]:
    """The warmup's stages: (what it does, the call), each touching some of the kernels."""
    from springskin.control import controller_names
    from springskin.sim.runner import Simulation
    from springskin.sim.scenario import parse_scenario

    def sim(scn: Any, **kw: Any) -> Callable[[], object]:
        return lambda: Simulation(scn, **kw).run()

    scn = parse_scenario(dict(WARMUP_SCENE), "(warmup scene)")
    # noise and dropout take the sensing kernels' other path
    noisy = parse_scenario(
        WARMUP_SCENE | {"sensor_model": {"noise_std": 0.001, "dropout": 0.01}}, "(warmup scene)"
    )
    robot = dict(WARMUP_SCENE["robot"][0])
    robot["params"] = {"escape_gain": 1.0, "closing_gain": 0.5, "joint_weights": [1.0] * 8}
    options = parse_scenario(WARMUP_SCENE | {"robot": [robot]}, "(warmup scene)")
    tof = parse_scenario(
        WARMUP_SCENE | {"sensor_model": {"kind": "vl53l5cx-4x4", "latency_margin": True}},
        "(warmup scene)",
    )
    out: list[tuple[str, Callable[[], object]]] = []
    for name in controller_names():
        if name == "qp-damper":
            continue  # a QP solver, no kernel of its own
        for kinematic in (True, False):
            mode = "kinematic" if kinematic else "dynamic"
            out.append((f"{name}, {mode}", sim(scn, controller=name, kinematic=kinematic)))
    out += [
        ("noisy sensors", sim(noisy, kinematic=True)),
        ("the NSB options", sim(options, kinematic=True)),
        ("time-of-flight sensors", sim(tof, kinematic=True)),
        ("library calls", _library_calls),
    ]
    return out


def kernels_ready() -> bool:
    """True when :func:`warmup` has compiled every kernel and the cache still holds them all.

    Always true when the kernels are switched off (``SPRINGSKIN_NO_JIT``).
    """
    import springskin._jit as _jit

    return not _jit.jit_enabled() or _jit.kernels_ready()


def stage_count() -> int:
    """How many stages :func:`warmup` runs (for a progress bar's total)."""
    from springskin.control import controller_names

    return 2 * len([n for n in controller_names() if n != "qp-damper"]) + 4


def warmup_with_progress(console: Console | None) -> WarmupResult:
    """:func:`warmup` with a progress bar of its stages on ``console``, compiling said once."""
    import springskin._jit as _jit

    label = "compiling the kernels"
    with _jit.compile_announced(), phase(console, label, total=stage_count(), unit="stages") as p:
        return warmup(progress=lambda text: p.update(detail=text), stage=p)


def ensure_kernels(console: Console | None) -> WarmupResult | None:
    """Compile every kernel now, with a progress bar, unless they are all cached already.

    The commands that run kernels call this first, so that the first of them on a machine
    compiles the whole set once (the set ``springskin warmup`` compiles) and says so once;
    later commands, and library code, load them from the cache.

    Returns:
        What the warmup did, or None when every kernel was ready (or they are switched off).
    """
    if kernels_ready():
        return None
    import springskin._jit as _jit

    if console is not None:
        note = f"compiling springskin's kernels first ({_jit.COMPILE_NOTE})"
        console.print(note, highlight=False)
    return warmup_with_progress(console)
