"""Robot files as ROS description packages and MuJoCo Menagerie write them load as published."""

from __future__ import annotations

import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ros_robots import ARM_JOINTS, write_menagerie, write_ros_package
from springskin.controller import SkinController
from springskin.errors import InvalidFile, InvalidName, InvalidParameter
from springskin.robot.coupled import CoupledKinematics
from springskin.robot.files import find_package
from springskin.robot.resolve import RobotFileWarning, choose_frame, resolve_robot


@pytest.fixture(autouse=True)
def _cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SPRINGSKIN_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)


def _quiet(fn, *a, **kw):  # noqa: ANN001, ANN002, ANN003, ANN202
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        return fn(*a, **kw)


def test_a_ros_package_urdf_loads_with_one_line(tmp_path: Path) -> None:
    urdf = write_ros_package(tmp_path / "ws")
    with pytest.warns(RobotFileWarning) as caught:
        ctl = SkinController(urdf, skin="auto:24", task="position")
    text = " ".join(str(w.message) for w in caught)
    assert "forearm_roll" in text  # the joint without a speed limit is named
    assert "'gripper_tcp' chosen by name" in text and "tool0" in text  # and the frame's choice
    assert "antenna_link" in text and "wrist_link" in text  # the repaired inertias are named
    rm = ctl.robot
    # the mimic follower is not controlled; every other joint is
    assert "finger_r" not in rm.info.joint_names and "finger_l" in rm.info.joint_names
    assert rm.n == 8 and ctl.n == 8 and isinstance(ctl.kin, CoupledKinematics)
    assert rm.info.ee_site == "gripper_tcp"  # by name (tcp first), not the deepest finger
    # the .dae in millimetres came in metres: the forearm is 0.28 m long
    fore = rm.model.body("forearm_link").id
    g = int(np.flatnonzero(rm.model.geom_bodyid == fore)[0])
    assert rm.model.geom_aabb[g, 3:] * 2 == pytest.approx([0.06, 0.06, 0.28], abs=1e-6)
    # speed limits per joint: the file's, and the default for forearm_roll alone
    by = dict(zip(rm.info.joint_names, rm.qdot_max, strict=True))
    assert by["torso_lift"] == 0.05 and by["wrist_pitch"] == 2.0 and by["forearm_roll"] == 1.0
    sources = dict(zip(rm.info.joint_names, rm.qdot_source, strict=True))
    assert sources["forearm_roll"].startswith("default") and "URDF" in sources["elbow"]


def test_package_paths_are_found_every_documented_way(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    urdf = write_ros_package(tmp_path / "ws")
    pkg = urdf.parent.parent
    moved = tmp_path / "elsewhere" / "robot.urdf"  # not under its package any more
    moved.parent.mkdir()
    moved.write_text(urdf.read_text())
    with pytest.raises(InvalidFile, match=r"package 'rosarm_description' not found.*packages ="):
        _quiet(resolve_robot, moved)
    # the folders above the file
    assert find_package("rosarm_description", urdf)[0] == pkg
    # a packages table (relative to the robot file)
    rm = _quiet(
        resolve_robot, moved, packages={"rosarm_description": "../ws/src/rosarm_description"}
    )
    assert rm.file.packages["rosarm_description"].resolve() == pkg.resolve()
    # ROS_PACKAGE_PATH: a folder holding the package
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "ws" / "src"))
    assert find_package("rosarm_description", moved)[0] == pkg
    _quiet(resolve_robot, moved)
    monkeypatch.delenv("ROS_PACKAGE_PATH")
    # AMENT_PREFIX_PATH: share/NAME of an install prefix
    share = tmp_path / "install" / "share"
    share.mkdir(parents=True)
    (share / "rosarm_description").symlink_to(pkg, target_is_directory=True)
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "install"))
    assert find_package("rosarm_description", moved)[0] == share / "rosarm_description"


def test_converted_meshes_are_cached_by_content(tmp_path: Path) -> None:
    urdf = write_ros_package(tmp_path / "ws")
    _quiet(resolve_robot, urdf)
    cached = sorted((tmp_path / "cache" / "meshes").glob("*.stl"))
    assert len(cached) == 2  # the two .dae collision meshes; the STL is used as it is
    stamp = [p.stat().st_mtime_ns for p in cached]
    _quiet(resolve_robot, urdf)
    assert [p.stat().st_mtime_ns for p in cached] == stamp  # not converted again


def test_a_link_mujoco_refuses_is_named_with_its_whole_message(tmp_path: Path) -> None:
    bad = tmp_path / "bad.urdf"
    bad.write_text(
        '<robot name="bad"><link name="a"><collision><geometry><box size="0.1 0.1 0.1"/>'
        '</geometry></collision></link><link name="b"><collision><geometry>'
        '<mesh filename="b.stl"/></geometry></collision></link>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
        '<limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>'
    )
    (tmp_path / "b.stl").write_text("solid b\nendsolid b\n")  # an STL without triangles
    with pytest.raises(InvalidFile) as err:
        _quiet(resolve_robot, bad)
    assert "MuJoCo cannot compile it" in str(err.value) and ";" in str(err.value)


def test_mimic_joints_follow_their_leader_in_the_kinematics(tmp_path: Path) -> None:
    rm = _quiet(resolve_robot, write_ros_package(tmp_path / "ws"))
    E, c = rm.coupling
    m = rm.model
    fl, fr = (int(m.jnt_qposadr[m.joint(j).id]) for j in ("finger_l", "finger_r"))
    lead = rm.info.joint_names.index("finger_l")
    assert E[fr, lead] == 1.0 and E[fl, lead] == 1.0 and c[fr] == 0.0
    ctl = _quiet(SkinController, rm, skin="auto:24")
    q = np.zeros(rm.n)
    q[lead] = 0.02
    sp = ctl.prepare(q)
    # finite differences of the right finger's sensors over the leader's joint
    on_right = [k for k, lk in enumerate(ctl.skin.links) if lk in ("finger_right", "finger_left")]
    if not on_right:
        pytest.skip("no sensor on a finger in this layout")
    h = 1e-6
    q2 = q.copy()
    q2[lead] += h
    p2 = ctl.kin.sensor_points(q2, ctl.skin).pos
    fd = (p2 - sp.pos) / h
    assert np.allclose(fd[on_right], sp.jac[on_right][:, :, lead], atol=1e-5)
    # the follower moved in the model exactly as the constraint says
    d = ctl.kin.data
    assert d.qpos[fr] == pytest.approx(0.02 + h)


def test_joints_and_locked_choose_what_is_driven(tmp_path: Path) -> None:
    urdf = write_ros_package(tmp_path / "ws")
    rm = _quiet(resolve_robot, urdf, joints=ARM_JOINTS, locked={"torso_lift": 0.1})
    assert rm.info.joint_names == tuple(ARM_JOINTS) and rm.coupling is None
    assert rm.joints.locked == {"torso_lift": 0.1, "finger_l": 0.0, "finger_r": 0.0}
    assert rm.model.njnt == len(ARM_JOINTS)
    # the torso is welded 0.1 m up: the shoulder sits at 0.1 (base) + 0.1 (lift) + 0.55
    d = mujoco.MjData(rm.model)
    mujoco.mj_kinematics(rm.model, d)
    assert d.xpos[rm.model.body("shoulder_link").id][2] == pytest.approx(0.75)
    with pytest.raises(InvalidName, match="elbw"):
        _quiet(resolve_robot, urdf, joints=["elbw"])
    with pytest.raises(InvalidParameter, match="finger_r.*mimic"):
        _quiet(resolve_robot, urdf, joints=["finger_r"])
    with pytest.raises(InvalidParameter, match=r"locked\.torso_lift"):
        _quiet(resolve_robot, urdf, joints=ARM_JOINTS, locked={"torso_lift": 0.5})


def test_the_default_frame_is_chosen_by_name_and_lists_the_candidates(tmp_path: Path) -> None:
    rm = _quiet(resolve_robot, write_ros_package(tmp_path / "ws"))
    frame, candidates, why = choose_frame(rm.model)
    assert frame == "gripper_tcp" and "tcp" in why
    assert {"gripper_tcp", "tool0", "gripper_base"} <= set(candidates)
    assert not any("finger" in c for c in candidates)
    assert any("candidates" in n for n in rm.notes)
    # without any such name: the last body before the chain branches (not a finger)
    xml = """<mujoco><worldbody><body name="a"><joint/><geom size="0.1"/>
      <body name="palm" pos="0 0 0.3"><joint/><geom size="0.05"/>
        <body name="f1" pos="0 0.02 0.1"><joint type="slide"/><geom size="0.01"/></body>
        <body name="f2" pos="0 -0.02 0.1"><joint type="slide"/><geom size="0.01"/></body>
      </body></body></worldbody></mujoco>"""
    assert choose_frame(mujoco.MjModel.from_xml_string(xml))[0] == "palm"


def test_a_planar_base_gives_a_fixed_urdf_three_base_joints_with_their_own_limits(
    tmp_path: Path,
) -> None:
    urdf = write_ros_package(tmp_path / "ws")
    rm = _quiet(
        resolve_robot, urdf, base="planar", joints=["base_x", "base_y", "base_yaw", *ARM_JOINTS]
    )
    assert rm.info.joint_names[:3] == ("base_x", "base_y", "base_yaw")
    assert rm.qdot_max[:3].tolist() == [0.8, 0.8, 1.0]
    assert rm.qdot_source[0] == "planar base default"
    assert rm.info.base_site == "base_link"
    by = dict(zip(rm.info.joint_names, rm.qdot_max, strict=True))
    assert by["elbow"] == 1.5  # the file's own limits are kept


def test_a_menagerie_style_mjcf_loads_with_one_line(tmp_path: Path) -> None:
    xml = write_menagerie(tmp_path)
    ctl = _quiet(SkinController, xml, skin="auto:24", task="position")
    rm = ctl.robot
    assert rm.info.joint_names == ("shoulder_pan", "shoulder_lift", "elbow", "wrist_pitch")
    assert ctl.frame == "attachment_site"
    # the visual-only geom carries no sensor: every sensor sits on a collidable geom's body
    m = rm.model
    for link in set(ctl.skin.links):
        gs = np.flatnonzero(m.geom_bodyid == m.body(link).id)
        assert any(m.geom_contype[g] or m.geom_conaffinity[g] for g in gs)
    assert any(".dae" in n for n in rm.notes)


def test_a_jointed_link_without_inertial_or_geometry_is_repaired(tmp_path: Path) -> None:
    urdf = tmp_path / "fake.urdf"
    urdf.write_text(
        '<robot name="fake"><link name="a"><collision><geometry><box size="0.1 0.1 0.1"/>'
        '</geometry></collision></link><link name="virtual"/>'
        '<link name="b"><collision><geometry><sphere radius="0.05"/></geometry></collision>'
        '<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" '
        'iyz="0"/></inertial></link>'
        '<joint name="j1" type="revolute"><parent link="a"/><child link="virtual"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>'
        '<joint name="j2" type="revolute"><parent link="virtual"/><child link="b"/>'
        '<origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>'
        '<limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>'
    )
    with pytest.warns(RobotFileWarning, match="'virtual'"):
        rm = resolve_robot(urdf)
    assert rm.info.joint_names == ("j1", "j2")
    assert rm.model.body_mass[rm.model.body("virtual").id] == pytest.approx(1e-3)
