"""What every scene is built from: obstacle dicts, their distances and motion, the youBot's poses.

An obstacle is a dict of the scenario format (``type``, ``size``, ``pos``, optional ``euler``
in degrees and ``motion`` with ``waypoints``, ``speed``, ``start_time``). The robot's collision
geometry is covered by spheres fixed to its links (:func:`robot_hull`); the scene generators
and the feasibility rule measure clearances against those. The youBot's poses, skins and
parameters here are those of the thesis's cases 1 and 4, shared by the random scenes, the
SkinBench families and the trap scenes.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from springskin.robot.ik import reach_with_arm
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.model import robot_info
from springskin.robot.skin import Skin, preset
from springskin.sensing.geometry import point_distances
from springskin.sim.trajectory import PolylineTrajectory
from springskin.sim.world import GEOM_TYPES

__all__ = [
    "RobotHull",
    "arm_ik",
    "box",
    "obstacle_distances",
    "obstacle_positions",
    "position_at",
    "robot_hull",
    "rounded",
    "youbot_kinematics",
    "youbot_skin",
]

#: An obstacle of the scenario format, as a dict.
Obstacle = dict[str, Any]

# The stowed arm of case 1 and the raised arm of case 4 (joints after the base's x, y, yaw).
_ARM_STOWED = (0.0, 1.4, 1.0, 0.5, 0.0)
_ARM_RAISED = (0.0, 1.3, -1.2, 0.6, 0.0)
#: The springs and range of case 1's base8 skin (and of full17 off the sprung arm links).
_BASE_SKIN = {"rest_length": 0.9, "threshold": 0.4, "range": 1.0}
#: The arm's short springs (case 4 has them on links 2 and 3), on these links.
_ARM_SPRING = {"rest_length": 0.25, "threshold": 0.15}
_ARM_SPRUNG = ("arm_link_2", "arm_link_3", "gripper")
_BASE_SENSOR_Z = 0.084  # height of the youBot's base centre and base sensors [m]
#: The whole-body scenes' controller parameters.
_ARM_PARAMS = {"gamma_o": 2.0, "gamma_g": 2.0, "K": 100.0, "eps": 0.05}


def rounded(x: float) -> float:
    """Round a drawn number so that scene files stay readable (0.1 mm is below every tol)."""
    return round(float(x), 4)


def box(name: str, x0: float, x1: float, y0: float, y1: float, h: float = 0.5) -> Obstacle:
    """An axis-aligned box obstacle standing on the floor, from its extent [m]."""
    return {
        "name": name,
        "type": "box",
        "size": [(x1 - x0) / 2, (y1 - y0) / 2, h / 2],
        "pos": [(x0 + x1) / 2, (y0 + y1) / 2, h / 2],
    }


def _rotation(euler_deg: Sequence[float]) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_euler2Quat(q, np.deg2rad(np.asarray(euler_deg, float)), "xyz")
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, q)
    return mat.reshape(3, 3)


def _size3(kind: str, size: Sequence[float]) -> list[float]:
    if kind == "plane":
        return [size[0], size[1], 0.05]
    return list(size) + [0.0] * (3 - len(size))


def obstacle_distances(
    points: np.ndarray, ob: Obstacle, pos: np.ndarray | None = None
) -> np.ndarray:
    """(P,) signed distances from points to an obstacle (at ``pos`` if given, else its own) [m]."""
    res = point_distances(
        points,
        np.array([int(GEOM_TYPES[ob["type"]])]),
        np.array([_size3(ob["type"], ob["size"])], float),
        np.asarray(ob["pos"] if pos is None else pos, float)[None, :],
        _rotation(ob.get("euler", (0.0, 0.0, 0.0)))[None],
    )
    return res.distance[:, 0]


def _trajectory(ob: Obstacle) -> PolylineTrajectory:
    m = ob["motion"]
    return PolylineTrajectory(
        np.vstack([np.asarray(ob["pos"], float), np.asarray(m["waypoints"], float)]),
        speed=m["speed"],
        start_time=m.get("start_time", 0.0),
        loop=m.get("loop", False),
    )


def position_at(ob: Obstacle, t: float) -> np.ndarray:
    """Where an obstacle dict is at time t (its rounded numbers, as the simulation has them)."""
    if ob.get("motion") is None:
        return np.asarray(ob["pos"], float)
    return _trajectory(ob)(t)[0]


def obstacle_positions(ob: Obstacle, times: np.ndarray) -> np.ndarray:
    """(T, 3) positions of an obstacle dict over ``times``."""
    if ob.get("motion") is None:
        return np.tile(np.asarray(ob["pos"], float), (len(times), 1))
    traj = _trajectory(ob)
    return np.array([traj(float(t))[0] for t in times])


# -- the robot ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class RobotHull:
    """Spheres that cover a robot's collision geometry, fixed to its links.

    It has the fields of a skin, so :meth:`MujocoKinematics.sensor_points` places the centres.

    Attributes:
        links: the link of each sphere.
        positions: (P, 3) centres in the link frames [m].
        normals: (P, 3) unused (unit z).
        radii: (P,) radii [m].
    """

    links: tuple[str, ...]
    positions: np.ndarray
    normals: np.ndarray
    radii: np.ndarray


def _geom_points(kind: int, size: np.ndarray) -> tuple[np.ndarray, float]:
    """Centres (in the geom frame) and radius of spheres covering one primitive."""
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return np.zeros((1, 3)), float(size[0])
    if kind in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
        r, h = float(size[0]), float(size[1])
        n = max(1, math.ceil(2 * h / r))
        z = np.linspace(-h + h / n, h - h / n, n)
        pts = np.zeros((n, 3))
        pts[:, 2] = z
        extra = r + h / n if kind == mujoco.mjtGeom.mjGEOM_CAPSULE else math.hypot(r, h / n)
        return pts, extra
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        counts = np.clip(np.round(size[:3] / 0.05), 1, 6).astype(int)
        half = size[:3] / counts
        axes = [
            np.linspace(-s + c, s - c, k) for s, c, k in zip(size[:3], half, counts, strict=True)
        ]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        return grid, float(np.linalg.norm(half))
    # other primitives: their bounding sphere
    return np.zeros((1, 3)), float(np.linalg.norm(size[:3]))


@functools.cache
def robot_hull(robot: str = "youbot") -> RobotHull:
    """The covering spheres of a shipped robot's colliding geoms (its base too)."""
    m = MujocoKinematics(robot).model
    links, pos, radii = [], [], []
    for g in range(m.ngeom):
        body = int(m.geom_bodyid[g])
        if body == 0 or (m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0):
            continue
        pts, r = _geom_points(int(m.geom_type[g]), m.geom_size[g])
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, m.geom_quat[g])
        pts = pts @ mat.reshape(3, 3).T + m.geom_pos[g]
        links += [m.body(body).name] * len(pts)
        pos.append(pts)
        radii += [r] * len(pts)
    positions = np.vstack(pos)
    normals = np.tile([0.0, 0.0, 1.0], (len(positions), 1))
    return RobotHull(tuple(links), positions, normals, np.array(radii))


@functools.cache
def youbot_kinematics() -> MujocoKinematics:
    """The youBot's kinematics, built once."""
    return MujocoKinematics("youbot")


@functools.cache
def youbot_skin(kind: str) -> Skin:
    """``"base"``: case 1's base8 skin; ``"arm"``: full17 with the arm's short springs."""
    links = robot_info("youbot").link_names
    if kind == "base":
        return preset("base8", links).with_params(**_BASE_SKIN)
    per_link = {link: dict(_ARM_SPRING) for link in _ARM_SPRUNG}
    return preset("full17", links).with_params(per_link=per_link, **_BASE_SKIN)


def arm_ik(
    q_seed: np.ndarray, target: np.ndarray, *, iterations: int = 500
) -> tuple[np.ndarray, bool]:
    """The youBot's arm (not its base) moved so its end effector reaches ``target``; if it did."""
    return reach_with_arm(youbot_kinematics(), q_seed, target, iterations=iterations)
