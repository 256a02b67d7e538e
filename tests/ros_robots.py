"""Robot files written the way ROS description packages and MuJoCo Menagerie write them.

Everything is generated into a test's tmp folder; nothing is downloaded.

``write_ros_package(root)`` writes a workspace ``root/src/rosarm_description`` with a
``package.xml`` and ``urdf/rosarm.urdf``: a fixed base, a torso on a prismatic lift, a
six-joint arm, fixed ``tool0`` / ``gripper_base`` / ``gripper_tcp`` links, a two-finger
gripper whose right finger mimics the left, an antenna with a placeholder (zero) inertial, a
wrist whose inertia breaks the triangle inequality, collision meshes as ``package://`` URIs to
COLLADA (``.dae``, one in millimetres) and STL files, and visuals pointing at meshes that do not
exist (as a package installed without its visual meshes). The forearm's collision mesh reaches
back over the elbow into the upper arm, its grandparent: a pair that touches by construction.
The right finger's pad overlaps the left one's at q = 0 (a closed gripper).

``write_menagerie(root)`` writes ``root/rosarm_mj/rosarm.xml``: the same arm as MuJoCo
Menagerie lays its models out (``meshdir``, default classes, an ``<include>``, a keyframe,
position actuators, visual-only geoms, a ``attachment_site``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["ARM_JOINTS", "write_menagerie", "write_ros_package"]

#: The joints a test drives for arm motions (the gripper and torso held).
ARM_JOINTS = ["shoulder_pan", "shoulder_lift", "elbow", "forearm_roll", "wrist_pitch", "wrist_roll"]


def _box(extents, centre, path: Path, scale: float = 1.0) -> None:
    import trimesh

    b = trimesh.creation.box(extents=np.asarray(extents) / scale)
    b.apply_translation(np.asarray(centre) / scale)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".dae":
        b.export(str(path))
        if scale != 1.0:  # a COLLADA file in another unit, as CAD exports write them
            text = path.read_text()
            head = text.index("<asset>") + len("<asset>")
            path.write_text(text[:head] + f'<unit meter="{scale}" name="mm"/>' + text[head:])
    else:
        b.export(str(path))


def _inertial(mass: float, ixx: float, iyy: float | None = None, izz: float | None = None) -> str:
    iyy = ixx if iyy is None else iyy
    izz = ixx if izz is None else izz
    return (
        f'<inertial><origin xyz="0 0 0"/><mass value="{mass}"/><inertia ixx="{ixx}" '
        f'iyy="{iyy}" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial>'
    )


def _link(name: str, geometry: str, inertial: str, origin: str = "0 0 0") -> str:
    vis = (
        f'<visual><geometry><mesh filename="package://rosarm_description/meshes/visual/'
        f'{name}.dae"/></geometry></visual>'
    )
    col = f'<collision><origin xyz="{origin}"/><geometry>{geometry}</geometry></collision>'
    return f'<link name="{name}">{vis}{col}{inertial}</link>'


def _joint(name, kind, parent, child, xyz, axis="0 0 1", lim=None, vel=1.5, extra=""):  # noqa: ANN001, ANN202
    limit = ""
    if kind in ("revolute", "prismatic"):
        lo, hi = lim
        v = "" if vel is None else f' velocity="{vel}"'
        limit = f'<limit lower="{lo}" upper="{hi}" effort="50"{v}/>'
    elif kind == "continuous" and vel is not None:
        limit = f'<limit effort="50" velocity="{vel}"/>'
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>{limit}{extra}</joint>'
    )


def write_ros_package(root: Path) -> Path:
    """Write the ``rosarm_description`` package under ``root/src``; return its URDF."""
    pkg = root / "src" / "rosarm_description"
    (pkg / "urdf").mkdir(parents=True, exist_ok=True)
    (pkg / "package.xml").write_text(
        '<?xml version="1.0"?><package format="3"><name>rosarm_description</name>'
        "<version>1.0.0</version><description>rosarm</description></package>"
    )
    col = pkg / "meshes" / "collision"
    _box([0.3, 0.3, 0.1], [0, 0, 0.05], col / "base.stl")
    _box([0.07, 0.07, 0.32], [0, 0, 0.0], col / "upper_arm.dae")
    _box([0.06, 0.06, 0.28], [0, 0, 0.11], col / "forearm.dae", scale=0.001)
    uri = "package://rosarm_description/meshes/collision/"
    arm_i = _inertial(1.0, 0.01)
    links = [
        _link("base_link", f'<mesh filename="{uri}base.stl"/>', _inertial(5.0, 0.1)),
        _link(
            "torso_link", '<cylinder radius="0.08" length="0.5"/>', _inertial(3, 0.05), "0 0 0.25"
        ),
        _link("antenna_link", '<cylinder radius="0.005" length="0.1"/>', _inertial(0.0, 0.0)),
        _link("shoulder_link", '<sphere radius="0.06"/>', arm_i),
        # the upper arm points up (along z) from the shoulder, its elbow cap at z = 0.3
        _link("upper_arm_link", f'<mesh filename="{uri}upper_arm.dae"/>', arm_i, "0 0 0.15"),
        _link("elbow_link", '<sphere radius="0.03"/>', _inertial(0.3, 0.001)),
        # the forearm mesh starts 3 cm behind the elbow: it reaches into the upper arm
        _link("forearm_link", f'<mesh filename="{uri}forearm.dae"/>', arm_i),
        _link("wrist_link", '<sphere radius="0.035"/>', _inertial(0.3, 1e-6, 1e-6, 1e-3)),
        _link("wrist_roll_link", '<cylinder radius="0.03" length="0.04"/>', _inertial(0.2, 1e-4)),
        '<link name="tool0"/>',
        _link("gripper_base", '<box size="0.04 0.1 0.03"/>', _inertial(0.2, 1e-4), "0 0 0.015"),
        '<link name="gripper_tcp"/>',
        _link("finger_left", '<box size="0.02 0.02 0.06"/>', _inertial(0.05, 1e-5), "0 0.005 0.03"),
        _link(
            "finger_right", '<box size="0.02 0.02 0.06"/>', _inertial(0.05, 1e-5), "0 -0.005 0.03"
        ),
    ]
    pi = 3.14159
    joints = [
        _joint(
            "torso_lift", "prismatic", "base_link", "torso_link", "0 0 0.1", lim=(0, 0.2), vel=0.05
        ),
        _joint("antenna", "fixed", "torso_link", "antenna_link", "-0.05 0 0.55"),
        _joint(
            "shoulder_pan", "revolute", "torso_link", "shoulder_link", "0.1 0 0.55", lim=(-pi, pi)
        ),
        _joint(
            "shoulder_lift",
            "revolute",
            "shoulder_link",
            "upper_arm_link",
            "0 0 0",
            "0 1 0",
            (-2, 2),
        ),
        _joint(
            "elbow", "revolute", "upper_arm_link", "elbow_link", "0 0 0.3", "0 1 0", (-2.6, 2.6)
        ),
        _joint(
            "forearm_roll",
            "revolute",
            "elbow_link",
            "forearm_link",
            "0 0 0",
            "0 0 1",
            (-3, 3),
            vel=None,
        ),
        _joint(
            "wrist_pitch",
            "revolute",
            "forearm_link",
            "wrist_link",
            "0 0 0.25",
            "0 1 0",
            (-2, 2),
            vel=2.0,
        ),
        _joint("wrist_roll", "continuous", "wrist_link", "wrist_roll_link", "0 0 0.07", vel=2.0),
        _joint("flange", "fixed", "wrist_roll_link", "tool0", "0 0 0.02"),
        _joint("gripper_mount", "fixed", "tool0", "gripper_base", "0 0 0"),
        _joint("tcp", "fixed", "gripper_base", "gripper_tcp", "0 0 0.09"),
        _joint(
            "finger_l",
            "prismatic",
            "gripper_base",
            "finger_left",
            "0 0 0.03",
            "0 1 0",
            (0, 0.04),
            0.1,
        ),
        _joint(
            "finger_r",
            "prismatic",
            "gripper_base",
            "finger_right",
            "0 0 0.03",
            "0 -1 0",
            (0, 0.04),
            0.1,
            '<mimic joint="finger_l" multiplier="1" offset="0"/>',
        ),
    ]
    urdf = pkg / "urdf" / "rosarm.urdf"
    urdf.write_text(
        '<?xml version="1.0"?>\n<robot name="rosarm">\n  '
        + "\n  ".join(links + joints)
        + "\n</robot>\n"
    )
    return urdf


def write_menagerie(root: Path) -> Path:
    """Write a Menagerie-style MJCF arm under ``root/rosarm_mj``; return its main file."""
    d = root / "rosarm_mj"
    _box([0.07, 0.07, 0.32], [0, 0, 0.0], d / "assets" / "upper_arm.stl")
    _box([0.06, 0.06, 0.28], [0, 0, 0.11], d / "assets" / "forearm.dae")
    (d / "rosarm_defaults.xml").write_text(
        """<mujoco>
  <default>
    <default class="rosarm">
      <joint damping="1" armature="0.1" range="-2.8 2.8"/>
      <position kp="200" kv="20" ctrlrange="-2.8 2.8"/>
      <default class="visual"><geom type="mesh" contype="0" conaffinity="0" group="2"/></default>
      <default class="collision"><geom group="3"/></default>
    </default>
  </default>
</mujoco>
"""
    )
    (d / "rosarm.xml").write_text(
        """<mujoco model="rosarm">
  <compiler angle="radian" meshdir="assets" autolimits="true"/>
  <include file="rosarm_defaults.xml"/>
  <asset>
    <mesh name="upper_arm" file="upper_arm.stl"/>
    <mesh name="forearm" file="forearm.dae"/>
  </asset>
  <worldbody>
    <body name="base" childclass="rosarm">
      <geom class="collision" type="cylinder" size="0.1 0.05" pos="0 0 0.05"/>
      <body name="shoulder_link" pos="0 0 0.15">
        <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
        <joint name="shoulder_pan" axis="0 0 1"/>
        <geom class="collision" type="sphere" size="0.06"/>
        <body name="upper_arm_link">
          <inertial pos="0 0 0.15" mass="1" diaginertia="0.01 0.01 0.01"/>
          <joint name="shoulder_lift" axis="0 1 0" range="-2 2"/>
          <geom class="visual" mesh="upper_arm" pos="0 0 0.15"/>
          <geom class="collision" type="mesh" mesh="upper_arm" pos="0 0 0.15"/>
          <body name="forearm_link" pos="0 0 0.3">
            <inertial pos="0 0 0.1" mass="1" diaginertia="0.01 0.01 0.01"/>
            <joint name="elbow" axis="0 1 0" range="-2.6 2.6"/>
            <geom class="collision" type="mesh" mesh="forearm"/>
            <body name="wrist_link" pos="0 0 0.25">
              <inertial pos="0 0 0" mass="0.3" diaginertia="0.001 0.001 0.001"/>
              <joint name="wrist_pitch" axis="0 1 0" range="-2 2"/>
              <geom class="collision" type="sphere" size="0.035"/>
              <site name="attachment_site" pos="0 0 0.06"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position class="rosarm" name="a1" joint="shoulder_pan"/>
    <position class="rosarm" name="a2" joint="shoulder_lift"/>
    <position class="rosarm" name="a3" joint="elbow"/>
    <position class="rosarm" name="a4" joint="wrist_pitch"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 0.3 0.6 0" ctrl="0 0.3 0.6 0"/>
  </keyframe>
</mujoco>
"""
    )
    return d / "rosarm.xml"
