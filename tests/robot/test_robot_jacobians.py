"""Every Jacobian springskin uses against central finite differences, and MuJoCo against DH.

One generic check (:func:`fd_jacobian`) covers sensor points and frames, for both kinematics.
Angular velocity columns come from finite differences of the rotation:
R(q + h e_j) R(q - h e_j)^T = exp(2h [w_j]x) + O(h^3), so w_j = vee(log(.)) / 2h.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.robot.kinematics import DHKinematics, MujocoKinematics
from springskin.robot.model import robot_info
from springskin.robot.skin import Skin

_INFO = robot_info("youbot")
_H = 1e-6
_FD_TOL = 2e-7  # central differences: O(h^2) truncation plus eps/h round-off
_AGREE_TOL = 1e-9
_ARM = {"arm_link_1", "arm_link_2", "arm_link_3", "arm_link_4", "arm_link_5", "gripper"}


def _bounded(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


@st.composite
def configurations(draw: st.DrawFn) -> np.ndarray:
    q = [draw(_bounded(-5.0, 5.0)), draw(_bounded(-5.0, 5.0)), draw(_bounded(-20.0, 20.0))]
    q += [draw(_bounded(lo, hi)) for lo, hi in zip(_INFO.q_min[3:], _INFO.q_max[3:], strict=True)]
    return np.array(q)


_SETTINGS = settings(max_examples=60, deadline=None)


def fd_jacobian(f: Callable[[np.ndarray], np.ndarray], q: np.ndarray, h: float = _H) -> np.ndarray:
    """Central-difference Jacobian of f: R^n -> R^(...): shape (..., n)."""
    cols = []
    for j in range(len(q)):
        dq = np.zeros_like(q)
        dq[j] = h
        cols.append((f(q + dq) - f(q - dq)) / (2 * h))
    return np.stack(cols, axis=-1)


def _vee_log(R: np.ndarray) -> np.ndarray:
    """The rotation vector of R (the log map), for angles below pi."""
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2
    return w if angle < 1e-12 else w * angle / np.sin(angle)


def fd_angular_jacobian(
    rot: Callable[[np.ndarray], np.ndarray], q: np.ndarray, h: float = _H
) -> np.ndarray:
    """(3, n) world angular-velocity Jacobian of a rotation-valued function of q."""
    cols = []
    for j in range(len(q)):
        dq = np.zeros_like(q)
        dq[j] = h
        cols.append(_vee_log(rot(q + dq) @ rot(q - dq).T) / (2 * h))
    return np.stack(cols, axis=-1)


def test_the_fd_check_catches_a_wrong_jacobian(mjk: MujocoKinematics, full17: Skin) -> None:
    """Sanity of the check itself: a perturbed column is detected."""
    q = np.array([0.3, -0.2, 0.7, 0.4, 0.5, -0.9, 0.6, 1.1])
    jac = mjk.sensor_points(q, full17).jac.copy()
    num = fd_jacobian(lambda x: mjk.sensor_points(x, full17).pos, q)
    np.testing.assert_allclose(jac, num, atol=_FD_TOL)
    jac[12, 1, 5] += 1e-5
    assert np.abs(jac - num).max() > 10 * _FD_TOL
    R = mjk.frame_pose(q, "ee").R
    np.testing.assert_allclose(_vee_log(R @ R.T), 0.0, atol=1e-15)


@pytest.fixture(scope="module", params=["mujoco-kernel", "mujoco-numpy", "dh"])
def kin(request: pytest.FixtureRequest, dhk: DHKinematics):
    if request.param == "dh":
        return dhk
    return MujocoKinematics("youbot", jit=request.param == "mujoco-kernel")


@pytest.fixture(scope="module", params=["full17", "auto_skin"])
def skin(request: pytest.FixtureRequest) -> Skin:
    return request.getfixturevalue(request.param)


@_SETTINGS
@given(q=configurations())
def test_sensor_jacobians_match_finite_differences(kin, skin: Skin, q: np.ndarray) -> None:
    pts = kin.sensor_points(q, skin)
    assert pts.jac.shape == (len(skin), 3, 8)
    num = fd_jacobian(lambda x: kin.sensor_points(x, skin).pos, q)
    np.testing.assert_allclose(pts.jac, num, rtol=0, atol=_FD_TOL)


@_SETTINGS
@given(q=configurations())
def test_sensor_normals_are_unit_and_move_with_their_link(kin, skin: Skin, q: np.ndarray) -> None:
    pts = kin.sensor_points(q, skin)
    np.testing.assert_allclose(np.linalg.norm(pts.normal, axis=1), 1.0, atol=1e-12)
    # d n / dq_j = w_j x n with w_j the link's angular-velocity column (zero for slides).
    dn = fd_jacobian(lambda x: kin.sensor_points(x, skin).normal, q)
    moving = np.abs(dn).max(axis=(0, 1))
    assert moving[0] < _FD_TOL and moving[1] < _FD_TOL, "slides do not turn the normals"


@pytest.mark.parametrize("frame", ["ee", "base_center", "dh8", "dh5"])
@_SETTINGS
@given(q=configurations())
def test_frame_jacobians_match_finite_differences(kin, frame: str, q: np.ndarray) -> None:
    fp = kin.frame_pose(q, frame)
    assert fp.jac.shape == (6, 8)
    lin = fd_jacobian(lambda x: kin.frame_pose(x, frame).pos, q)
    ang = fd_angular_jacobian(lambda x: kin.frame_pose(x, frame).R, q)
    np.testing.assert_allclose(fp.jac[:3], lin, rtol=0, atol=_FD_TOL, err_msg="linear")
    np.testing.assert_allclose(fp.jac[3:], ang, rtol=0, atol=_FD_TOL, err_msg="angular")
    np.testing.assert_allclose(fp.R.T @ fp.R, np.eye(3), atol=1e-12)


@_SETTINGS
@given(q=configurations())
def test_mujoco_and_dh_agree_on_sensors(
    mjk: MujocoKinematics, dhk: DHKinematics, skin: Skin, q: np.ndarray
) -> None:
    a, b = mjk.sensor_points(q, skin), dhk.sensor_points(q, skin)
    np.testing.assert_allclose(a.pos, b.pos, rtol=0, atol=_AGREE_TOL, err_msg="positions")
    np.testing.assert_allclose(a.normal, b.normal, rtol=0, atol=_AGREE_TOL, err_msg="normals")
    np.testing.assert_allclose(a.jac, b.jac, rtol=0, atol=_AGREE_TOL, err_msg="Jacobians")


@pytest.mark.parametrize("frame", ["ee", "base_center", *(f"dh{i}" for i in range(9))])
@_SETTINGS
@given(q=configurations())
def test_mujoco_and_dh_agree_on_frames(
    mjk: MujocoKinematics, dhk: DHKinematics, frame: str, q: np.ndarray
) -> None:
    a, b = mjk.frame_pose(q, frame), dhk.frame_pose(q, frame)
    np.testing.assert_allclose(a.pos, b.pos, rtol=0, atol=_AGREE_TOL, err_msg="position")
    np.testing.assert_allclose(a.R, b.R, rtol=0, atol=_AGREE_TOL, err_msg="rotation")
    np.testing.assert_allclose(a.jac, b.jac, rtol=0, atol=_AGREE_TOL, err_msg="Jacobian")


@_SETTINGS
@given(q=configurations())
def test_prismatic_columns_are_the_world_x_and_y_axes(kin, skin: Skin, q: np.ndarray) -> None:
    jac = kin.sensor_points(q, skin).jac
    np.testing.assert_allclose(jac[:, :, 0], np.tile([1.0, 0.0, 0.0], (len(skin), 1)), atol=1e-15)
    np.testing.assert_allclose(jac[:, :, 1], np.tile([0.0, 1.0, 0.0], (len(skin), 1)), atol=1e-15)
    for frame in ("ee", "base_center"):
        J = kin.frame_pose(q, frame).jac
        np.testing.assert_allclose(J[:, 0], [1, 0, 0, 0, 0, 0], atol=1e-15, err_msg=frame)
        np.testing.assert_allclose(J[:, 1], [0, 1, 0, 0, 0, 0], atol=1e-15, err_msg=frame)


@_SETTINGS
@given(q=configurations())
def test_yaw_column_is_z_cross_offset_from_base_origin(kin, skin: Skin, q: np.ndarray) -> None:
    pts = kin.sensor_points(q, skin)
    base = kin.frame_pose(q, "base_center")
    expected = np.cross([0.0, 0.0, 1.0], pts.pos - base.pos)
    np.testing.assert_allclose(pts.jac[:, :, 2], expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(base.jac[:3, 2], 0.0, atol=1e-12)
    np.testing.assert_allclose(base.jac[3:, 2], [0.0, 0.0, 1.0], atol=1e-12)
    # The base centre sits on the yaw axis, 84 mm above the floor, at (q1, q2).
    np.testing.assert_allclose(base.pos, [q[0], q[1], 0.084], atol=1e-12)


@_SETTINGS
@given(q=configurations())
def test_base_sensors_do_not_move_with_the_arm(kin, skin: Skin, q: np.ndarray) -> None:
    jac = kin.sensor_points(q, skin).jac
    on_base = np.array([link not in _ARM for link in skin.links])
    assert on_base.any()
    np.testing.assert_array_equal(jac[on_base][:, :, 3:], 0.0)
