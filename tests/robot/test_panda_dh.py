"""The Panda models reproduce the maker's published modified DH table, limits and speeds."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from springskin.robot.model import load_model, model_path
from springskin.robot.panda import panda_xml
from springskin.robot.resolve import resolve_robot

# The published table (Craig's modified DH: a_{i-1}, d_i, alpha_{i-1}), typed in from the
# maker's documentation independently of springskin.robot.panda.
TABLE = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
]
FLANGE = 0.107
Q_MIN = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
Q_MAX = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
QDOT = [2.175] * 4 + [2.61] * 3


def _mdh(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array(
        [
            [ct, -st, 0, a],
            [st * ca, ct * ca, -sa, -d * sa],
            [st * sa, ct * sa, ca, d * ca],
            [0, 0, 0, 1],
        ]
    )


def _frames(q: np.ndarray) -> list[np.ndarray]:
    T = [np.eye(4)]
    for (a, d, alpha), qi in zip(TABLE, q, strict=True):
        T.append(T[-1] @ _mdh(a, d, alpha, qi))
    T.append(T[-1] @ _mdh(0.0, FLANGE, 0.0, 0.0))
    return T


def _site(m: mujoco.MjModel, d: mujoco.MjData, name: str) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = d.site(name).xmat.reshape(3, 3)
    T[:3, 3] = d.site(name).xpos
    return T


@pytest.mark.parametrize("robot", ["panda", "panda-mobile"])
def test_dh_frames_equal_mujoco_sites(robot: str) -> None:
    m = load_model(robot)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(Q_MIN, Q_MAX)
        d.qpos[:] = 0
        d.qpos[-7:] = q
        if robot == "panda-mobile":
            d.qpos[:3] = rng.uniform([-2, -2, -3], [2, 2, 3])
        mujoco.mj_kinematics(m, d)
        base = _site(m, d, "dh0")
        want = _frames(q)
        names = [f"dh{i}" for i in range(8)] + ["flange"]
        for name, T in zip(names, want, strict=True):
            got = np.linalg.inv(base) @ _site(m, d, name)
            assert np.allclose(got, T, atol=1e-9), name


@pytest.mark.parametrize("robot", ["panda", "panda-mobile"])
def test_limits_and_speeds_are_the_published_ones(robot: str) -> None:
    r = resolve_robot(robot)
    assert np.allclose(r.info.q_min[-7:], Q_MIN) and np.allclose(r.info.q_max[-7:], Q_MAX)
    assert np.allclose(r.qdot_max[-7:], QDOT)
    if robot == "panda-mobile":
        assert r.info.joint_names[:3] == ("base_x", "base_y", "base_yaw")
        assert r.info.joint_types[:3] == ("slide", "slide", "hinge")
    assert r.info.ee_site == "ee"


def test_the_ready_pose_puts_the_tool_where_the_maker_says() -> None:
    m = load_model("panda")
    d = mujoco.MjData(m)
    d.qpos[:] = [0, -math.pi / 4, 0, -3 * math.pi / 4, 0, math.pi / 2, math.pi / 4]
    mujoco.mj_forward(m, d)
    assert np.allclose(d.site("flange").xpos, [0.3069, 0.0, 0.5903], atol=5e-4)
    assert d.ncon == 0


@pytest.mark.parametrize(("mobile", "name"), [(False, "panda"), (True, "panda-mobile")])
def test_the_shipped_files_are_generated(mobile: bool, name: str) -> None:
    assert model_path(name).read_text() == panda_xml(mobile)
