"""Any robot: MJCF, URDF or MjModel in; unsupported models refused with a clear message."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from springskin.errors import InvalidFile, InvalidName, SpringskinError, UnsupportedRobot
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.resolve import FALLBACK_QDOT_MAX, resolve_robot
from springskin.robot.skin_source import moving_links, resolve_skin

SLIDER = """
<mujoco model="slider">
  <worldbody>
    <body name="cart">
      <joint name="x" type="slide" axis="1 0 0" range="-1 1"/>
      <geom type="box" size=".2 .1 .05"/>
      <body name="pole" pos="0 0 .05">
        <joint name="hinge" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 .5" size=".03"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _model(xml: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(xml)


def test_mjcf_file_limits_and_frame_come_from_the_model(arm3_xml: Path) -> None:
    r = resolve_robot(arm3_xml)
    assert r.info.joint_names == ("j1", "j2", "j3")
    assert r.info.joint_types == ("hinge",) * 3
    # ranges in degrees in the file, radians in the model
    assert np.allclose(r.info.q_max, np.deg2rad([170, 120, 150]))
    assert np.allclose(r.info.q_min, -np.deg2rad([170, 120, 150]))
    assert np.allclose(r.qdot_max, [1.5, 1.5, 2.0])  # the custom numeric qdot_max
    assert r.info.ee_site == "tool"  # a site of FRAME_CANDIDATES
    assert r.info.link_names == ("base", "link1", "link2", "link3")


def test_urdf_keeps_fixed_links_and_reads_velocity_limits(arm2_urdf: Path) -> None:
    r = resolve_robot(arm2_urdf)
    assert r.info.joint_names == ("j1", "j2")
    assert np.allclose(r.qdot_max, [1.2, 1.7])
    assert np.allclose(r.info.q_max, [2.9, 2.0])
    assert r.info.ee_site == "tool"  # the fixed link is a body, and the deepest
    kin = MujocoKinematics(r, jit=False)
    fp = kin.frame_pose(np.zeros(2), "tool")
    assert np.allclose(fp.pos, [0.3, 0.0, 0.4])


@pytest.mark.parametrize("jit", [True, False], ids=["kernel", "numpy"])
def test_a_body_frame_has_the_finite_difference_jacobian(arm2_urdf: Path, jit: bool) -> None:
    kin = MujocoKinematics(resolve_robot(arm2_urdf), jit=jit)
    q = np.array([0.4, -0.7])
    fp = kin.frame_pose(q, "tool")
    h = 1e-6
    for j in range(2):
        dq = np.zeros(2)
        dq[j] = h
        fd = (kin.frame_pose(q + dq, "tool").pos - kin.frame_pose(q - dq, "tool").pos) / (2 * h)
        assert np.allclose(fp.jac[:3, j], fd, atol=1e-7)
    skin = resolve_skin("auto:6", kin.model, kin.info.link_names)
    pts, fp2 = kin.tick(q, skin, "tool")
    assert np.allclose(fp2.pos, fp.pos) and np.allclose(fp2.jac, fp.jac)


def test_an_mjmodel_with_slide_and_hinge_joints() -> None:
    r = resolve_robot(_model(SLIDER))
    assert r.name == "slider"
    assert r.info.joint_types == ("slide", "hinge")
    assert np.array_equal(r.qdot_max, [FALLBACK_QDOT_MAX["slide"], FALLBACK_QDOT_MAX["hinge"]])
    assert r.info.q_min[0] == -1 and r.info.q_min[1] == -np.inf
    assert r.info.ee_site == "pole"  # no candidate site: the deepest body
    with pytest.raises(UnsupportedRobot, match="compiled MjModel"):
        r.spec()


def test_kinematics_of_a_robot_that_is_not_shipped_has_no_raw_key_error() -> None:
    kin = MujocoKinematics("myrobot", model=_model(SLIDER))
    assert kin.info.name == "myrobot" and kin.info.ee_site == "pole"


@pytest.mark.parametrize(
    ("xml", "match"),
    [
        (SLIDER.replace('type="hinge" axis="0 1 0"', 'type="ball"'), "'hinge' is a ball joint"),
        (SLIDER.replace('type="slide" axis="1 0 0" range="-1 1"', 'type="free"'), "free joint"),
        (
            '<mujoco><worldbody><body name="b"><geom size=".1"/></body></worldbody></mujoco>',
            "no joints",
        ),
        (
            '<mujoco><worldbody><body name="b"><joint/><site name="s"/>'
            '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>',
            "no collision geometry",
        ),
    ],
    ids=["ball", "free", "no-joint", "no-geometry"],
)
def test_unsupported_robots_are_refused(xml: str, match: str) -> None:
    with pytest.raises(UnsupportedRobot, match=match):
        resolve_robot(_model(xml))


def test_a_missing_frame_lists_sites_and_bodies(arm3_xml: Path) -> None:
    with pytest.raises(InvalidName, match="unknown frame 'hand'.*link3.*tool"):
        resolve_robot(arm3_xml, frame="hand")
    assert resolve_robot(arm3_xml, frame="link2").info.ee_site == "link2"


def test_bad_paths_and_files(tmp_path: Path) -> None:
    with pytest.raises(InvalidFile, match="no such robot file"):
        resolve_robot(tmp_path / "arm.xml")
    with pytest.raises(InvalidName, match="unknown robot model .*valid: an MJCF.URDF path, panda"):
        resolve_robot("not-a-robot")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body><joint type='bogus'/></body></worldbody></mujoco>")
    with pytest.raises(InvalidFile, match="MuJoCo cannot compile it"):
        resolve_robot(bad)
    wrong = tmp_path / "wrong.xml"
    wrong.write_text(
        SLIDER.replace("</mujoco>", '<custom><numeric name="qdot_max" data="1"/></custom></mujoco>')
    )
    with pytest.raises(InvalidFile, match="expected 2 positive joint speed limits"):
        resolve_robot(wrong)


def test_relative_paths_resolve_against_a_folder(arm3_xml: Path) -> None:
    r = resolve_robot("robots/arm3.xml", base_dir=arm3_xml.parent.parent)
    assert r.source == arm3_xml


def test_auto_skin_covers_only_moving_links(arm3_xml: Path) -> None:
    r = resolve_robot(arm3_xml)
    assert moving_links(r.model, r.info.link_names) == ("link1", "link2", "link3")
    skin = resolve_skin("auto:24", r.model, r.info.link_names)
    assert len(skin) == 24 and set(skin.links) <= {"link1", "link2", "link3"}
    assert len(set(skin.links)) == 3
    with pytest.raises(SpringskinError, match="auto:N"):
        resolve_skin("auto:0", r.model, r.info.link_names)
