r"""A 7-DOF Franka-Panda-like arm built from its maker's published kinematic parameters.

The chain follows the published table in Craig's modified Denavit-Hartenberg convention
(:data:`PANDA_MDH`): frame i is frame i-1 moved by

.. math::

    T_i = \mathrm{Rot}_x(\alpha_{i-1})\,\mathrm{Trans}_x(a_{i-1})\,\mathrm{Rot}_z(\theta_i)\,
          \mathrm{Trans}_z(d_i)

so body i of the MJCF sits at :math:`\mathrm{Rot}_x(\alpha_{i-1})\,\mathrm{Trans}_x(a_{i-1})\,
\mathrm{Trans}_z(d_i)` in its parent with its hinge about its own z axis, and a site
``dh<i>`` marks DH frame i (tests/robot/test_panda_dh.py checks the chain against the table).
Joint limits and speed limits are the published ones. Nothing here is copied from any robot
package: the collision geometry is primitive capsules and spheres of dimensions estimated
from the published drawings (about 0.06 m link radii), the masses are estimates (the arm weighs
about 18 kg), and the hand is a box with the tool point ``ee`` 0.1034 m beyond the flange.

:func:`panda_xml` writes the two shipped models, ``panda`` (fixed base) and ``panda-mobile``
(the arm on an omnidirectional base: planar x, y and yaw joints, a 0.7 x 0.5 x 0.3 m chassis);
``python -m springskin.robot.panda`` regenerates ``models/panda.xml`` and
``models/panda_mobile.xml`` (a test checks that they are up to date).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = [
    "PANDA_MDH",
    "PANDA_FLANGE_D",
    "PANDA_TCP",
    "PANDA_Q_MIN",
    "PANDA_Q_MAX",
    "PANDA_QDOT_MAX",
    "PANDA_Q_HOME",
    "panda_xml",
]

#: Published modified DH rows (a_{i-1} [m], d_i [m], alpha_{i-1} [rad]) of joints 1..7.
PANDA_MDH: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -math.pi / 2),
    (0.0, 0.316, math.pi / 2),
    (0.0825, 0.0, math.pi / 2),
    (-0.0825, 0.384, -math.pi / 2),
    (0.0, 0.0, math.pi / 2),
    (0.088, 0.0, math.pi / 2),
)
#: The flange: d = 0.107 m along z_7.
PANDA_FLANGE_D = 0.107
#: The tool point beyond the flange [m] (the maker's hand: 0.1034 m).
PANDA_TCP = 0.1034
#: Published joint limits [rad].
PANDA_Q_MIN = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
PANDA_Q_MAX = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)
#: Published joint speed limits [rad/s].
PANDA_QDOT_MAX = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)
#: A neutral pose inside the limits [rad] (the usual "ready" pose).
PANDA_Q_HOME = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)

#: Collision capsules per link in its own DH frame: [(from, to, radius)] [m], estimates.
_LINK_GEOMS: tuple[tuple[tuple[tuple[float, ...], tuple[float, ...], float], ...], ...] = (
    (((0, 0, -0.19), (0, 0, -0.06), 0.06),),  # link 1: the column above the base
    (
        ((0, 0, -0.06), (0, 0, 0.06), 0.06),  # link 2: the shoulder (about z_2)
        ((0, -0.06, 0), (0, -0.14, 0), 0.06),  # and the start of the upper arm
    ),
    (((0, 0, -0.15), (0, 0, -0.06), 0.06),),  # link 3: the upper arm below the elbow
    (((0, 0, -0.05), (0, 0, 0.05), 0.06),),  # link 4: the elbow (about z_4)
    (((0, 0, -0.27), (0, 0, -0.12), 0.055),),  # link 5: the forearm
    (((0, 0, -0.03), (0, 0, 0.03), 0.055),),  # link 6: the wrist (about z_6)
    (((0, 0, -0.03), (0, 0, 0.07), 0.045),),  # link 7: the flange column
)
#: Estimated masses of links 1..7 [kg].
_LINK_MASS = (2.7, 2.7, 2.0, 2.0, 2.2, 1.3, 0.6)
_HAND_MASS = 0.7


def _fmt(v: float) -> str:
    out = f"{v:.6f}".rstrip("0").rstrip(".")
    return "0" if out in ("-0", "") else out


def _vec(v) -> str:
    return " ".join(_fmt(float(x)) for x in v)


def _body_offset(a: float, d: float, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """Position and quaternion (w, x, y, z) of body i in body i-1 at theta_i = 0."""
    pos = np.array([a, -d * math.sin(alpha), d * math.cos(alpha)])
    quat = np.array([math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0])
    return pos, quat


def _arm(indent: str) -> list[str]:
    """The arm's bodies, from link 1 to the hand, as MJCF lines."""
    lines: list[str] = []
    depth = indent
    for i, (a, d, alpha) in enumerate(PANDA_MDH, start=1):
        pos, quat = _body_offset(a, d, alpha)
        lo, hi = PANDA_Q_MIN[i - 1], PANDA_Q_MAX[i - 1]
        lines += [
            f'{depth}<body name="link{i}" pos="{_vec(pos)}" quat="{_vec(quat)}">',
            f'{depth}  <joint name="joint{i}" range="{_fmt(lo)} {_fmt(hi)}"/>',
            f'{depth}  <site name="dh{i}"/>',
        ]
        geoms = _LINK_GEOMS[i - 1]
        for g, (p0, p1, r) in enumerate(geoms):
            mass = _LINK_MASS[i - 1] / len(geoms)
            lines.append(
                f'{depth}  <geom name="link{i}_c{g}" type="capsule" '
                f'fromto="{_vec(p0)} {_vec(p1)}" size="{_fmt(r)}" mass="{_fmt(mass)}"/>'
            )
        depth += "  "
    lines += [
        f'{depth}<site name="flange" pos="0 0 {_fmt(PANDA_FLANGE_D)}"/>',
        f'{depth}<body name="hand" pos="0 0 {_fmt(PANDA_FLANGE_D)}" '
        f'quat="{_vec((math.cos(-math.pi / 8), 0, 0, math.sin(-math.pi / 8)))}">',
        f'{depth}  <geom name="hand_box" type="box" size="0.03 0.09 0.035" pos="0 0 0.035" '
        f'mass="{_fmt(_HAND_MASS)}"/>',
        f'{depth}  <site name="ee" pos="0 0 {_fmt(PANDA_TCP)}"/>',
        f"{depth}</body>",
    ]
    for _ in PANDA_MDH:
        depth = depth[:-2]
        lines.append(f"{depth}</body>")
    return lines


def panda_xml(mobile: bool = False) -> str:
    """The MJCF text of ``panda`` (fixed base) or ``panda-mobile``."""
    name = "panda-mobile" if mobile else "panda"
    head = [
        f'<mujoco model="{name}">',
        "  <!-- Generated by springskin.robot.panda from the maker's published modified DH",
        "       parameters, joint and speed limits; collision geometry and masses are",
        "       estimates (see that module). Do not edit: regenerate with",
        "       python -m springskin.robot.panda -->",
        '  <compiler angle="radian" autolimits="true"/>',
        '  <option timestep="0.001" integrator="implicitfast"/>',
        "  <default>",
        '    <joint type="hinge" axis="0 0 1" damping="0.5" armature="0.05"/>',
        '    <geom rgba="0.92 0.92 0.92 1"/>',
        '    <site size="0.005" group="5"/>',
        "  </default>",
        "  <worldbody>",
    ]
    body: list[str] = []
    if mobile:
        body += [
            '    <body name="base_x" pos="0 0 0">',
            '      <joint name="base_x" type="slide" axis="1 0 0" damping="5" armature="10"/>',
            '      <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>',
            '      <body name="base_y">',
            '        <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>',
            '        <joint name="base_y" type="slide" axis="0 1 0" damping="5" armature="10"/>',
            '        <body name="base_link">',
            '          <joint name="base_yaw" axis="0 0 1" damping="2" armature="2"/>',
            '          <site name="base_center" pos="0 0 0.15"/>',
            '          <geom name="chassis" type="box" size="0.35 0.25 0.15" pos="0 0 0.17"',
            '                mass="40" rgba="0.3 0.3 0.32 1"/>',
            '          <body name="link0" pos="0.15 0 0.32">',
            '            <site name="dh0"/>',
            '            <geom name="link0_c" type="cylinder" size="0.07 0.07" pos="0 0 0.07"',
            '                  mass="2.5"/>',
        ]
        body += _arm("            ")
        body += [
            "          </body>",
            "        </body>",
            "      </body>",
            "    </body>",
        ]
        qdot = (0.8, 0.8, 1.0, *PANDA_QDOT_MAX)
    else:
        body += [
            '    <body name="link0" pos="0 0 0">',
            '      <site name="dh0"/>',
            '      <site name="base_center" pos="0 0 0.07"/>',
            '      <geom name="link0_c" type="cylinder" size="0.07 0.07" pos="0 0 0.07"',
            '            mass="2.5"/>',
        ]
        body += _arm("      ")
        body += ["    </body>"]
        qdot = PANDA_QDOT_MAX
    tail = [
        "  </worldbody>",
        "  <!-- the column of link 1 stands in the base's cylinder -->",
        '  <contact><exclude body1="link0" body2="link1"/></contact>',
        "  <custom>",
        f'    <numeric name="qdot_max" data="{_vec(qdot)}"/>',
        "  </custom>",
        "</mujoco>",
        "",
    ]
    return "\n".join(head + body + tail)


def write_models(folder: Path | None = None) -> list[Path]:
    """Write ``panda.xml`` and ``panda_mobile.xml`` into the models folder."""
    folder = Path(__file__).resolve().parent.parent / "models" if folder is None else folder
    out = []
    for mobile, fname in ((False, "panda.xml"), (True, "panda_mobile.xml")):
        p = folder / fname
        p.write_text(panda_xml(mobile))
        out.append(p)
    return out


if __name__ == "__main__":  # pragma: no cover - the generator
    for path in write_models():
        print(f"wrote {path}")
