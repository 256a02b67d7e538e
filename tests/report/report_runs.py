"""Scripted runs for the report tests: real :class:`~springskin.sim.recorder.Recording` objects
built without the simulator.

The scenario is a real :class:`~springskin.sim.scenario.Scenario`, validated by its pydantic
models from the inline TOML below (its robot model and skin name nothing shipped, so the
loader's name check, :func:`~springskin.sim.scenario.name_problems`, is not run). The world is
a small inline MJCF compiled by MuJoCo and recorded as MJB bytes by
:func:`springskin.sim.recorder.record`, as the simulator records its own: per robot a base box
on two slide joints with a wheel and an arm capsule on a hinge (two sensors: one on the base,
one at the arm's tip), a standing sphere, a box that moves on a mocap body, a floor. The
motion is scripted; the sensors' distances are the exact distances to the sphere. The metrics
are written by hand (plain dicts, as ``metrics.json`` holds them); each robot's controller
parameters are recorded by the simulator's own
:func:`springskin.sim.params_record.controller_params` from the registry's control law.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from springskin.control import controller_names
from springskin.report import ReportFiles, write_report
from springskin.report.replay import ReplayOptions
from springskin.sim.recorder import (
    Recording,
    RobotRecording,
    SkinRecord,
    record,
    replay_frames,
)
from springskin.sim.scenario import Scenario

BALL = np.array([1.2, 0.6, 0.25])
BALL_R = 0.25
#: The two sensors of every robot: name, rest length r_k [m], threshold f [m], normal.
SENSORS = (("front", 0.6, 0.3, (1.0, 0.0, 0.0)), ("tip", 0.4, 0.2, (0.0, 0.0, 1.0)))
#: Where they sit in their links' frames [m]: on the base's front face, at the arm's tip.
SENSOR_LOCAL = np.array([[0.3, 0.0, 0.0], [0.0, 0.0, 0.5]])

_ROBOT = """
    <body name="base{i}" pos="0 {y} 0.15">
      <joint name="x{i}" type="slide" axis="1 0 0"/>
      <joint name="y{i}" type="slide" axis="0 1 0"/>
      <geom name="chassis{i}" type="box" size="0.3 0.2 0.1" rgba="0.15 0.15 0.15 1"/>
      <geom name="wheel{i}" type="cylinder" size="0.08 0.03" pos="0.2 0.23 -0.05"
            euler="90 0 0" rgba="0.1 0.1 0.1 1"/>
      <body name="arm{i}" pos="0 0 0.1">
        <joint name="a{i}" type="hinge" axis="0 1 0"/>
        <geom name="link{i}" type="capsule" fromto="0 0 0 0 0 0.5" size="0.05"
              rgba="0.95 0.55 0.1 1"/>
        <geom name="tip{i}" type="ellipsoid" size="0.06 0.04 0.03" pos="0 0 0.55"
              rgba="0.2 0.8 0.2 1"/>
      </body>
    </body>
"""

_WORLD = """
<mujoco model="scripted">
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="3 3 0.05" rgba="0.85 0.85 0.82 1"/>
    <geom name="ball" type="sphere" size="0.25" pos="1.2 0.6 0.25" rgba="0.85 0.2 0.2 1"/>
    <body name="mover" mocap="true" pos="-1 1.2 0.2">
      <geom name="crate" type="box" size="0.2 0.2 0.2" rgba="0.3 0.5 0.85 1"
            contype="0" conaffinity="0"/>
    </body>
{robots}
  </worldbody>
</mujoco>
"""

_SCENARIO = """
name = "{name}"
story = "A box robot drives past a ball while a crate slides by."
t_s = {t_s}
duration = {duration}
mode = "kinematic"

[[obstacle]]
name = "ball"
type = "sphere"
size = [0.25]
pos = [1.2, 0.6, 0.25]

[[obstacle]]
name = "crate"
type = "box"
size = [0.2, 0.2, 0.2]
pos = [-1.0, 1.2, 0.2]
[obstacle.motion]
waypoints = [[1.5, 1.2, 0.2]]
speed = 0.6
"""

_ROBOT_SPEC = """
[[robot]]
name = "bot{i}"
model = "box-bot"
skin = "two"
skin_params = {{ rest_length = 0.6 }}
controller = "nsb-arctan"
task = "planar"
[robot.params]
gamma_o = 1.0
gamma_g = 2.0
[robot.path]
points = [[0.0, {y0}], [2.0, {y1}]]
speed = 0.3
"""


def world_xml(n_robots: int = 1) -> str:
    """The scripted world's MJCF."""
    robots = "".join(_ROBOT.format(i=i, y=-1.0 * i) for i in range(n_robots))
    return _WORLD.format(robots=robots)


def scripted_scenario(
    duration: float = 4.0, t_s: float = 0.01, name: str = "scripted", n_robots: int = 1
) -> Scenario:
    """The scripted run's scenario, validated from TOML by the scenario's models."""
    text = _SCENARIO.format(name=name, t_s=t_s, duration=duration)
    text += "".join(_ROBOT_SPEC.format(i=i, y0=-1.0 * i, y1=1.0 - i) for i in range(n_robots))
    return Scenario.model_validate(tomllib.loads(text))


def controller_params(controller: str) -> dict[str, Any]:
    """Typed parameters as :func:`springskin.sim.params_record.controller_params` records them.

    The control law is the registry's (with the scenario's gains, on the box robot's three
    joints); a name the registry does not know (a test's ``"a"``) gets ``nsb-arctan``'s law.
    """
    from types import SimpleNamespace

    from springskin.control import Limits, make_controller
    from springskin.control.params import ControllerParams
    from springskin.sim.params_record import controller_params as recorded

    law = controller if controller in controller_names() else "nsb-arctan"
    flat = {"gamma_o": 1.0, "gamma_g": 2.0} if law.startswith("nsb") else {"gamma_g": 2.0}
    typed = ControllerParams.from_flat(law, flat).for_controller(law)
    ctl = SimpleNamespace(
        skin=SimpleNamespace(
            rest_length=np.array([s[1] for s in SENSORS]),
            threshold=np.array([s[2] for s in SENSORS]),
            range=np.ones(len(SENSORS)),
        ),
        controller=make_controller(
            law,
            n=3,
            limits=Limits(np.ones(3), np.full(3, -5.0), np.full(3, 5.0)),
            dt=0.01,
            task="planar",
            params=typed,
        ),
        params=typed,
    )
    return recorded(ctl)


def scripted_recording(
    duration: float = 4.0,
    t_s: float = 0.01,
    phase: float = 0.0,
    name: str = "scripted",
    n_robots: int = 1,
    controller: str = "nsb-arctan",
) -> Recording:
    """The :class:`Recording` of a scripted motion (replay frames at the recorder's rate).

    Args:
        duration: [s].
        t_s: tick period [s].
        phase: shifts the scripted motion (to tell two controllers apart).
        name: the scenario's name.
        n_robots: robots in the scene.
        controller: the controller recorded for every robot.
    """
    scn = scripted_scenario(duration, t_s, name, n_robots)
    model = mujoco.MjModel.from_xml_string(world_xml(n_robots))
    data = mujoco.MjData(model)
    T = int(round(duration / t_s))
    t = np.arange(T) * t_s
    _, frames = replay_frames(T, t_s)
    G = model.ngeom
    N = len(SENSORS)
    rest = np.array([s[1] for s in SENSORS])

    def body(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

    def geom(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)

    recs = []
    for _ in range(n_robots):
        recs.append(
            {
                "sensor_pos": np.zeros((len(frames), N, 3), np.float32),
                "q": np.zeros((T, 3)),
                "qdot_cmd": np.zeros((T, 3)),
                "qdot": np.zeros((T, 3)),
                "x": np.zeros((T, 3)),
                "x_d": np.zeros((T, 3)),
                "distance": np.full((T, N), np.nan),
                "energy": np.zeros((T, N)),
                "sigma": np.zeros(T),
                "lam": np.zeros(T),
                "d_min": np.full(T, np.nan),
                "active": np.zeros((T, N), bool),
                "failed": np.zeros((T, N), bool),
                "enabled": np.ones((T, N), bool),
                "limited": np.zeros(T, bool),
                "ctrl_us": np.full(T, 20.0),
                "clearance": np.zeros(T),
                "self_clearance": np.full(len(frames), np.inf),
            }
        )
    sensor_body = [np.array([body(f"base{i}"), body(f"arm{i}")]) for i in range(n_robots)]
    geom_pos = np.zeros((len(frames), G, 3), np.float32)
    geom_mat = np.zeros((len(frames), G, 9), np.float32)
    obstacle_pos = np.zeros((T, 1, 3))
    fi = 0
    for k in range(T):
        s = t[k] / duration
        data.mocap_pos[0] = [-1.0 + 2.5 * s, 1.2, 0.2]
        obstacle_pos[k, 0] = data.mocap_pos[0]
        for i, rec in enumerate(recs):
            x_d = np.array([2.0 * s, 1.0 * s, 0.15])
            bump = 0.35 * np.exp(-(((s - 0.6) / 0.12) ** 2))
            q = np.array([x_d[0] + 0.1 * phase, x_d[1] - bump, np.sin(2 * np.pi * s + phase)])
            data.qpos[3 * i : 3 * i + 3] = q
            rec["q"][k] = q
            rec["x"][k] = [q[0], q[1] - 1.0 * i, 0.15]
            rec["x_d"][k] = x_d - [0.0, 1.0 * i, 0.0]
        mujoco.mj_kinematics(model, data)
        for i, rec in enumerate(recs):
            R = data.xmat[sensor_body[i]].reshape(-1, 3, 3)
            sp = np.einsum("kij,kj->ki", R, SENSOR_LOCAL) + data.xpos[sensor_body[i]]
            d = np.linalg.norm(sp - BALL, axis=1) - BALL_R
            rec["distance"][k] = np.where(d < 1.0, d, np.nan)
            rec["energy"][k] = np.where(d < rest, 0.5 * (rest - d) ** 2, 0.0)
            rec["active"][k] = d < rest
            rec["sigma"][k] = rec["energy"][k].sum()
            rec["lam"][k] = float(np.clip(1 - d.min() / 0.6, 0, 1))
            rec["d_min"][k] = d.min() if d.min() < 1.0 else np.nan
            rec["clearance"][k] = d.min()
            if fi < len(frames) and frames[fi] == k:
                rec["sensor_pos"][fi] = sp
        if fi < len(frames) and frames[fi] == k:
            geom_pos[fi] = data.geom_xpos
            geom_mat[fi] = data.geom_xmat
            fi += 1
    owner = np.full(G, -1)
    for g in range(G):
        for i in range(n_robots):
            if model.geom_bodyid[g] in sensor_body[i]:
                owner[g] = i
    robots = [
        RobotRecording(
            name=f"bot{i}",
            index=i,
            controller=controller,
            task="planar",
            frame=f"base{i}",
            model="box-bot",
            joint_names=(f"x{i}", f"y{i}", f"a{i}"),
            joint_types=("slide", "slide", "hinge"),
            q_min=np.array([-5.0, -5.0, -np.pi]),
            q_max=np.array([5.0, 5.0, np.pi]),
            link_names=(f"base{i}", f"arm{i}"),
            bodies={"base": body(f"base{i}"), "arm": body(f"arm{i}")},
            qpos_adr=np.arange(3 * i, 3 * i + 3),
            skin=SkinRecord(
                name="two",
                names=tuple(s[0] for s in SENSORS),
                links=(f"base{i}", f"arm{i}"),
                rest_length=rest.copy(),
                threshold=np.array([s[2] for s in SENSORS]),
                range=np.ones(N),
                enabled=np.ones(N, bool),
                positions=SENSOR_LOCAL.copy(),
                normals=np.array([s[3] for s in SENSORS]),
            ),
            params=controller_params(controller),
            rec=rec,
            events=(),
        )
        for i, rec in enumerate(recs)
    ]
    replay = {
        "t": frames * t_s,
        "geom_pos": geom_pos,
        "geom_mat": geom_mat,
        "geom_type": model.geom_type.copy(),
        "geom_size": model.geom_size.copy(),
        "geom_rgba": model.geom_rgba.copy(),
        "geom_owner": owner,
    }
    return record(
        scenario=scn,
        robots=robots,
        model=model,
        obstacle_names={geom("ball"): "ball", geom("crate"): "crate"},
        obstacle_kinds={geom("ball"): "obstacle", geom("crate"): "obstacle"},
        target_names={},
        mover_bodies=[body("mover")],
        t=t,
        obstacle_pos=obstacle_pos,
        replay=replay,
        wall_time_s=duration / 12.5,
        mode="kinematic",
    )


def scripted_metrics(controller: str, offset: float = 0.0) -> dict[str, Any]:
    """Metrics as ``metrics.json`` holds them, written by hand."""
    return {
        "scenario": "scripted",
        "controller": controller,
        "duration_s": 4.0,
        "steps": 400,
        "collisions": 0,
        "self_collisions": 0,
        "min_clearance_m": 0.12 + offset,
        "min_sensor_distance_m": 0.1 + offset,
        "path_rms_error_m": 0.05 + offset,
        "path_max_error_m": 0.3 + offset,
        "final_error_m": 0.001,
        "return_time_s": None,
        "chattering": 0.0,
        "max_joint_speed": 0.5,
        "joint_limit_violations": 0,
        "control_step_us_median": 20.0,
        "control_step_us_p99": 40.0,
        "realtime_factor": 12.5,
    }


def scripted_figure(path: Path, title: str, seed: int = 0) -> Path:
    """A small PNG (a random walk) standing for one of a run's figures."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rng = np.random.default_rng(seed)
    fig, ax = plt.subplots(figsize=(4, 2.5), dpi=60)
    ax.plot(np.cumsum(rng.normal(size=100)))
    ax.set_title(title)
    fig.savefig(path)
    plt.close(fig)
    return path


@dataclass
class ScriptedRun:
    """What :func:`springskin.report.write_report` takes, for a scripted run under ``out``.

    Attributes:
        out: the run's folder.
        recordings: controller name -> recording, the main one first.
        metrics: the main run's metrics.
        compare: controller name -> metrics, when several controllers ran.
        figures: the PNG files.
    """

    out: Path
    recordings: dict[str, Recording]
    metrics: dict[str, Any]
    compare: dict[str, dict[str, Any]] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)

    def report(self, options: ReplayOptions | None = None) -> ReportFiles:
        """Write the run's report."""
        return write_report(
            self.out,
            self.recordings,
            self.metrics,
            compare=self.compare,
            figures=self.figures,
            options=options,
        )


def scripted_run(
    out: Path,
    controllers: tuple[str, ...] = ("nsb-arctan",),
    n_robots: int = 1,
    duration: float = 4.0,
) -> ScriptedRun:
    """A scripted run of each controller, its metrics and two figures under ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    recs = {
        c: scripted_recording(duration=duration, phase=0.7 * i, n_robots=n_robots, controller=c)
        for i, c in enumerate(controllers)
    }
    per = {c: scripted_metrics(c, 0.01 * i) for i, c in enumerate(controllers)}
    figs = [
        scripted_figure(out / "distance.png", "distance", 0),
        scripted_figure(out / "lambda.png", "lambda", 1),
    ]
    return ScriptedRun(
        out=out,
        recordings=recs,
        metrics=per[controllers[0]],
        compare=per if len(controllers) > 1 else {},
        figures=figs,
    )
