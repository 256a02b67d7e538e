"""The youBot model carries the seed's joint data, geometry layout and masses."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from springskin.errors import InvalidName
from springskin.robot.model import RobotInfo, load_model, load_spec, model_path

_JOINTS = (
    "base_x",
    "base_y",
    "base_yaw",
    "arm_joint_1",
    "arm_joint_2",
    "arm_joint_3",
    "arm_joint_4",
    "arm_joint_5",
)
#: Seed limits of the arm joints [deg].
_ARM_LIMITS_DEG = [(-169.0, 169.0), (-65.0, 90.0), (-151.0, 146.0), (-102.5, 102.5), (-165, 165)]
#: Seed maximum torques of the arm joints [N m].
_ARM_TORQUE = [9.5, 9.5, 6.0, 2.0, 1.0]
#: Seed masses [kg]; the gripper body carries its two welded fingers (0.010 kg each).
_MASSES = {
    "base_link": 19.803,
    "wheel_fl": 1.40,
    "wheel_fr": 1.40,
    "wheel_bl": 1.40,
    "wheel_br": 1.40,
    "plate": 2.397,
    "arm_base": 0.961,
    "arm_link_1": 1.390,
    "arm_link_2": 1.318,
    "arm_link_3": 0.821,
    "arm_link_4": 0.769,
    "arm_link_5": 0.687,
    "gripper": 0.199 + 2 * 0.010,
}
#: Seed principal moments of inertia of the arm links [kg m^2].
_INERTIA = {
    "arm_link_1": (0.0029525, 0.0060091, 0.0058821),
    "arm_link_2": (0.0031145, 0.0005843, 0.0031631),
    "arm_link_3": (0.00172767, 0.00041967, 0.0018468),
    "arm_link_4": (0.0006764, 0.0010573, 0.0006610),
    "arm_link_5": (0.0001934, 0.0001602, 0.0000689),
}


def _body(model: mujoco.MjModel, name: str) -> int:
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    assert bid >= 0, name
    return bid


def test_joint_names_and_types(info: RobotInfo) -> None:
    assert info.joint_names == _JOINTS
    assert info.joint_types == ("slide", "slide") + ("hinge",) * 6
    assert info.n == 8


def test_joint_limits_are_the_seeds_in_radians(info: RobotInfo, model: mujoco.MjModel) -> None:
    lo, hi = np.deg2rad(np.array(_ARM_LIMITS_DEG, float)).T
    np.testing.assert_allclose(info.q_min[3:], lo, atol=1e-6)
    np.testing.assert_allclose(info.q_max[3:], hi, atol=1e-6)
    np.testing.assert_array_equal(info.q_min[:3], -np.inf)
    np.testing.assert_array_equal(info.q_max[:3], np.inf)
    np.testing.assert_array_equal(model.jnt_limited[:3], 0)
    np.testing.assert_array_equal(model.jnt_limited[3:], 1)


def test_limits_are_read_only(info: RobotInfo) -> None:
    with pytest.raises(ValueError):
        info.q_min[3] = 0.0


def test_joint_axes_in_their_bodies(model: mujoco.MjModel) -> None:
    axes = {model.joint(j).name: model.jnt_axis[j] for j in range(model.njnt)}
    np.testing.assert_array_equal(axes["base_x"], [1, 0, 0])
    np.testing.assert_array_equal(axes["base_y"], [0, 1, 0])
    np.testing.assert_array_equal(axes["base_yaw"], [0, 0, 1])
    np.testing.assert_array_equal(axes["arm_joint_1"], [0, 0, 1])
    np.testing.assert_array_equal(axes["arm_joint_5"], [0, 0, -1])  # the seed's -z


def test_arm_torque_limits(model: mujoco.MjModel) -> None:
    for j, tau in zip(range(3, 8), _ARM_TORQUE, strict=True):
        assert model.jnt_actfrclimited[j], model.joint(j).name
        np.testing.assert_allclose(model.jnt_actfrcrange[j], [-tau, tau])


def test_link_masses(model: mujoco.MjModel) -> None:
    for name, mass in _MASSES.items():
        assert model.body_mass[_body(model, name)] == pytest.approx(mass, abs=1e-12), name


def test_total_mass(model: mujoco.MjModel) -> None:
    robot = sum(model.body_mass[_body(model, name)] for name in _MASSES)
    assert robot == pytest.approx(33.965, abs=1e-9)
    # The two slide carriers are numerical placeholders: under 0.1 % of the robot.
    carriers = model.body_mass[_body(model, "base_x")] + model.body_mass[_body(model, "base_y")]
    assert 0 < carriers < 1e-3 * robot
    assert model.body_subtreemass[0] == pytest.approx(robot + carriers, abs=1e-9)


@pytest.mark.parametrize("link", sorted(_INERTIA))
def test_arm_link_principal_inertias(model: mujoco.MjModel, link: str) -> None:
    got = np.sort(model.body_inertia[_body(model, link)])
    np.testing.assert_allclose(got, np.sort(_INERTIA[link]), rtol=1e-9)


def test_base_layout(model: mujoco.MjModel) -> None:
    """Body offsets of the seed, in mm from the base frame (84 mm above the floor)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    base = _body(model, "base_link")
    np.testing.assert_allclose(data.xpos[base], [0, 0, 0.084], atol=1e-12)
    for name, off in {
        "wheel_fl": (228, 158, -34),
        "wheel_fr": (228, -158, -34),
        "wheel_bl": (-228, 158, -34),
        "wheel_br": (-228, -158, -34),
        "plate": (-159, 0, 46),
        "arm_base": (143, 0, 46),
    }.items():
        np.testing.assert_allclose(model.body_pos[_body(model, name)], np.array(off) / 1e3)
        assert model.body_parentid[_body(model, name)] == base, name
    # Arm joint 1 sits (24, 0, 115) mm from the arm base frame.
    j1 = data.xpos[_body(model, "arm_link_1")] - data.xpos[_body(model, "arm_base")]
    np.testing.assert_allclose(j1, [0.024, 0.0, 0.115], atol=1e-12)
    # Wheels of radius 0.05 m touch the floor.
    wheel = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wheel_fl")
    assert data.geom_xpos[wheel][2] - model.geom_size[wheel][0] == pytest.approx(0.0, abs=1e-12)


def test_arm_link_lengths(model: mujoco.MjModel) -> None:
    """Joint spacing along the arm: 33, 155, 135, 113.6 mm; gripper base 57.16 mm further."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    chain = ["arm_link_1", "arm_link_2", "arm_link_3", "arm_link_4", "arm_link_5", "gripper"]
    gaps = [
        np.linalg.norm(data.xpos[_body(model, b)] - data.xpos[_body(model, a)])
        for a, b in zip(chain[:-1], chain[1:], strict=True)
    ]
    np.testing.assert_allclose(gaps, [0.033, 0.155, 0.135, 0.1136, 0.05716], atol=1e-12)


def test_link_names_are_the_bodies_with_geometry(info: RobotInfo) -> None:
    assert set(info.link_names) == set(_MASSES)
    assert info.ee_site == "ee" and info.base_site == "base_center"


def test_unknown_robot_is_rejected_with_the_valid_names() -> None:
    for fn in (model_path, load_model, load_spec):
        with pytest.raises(InvalidName, match="youbot"):
            fn("r2d2")


def test_spec_compiles_to_the_same_model(model: mujoco.MjModel) -> None:
    other = load_spec("youbot").compile()
    assert other.nq == model.nq == 8
    np.testing.assert_array_equal(other.body_mass, model.body_mass)


def test_a_q_of_the_wrong_length_is_named() -> None:
    from springskin.errors import SpringskinError
    from springskin.robot.kinematics import MujocoKinematics
    from springskin.robot.skin import preset

    kin = MujocoKinematics("youbot")
    skin = preset("base8", kin.info.link_names)
    for call in (
        lambda: kin.sensor_points([0.0] * 7, skin),
        lambda: kin.tick([0.0] * 7, skin, kin.info.ee_site),
    ):
        with pytest.raises(SpringskinError, match=r"q: expected 8 joint values.*got \(7,\)"):
            call()
    assert kin.sensor_points([0.0] * 8, skin).pos.shape == (8, 3)  # a list is accepted
