"""Shared fixtures for the robot tests: the youBot model, its kinematics and skins."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from springskin.robot.kinematics import DHKinematics, MujocoKinematics
from springskin.robot.model import RobotInfo, load_model, robot_info
from springskin.robot.skin import Skin, auto_layout, preset


@pytest.fixture(scope="session")
def model() -> mujoco.MjModel:
    return load_model("youbot")


@pytest.fixture(scope="session")
def info(model: mujoco.MjModel) -> RobotInfo:
    return robot_info("youbot", model)


@pytest.fixture(scope="session", params=["kernel", "numpy"])
def mjk(request: pytest.FixtureRequest) -> MujocoKinematics:
    """The youBot's kinematics, once with the compiled kernels and once the numpy reference.

    Every behavioural test that takes it checks the numpy reference on its own merits, not
    only against the kernel (tests/robot/test_kinematics_kernel.py compares the two).
    """
    kin = MujocoKinematics("youbot", jit=request.param == "kernel")
    if kin.jit != (request.param == "kernel"):
        pytest.fail(f"the {request.param} kinematics could not be built")
    return kin


@pytest.fixture(scope="session")
def dhk() -> DHKinematics:
    return DHKinematics()


@pytest.fixture(scope="session")
def full17(info: RobotInfo) -> Skin:
    return preset("full17", info.link_names)


@pytest.fixture(scope="session")
def auto_skin(model: mujoco.MjModel, info: RobotInfo) -> Skin:
    """Sensors spread over every link of the robot (the base's parts, the arm, the gripper)."""
    return auto_layout(model, info.link_names, 60, seed=7)


@pytest.fixture(scope="session")
def geom_sdf():
    """Signed distance [m] of world points to one geom of a posed model, exact for primitives."""
    return signed_distance


def _sdf_local(gtype: int, size: np.ndarray, p: np.ndarray) -> np.ndarray:
    p = np.atleast_2d(p)
    if gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
        return np.linalg.norm(p, axis=1) - size[0]
    if gtype == mujoco.mjtGeom.mjGEOM_BOX:
        d = np.abs(p) - size[:3]
        return np.linalg.norm(np.maximum(d, 0.0), axis=1) + np.minimum(d.max(axis=1), 0.0)
    if gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
        z = np.clip(p[:, 2], -size[1], size[1])
        return np.linalg.norm(p - np.outer(z, [0.0, 0.0, 1.0]), axis=1) - size[0]
    if gtype == mujoco.mjtGeom.mjGEOM_CYLINDER:
        d = np.stack([np.linalg.norm(p[:, :2], axis=1) - size[0], np.abs(p[:, 2]) - size[1]], 1)
        return np.linalg.norm(np.maximum(d, 0.0), axis=1) + np.minimum(d.max(axis=1), 0.0)
    raise NotImplementedError(f"no signed distance for geom type {gtype}")


def signed_distance(
    model: mujoco.MjModel, data: mujoco.MjData, geom: int, points: np.ndarray
) -> np.ndarray:
    """Signed distance of world points (M, 3) to geom ``geom`` at the pose held in ``data``."""
    R = data.geom_xmat[geom].reshape(3, 3)
    local = (np.atleast_2d(points) - data.geom_xpos[geom]) @ R
    return _sdf_local(int(model.geom_type[geom]), model.geom_size[geom], local)
