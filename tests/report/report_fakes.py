"""Recording-like objects for the report tests, built without the simulator.

A small inline MJCF world: per robot a base box on two slide joints with a wheel and an arm
capsule on a hinge (two sensors: one on the base, one at the arm's tip), a standing sphere, a
box that moves on a mocap body, a floor. The motion is scripted; the sensors' distances are
the exact distances to the sphere.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import mujoco
import numpy as np

BALL = np.array([1.2, 0.6, 0.25])
BALL_R = 0.25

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
<mujoco model="fake">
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


def world_xml(n_robots: int = 1) -> str:
    robots = "".join(_ROBOT.format(i=i, y=-1.0 * i) for i in range(n_robots))
    return _WORLD.format(robots=robots)


def _robot_spec(i: int) -> SimpleNamespace:
    return SimpleNamespace(
        name=f"bot{i}",
        model="fake",
        skin="two",
        skin_params={"rest_length": 0.6},
        controller="nsb-arctan",
        task="planar",
        params={"gamma_o": 1.0, "gamma_g": 2.0},
        path=SimpleNamespace(points=[[0.0, -1.0 * i], [2.0, 1.0 - i]], speed=0.3),
    )


def _scenario(duration: float, t_s: float, name: str, n_robots: int) -> SimpleNamespace:
    return SimpleNamespace(
        name=name,
        story="A box robot drives past a ball while a crate slides by.",
        t_s=t_s,
        duration=duration,
        mode="kinematic",
        robot=[_robot_spec(i) for i in range(n_robots)],
        obstacle=[
            SimpleNamespace(name="ball", type="sphere", size=[0.25], pos=(1.2, 0.6, 0.25)),
            SimpleNamespace(
                name="crate",
                type="box",
                size=[0.2, 0.2, 0.2],
                pos=(-1.0, 1.2, 0.2),
                motion=SimpleNamespace(waypoints=[(1.5, 1.2, 0.2)], speed=0.6, loop=False),
            ),
        ],
        table=[],
    )


def fake_recording(
    duration: float = 4.0,
    t_s: float = 0.01,
    fps: float = 30.0,
    phase: float = 0.0,
    name: str = "fake",
    n_robots: int = 1,
    controller: str = "nsb-arctan",
) -> SimpleNamespace:
    """A Recording-like namespace of a scripted motion.

    Args:
        duration: [s].
        t_s: tick period [s].
        fps: replay frames per second.
        phase: shifts the scripted motion (to tell two controllers apart).
        name: the scenario's name.
        n_robots: robots in the scene.
        controller: the controller's name recorded for every robot.
    """
    model = mujoco.MjModel.from_xml_string(world_xml(n_robots))
    data = mujoco.MjData(model)
    T = int(round(duration / t_s))
    t = np.arange(T) * t_s
    every = max(1, int(round(1.0 / (fps * t_s))))
    frames = np.arange(0, T, every)
    G = model.ngeom

    def body(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

    robots = []
    for i in range(n_robots):
        rec = {
            "q": np.zeros((T, 3)),
            "qdot_cmd": np.zeros((T, 3)),
            "x": np.zeros((T, 3)),
            "x_d": np.zeros((T, 3)),
            "distance": np.full((T, 2), np.nan),
            "energy": np.zeros((T, 2)),
            "sigma": np.zeros(T),
            "lam": np.zeros(T),
            "sensor_pos": np.zeros((len(frames), 2, 3), np.float32),
        }
        skin = SimpleNamespace(names=("front", "tip"), rest_length=np.array([0.6, 0.4]))
        robots.append(SimpleNamespace(name=f"bot{i}", skin=skin, rec=rec))
    sensor_body = [np.array([body(f"base{i}"), body(f"arm{i}")]) for i in range(n_robots)]
    sensor_local = np.array([[0.3, 0.0, 0.0], [0.0, 0.0, 0.5]])
    geom_pos = np.zeros((len(frames), G, 3), np.float32)
    geom_mat = np.zeros((len(frames), G, 9), np.float32)
    fi = 0
    for k in range(T):
        s = t[k] / duration
        data.mocap_pos[0] = [-1.0 + 2.5 * s, 1.2, 0.2]
        for i, run in enumerate(robots):
            x_d = np.array([2.0 * s, 1.0 * s, 0.15])
            bump = 0.35 * np.exp(-(((s - 0.6) / 0.12) ** 2))
            q = np.array([x_d[0] + 0.1 * phase, x_d[1] - bump, np.sin(2 * np.pi * s + phase)])
            data.qpos[3 * i : 3 * i + 3] = q
            run.rec["q"][k] = q
            run.rec["x"][k] = [q[0], q[1] - 1.0 * i, 0.15]
            run.rec["x_d"][k] = x_d - [0.0, 1.0 * i, 0.0]
        mujoco.mj_kinematics(model, data)
        for i, run in enumerate(robots):
            R = data.xmat[sensor_body[i]].reshape(-1, 3, 3)
            sp = np.einsum("kij,kj->ki", R, sensor_local) + data.xpos[sensor_body[i]]
            d = np.linalg.norm(sp - BALL, axis=1) - BALL_R
            rest = run.skin.rest_length
            run.rec["distance"][k] = np.where(d < 1.0, d, np.nan)
            run.rec["energy"][k] = np.where(d < rest, 0.5 * (rest - d) ** 2, 0.0)
            run.rec["lam"][k] = float(np.clip(1 - d.min() / 0.6, 0, 1))
            if fi < len(frames) and frames[fi] == k:
                run.rec["sensor_pos"][fi] = sp
        if fi < len(frames) and frames[fi] == k:
            geom_pos[fi] = data.geom_xpos
            geom_mat[fi] = data.geom_xmat
            fi += 1
    owner = np.full(G, -1)
    for g in range(G):
        for i in range(n_robots):
            if model.geom_bodyid[g] in sensor_body[i]:
                owner[g] = i
    replay = {
        "t": frames * t_s,
        "geom_pos": geom_pos,
        "geom_mat": geom_mat,
        "geom_type": model.geom_type.copy(),
        "geom_size": model.geom_size.copy(),
        "geom_rgba": model.geom_rgba.copy(),
        "geom_owner": owner,
    }
    return SimpleNamespace(
        scenario=_scenario(duration, t_s, name, n_robots),
        controller_names=[controller] * n_robots,
        t=t,
        robots=robots,
        replay=replay,
        world=SimpleNamespace(model=model),
    )


def fake_metrics(controller: str, offset: float = 0.0) -> dict:
    return {
        "scenario": "fake",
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


def fake_figure(path: Path, title: str, seed: int = 0) -> Path:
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


def fake_result(
    out: Path,
    controllers: tuple[str, ...] = ("nsb-arctan",),
    n_robots: int = 1,
    duration: float = 4.0,
) -> SimpleNamespace:
    """A RunResult-like namespace with fake recordings, metrics and two figures under ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    recs = {
        c: fake_recording(duration=duration, phase=0.7 * i, n_robots=n_robots, controller=c)
        for i, c in enumerate(controllers)
    }
    per = {c: fake_metrics(c, 0.01 * i) for i, c in enumerate(controllers)}
    figs = [
        fake_figure(out / "distance.png", "distance", 0),
        fake_figure(out / "lambda.png", "lambda", 1),
    ]
    return SimpleNamespace(
        out=out,
        metrics=per[controllers[0]],
        recordings=recs,
        compare=per if len(controllers) > 1 else {},
        figures=figs,
    )
