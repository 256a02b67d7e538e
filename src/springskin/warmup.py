"""Compile every kernel ahead of use (``springskin warmup``).

The first run on a machine compiles springskin's numba kernels (10 to 20 s once; they are
cached next to their modules afterwards). :func:`warmup` pays that cost up front, for example
in a Docker build or before a timed experiment: it runs a tiny scene that touches every hot
path (the full skin, every primitive the sensors can see, each built-in controller, both
simulation modes), which compiles each kernel with the signature a run uses. With the kernels
already cached it takes a few seconds.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["WarmupResult", "warmup", "WARMUP_SCENE"]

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
    """The kernels a library user reaches outside a simulation: sensor poses, nearest points."""
    import numpy as np

    from springskin.robot.kinematics import MujocoKinematics
    from springskin.robot.skin import preset
    from springskin.sensing.geometry import PrimitiveDistance

    kin = MujocoKinematics("youbot")
    kin.sensor_points(np.zeros(kin.n), preset("full17", kin.info.link_names))
    shapes = PrimitiveDistance(np.array([2, 6]), np.array([[0.1, 0.0, 0.0], [0.1, 0.1, 0.1]]))
    shapes(np.ones((3, 3)), np.zeros((2, 3)), np.tile(np.eye(3), (2, 1, 1)))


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


def warmup(progress: Callable[[str], None] | None = None) -> WarmupResult:
    """Compile (or load from the cache) every springskin kernel.

    Args:
        progress: called with a short text at each stage and with the name of each kernel as
            it compiles.

    Returns:
        The counts and the time taken.
    """
    import springskin._jit as _jit

    t0 = time.perf_counter()
    if not _jit.jit_enabled():
        return WarmupResult(0, 0, 0.0, False)
    from springskin.control import controller_names
    from springskin.sim.runner import Simulation
    from springskin.sim.scenario import parse_scenario

    say = progress or (lambda text: None)
    before = _jit.compiled_count()
    scn = parse_scenario(dict(WARMUP_SCENE), "(warmup scene)")
    # noise and dropout take the sensing kernels' other path
    noisy = parse_scenario(
        WARMUP_SCENE | {"sensor_model": {"noise_std": 0.001, "dropout": 0.01}}, "(warmup scene)"
    )
    with _jit.on_compile(lambda name: say(f"compiling {name}")):
        for name in controller_names():
            if name == "qp-damper":
                continue  # a QP solver, no kernel of its own
            for kinematic in (True, False):
                say(f"warming up: {name}, {'kinematic' if kinematic else 'dynamic'}")
                Simulation(scn, controller=name, kinematic=kinematic).run()
        say("warming up: noisy sensors, the NSB options, time-of-flight sensors")
        Simulation(noisy, kinematic=True).run()
        robot = dict(WARMUP_SCENE["robot"][0])
        robot["params"] = {"escape_gain": 1.0, "closing_gain": 0.5, "joint_weights": [1.0] * 8}
        options = parse_scenario(WARMUP_SCENE | {"robot": [robot]}, "(warmup scene)")
        Simulation(options, kinematic=True).run()
        tof = parse_scenario(
            WARMUP_SCENE | {"sensor_model": {"kind": "vl53l5cx-4x4", "latency_margin": True}},
            "(warmup scene)",
        )
        Simulation(tof, kinematic=True).run()
        say("warming up: library calls")
        _library_calls()
    done = _jit.kernels()
    return WarmupResult(len(done), _jit.compiled_count() - before, time.perf_counter() - t0, True)
