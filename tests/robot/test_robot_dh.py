"""The MuJoCo model reproduces the thesis's Denavit-Hartenberg table exactly.

The sites dh0..dh8 of the MJCF must be the DH frames 0..8 of springskin.robot.dh for every q.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.robot.dh import YOUBOT_DH, youbot_dh_chain
from springskin.robot.model import load_model, robot_info

_MODEL = load_model("youbot")
_INFO = robot_info("youbot", _MODEL)
_CHAIN = youbot_dh_chain()
_SITES = [mujoco.mj_name2id(_MODEL, mujoco.mjtObj.mjOBJ_SITE, f"dh{i}") for i in range(9)]
_TOL = 1e-9


def _bounded(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


@st.composite
def configurations(draw: st.DrawFn) -> np.ndarray:
    """q inside the limits: base x, y in [-5, 5] m, any yaw, arm joints within their ranges."""
    q = [draw(_bounded(-5.0, 5.0)), draw(_bounded(-5.0, 5.0)), draw(_bounded(-20.0, 20.0))]
    q += [draw(_bounded(lo, hi)) for lo, hi in zip(_INFO.q_min[3:], _INFO.q_max[3:], strict=True)]
    return np.array(q)


def _mujoco_sites(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    data = mujoco.MjData(_MODEL)
    data.qpos[:] = q
    mujoco.mj_kinematics(_MODEL, data)
    return data.site_xpos[_SITES].copy(), data.site_xmat[_SITES].reshape(-1, 3, 3).copy()


def test_there_is_one_site_per_dh_frame() -> None:
    assert len(YOUBOT_DH) == 8
    assert all(s >= 0 for s in _SITES)


@settings(max_examples=400, deadline=None)
@given(configurations())
def test_dh_frames_equal_mujoco_sites(q: np.ndarray) -> None:
    T = _CHAIN.frames(q)
    pos, R = _mujoco_sites(q)
    np.testing.assert_allclose(T[:, :3, 3], pos, rtol=0, atol=_TOL, err_msg="origins")
    np.testing.assert_allclose(T[:, :3, 2], R[:, :, 2], rtol=0, atol=_TOL, err_msg="z axes")
    np.testing.assert_allclose(T[:, :3, :3], R, rtol=0, atol=_TOL, err_msg="rotations")


@settings(max_examples=100, deadline=None)
@given(configurations())
def test_joint_j_acts_along_dh_axis_z_j_minus_1(q: np.ndarray) -> None:
    """MuJoCo's joint axes and anchors sit on the DH joint axes z_{j-1} through o_{j-1}."""
    data = mujoco.MjData(_MODEL)
    data.qpos[:] = q
    mujoco.mj_kinematics(_MODEL, data)
    T = _CHAIN.frames(q)
    for j in range(8):
        z, o = T[j, :3, 2], T[j, :3, 3]
        np.testing.assert_allclose(data.xaxis[j], z, atol=_TOL, err_msg=f"joint {j + 1} axis")
        if not YOUBOT_DH[j].prismatic:
            off = np.cross(data.xanchor[j] - o, z)
            np.testing.assert_allclose(off, 0.0, atol=_TOL, err_msg=f"joint {j + 1} anchor")


def test_zero_pose_matches_the_seed_description() -> None:
    """q = 0: arm stretched horizontally 0.147 m above frame 0, the last link pointing down."""
    T = _CHAIN.frames(np.zeros(8))
    np.testing.assert_allclose(T[0, :3, :3], np.array([[0, 0, 1], [0, -1, 0], [1, 0, 0]]), atol=0)
    np.testing.assert_allclose(T[0, :3, 3], [0.0, 0.0, 0.098], atol=1e-15)
    # z0, z1: the horizontal base axes X_w, Y_w; z2: the vertical yaw axis.
    np.testing.assert_allclose(T[0, :3, 2], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(T[1, :3, 2], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(T[2, :3, 2], [0, 0, 1], atol=1e-15)
    # Arm joints 2..4 (q5..q7): the links lie along +X_w at the height of joint 2.
    reach = 0.167 + 0.033
    for i, length in zip((4, 5, 6), (0.0, 0.155, 0.135), strict=True):
        reach += length
        np.testing.assert_allclose(T[i, :3, 3], [reach, 0.0, 0.245], atol=1e-12)
    np.testing.assert_allclose(T[7, :3, 3], [0.49, 0.0, 0.245], atol=1e-12)
    np.testing.assert_allclose(T[8, :3, 3], [0.49, 0.0, 0.245 - 0.2175], atol=1e-12)
    np.testing.assert_allclose(T[8, :3, 2], [0.0, 0.0, -1.0], atol=1e-12)


@pytest.mark.parametrize(("joint", "index"), [("arm_joint_2", 4), ("arm_joint_3", 5)])
def test_positive_arm_joints_lift_the_links(joint: str, index: int) -> None:
    q = np.zeros(8)
    z0 = _CHAIN.frames(q)[8, 2, 3]
    q[index] = 0.3
    assert _CHAIN.frames(q)[8, 2, 3] > z0 + 0.01, joint
    pos, _ = _mujoco_sites(q)
    assert pos[8, 2] > z0 + 0.01, joint
