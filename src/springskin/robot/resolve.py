r"""Any robot: a shipped name, an MJCF or URDF file, or a compiled :class:`mujoco.MjModel`.

springskin's method needs three things of a robot: its kinematics, where its sensors sit and
their readings. :func:`resolve_robot` turns whatever the user has into a :class:`RobotModel`,
checked once:

- every joint is a hinge or a slide (a mobile base is three joints: planar x, y and yaw); a
  ball or free joint is refused (:class:`~springskin.errors.UnsupportedRobot`), since the
  controller's joint velocities are one number per joint;
- the robot has at least one joint and at least one body with collision geometry (where
  sensors can sit);
- the controlled frame (a site or a body) exists; by default a site named ``ee``, ``tool``,
  ``tcp``, ``flange``, ``end_effector`` or ``attachment_site``, else the deepest body;
- joint limits come from the model (``range`` of limited joints, unbounded otherwise); speed
  limits from a custom numeric ``qdot_max`` in the MJCF (one value per joint), a URDF's
  ``<limit velocity=...>``, the shipped defaults, or :data:`FALLBACK_QDOT_MAX`.

MuJoCo compiles URDF itself (with its fixed links kept as bodies, so a tool link can be the
controlled frame); mesh files are found relative to the robot file.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from springskin.errors import InvalidFile, InvalidName, UnsupportedRobot
from springskin.robot.model import (
    DEFAULT_QDOT_MAX,
    FRAME_CANDIDATES,
    ROBOT_MODELS,
    RobotInfo,
    model_path,
    robot_info,
)

__all__ = [
    "FALLBACK_QDOT_MAX",
    "FRAME_CANDIDATES",
    "RobotModel",
    "check_model",
    "resolve_robot",
]

#: Speed limits used when neither the model nor the user gives any: slide [m/s], hinge [rad/s].
FALLBACK_QDOT_MAX = {"slide": 0.5, "hinge": 1.0}

_OK_JOINTS = {int(mujoco.mjtJoint.mjJNT_SLIDE): "slide", int(mujoco.mjtJoint.mjJNT_HINGE): "hinge"}
_JOINT_NAMES = {
    int(mujoco.mjtJoint.mjJNT_BALL): "ball",
    int(mujoco.mjtJoint.mjJNT_FREE): "free",
}


@dataclass(frozen=True)
class RobotModel:
    """A robot checked and ready for kinematics and world assembly.

    Attributes:
        name: a shipped name, the file's stem, or the MjModel's name.
        model: the robot alone, compiled (qpos = q).
        info: joint names, types, limits, links with geometry, default frames.
        qdot_max: (n,) joint speed limits [m/s, rad/s].
        source: the MJCF or URDF file it was read from (None for an MjModel given directly).
        shipped: True for a robot shipped with springskin (its MJCF carries its own servos).
    """

    name: str
    model: mujoco.MjModel
    info: RobotInfo
    qdot_max: np.ndarray
    source: Path | None = None
    shipped: bool = False

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.info.n

    def spec(self) -> mujoco.MjSpec:
        """The robot as an editable :class:`mujoco.MjSpec` (for a simulated world).

        Raises:
            UnsupportedRobot: the robot was given as a compiled MjModel (no source file).
        """
        if self.source is None:
            raise UnsupportedRobot(
                f"robot {self.name!r}: a simulated world needs the robot's MJCF or URDF file, "
                "not a compiled MjModel"
            )
        return _load_spec(self.source)

    def __repr__(self) -> str:
        src = "shipped" if self.shipped else (str(self.source) if self.source else "MjModel")
        return f"RobotModel({self.name!r}, n={self.n}, frame={self.info.ee_site!r}, {src})"


def _load_spec(path: Path) -> mujoco.MjSpec:
    """An MJCF or URDF file as a spec; a URDF's links joined by fixed joints stay bodies.

    MuJoCo fuses a URDF's fixed links into their parents by default, which would remove the
    tool frames users name; springskin keeps them (``fusestatic`` off).
    """
    spec = mujoco.MjSpec.from_file(str(path))
    if path.suffix.lower() == ".urdf":
        spec.compiler.fusestatic = False
    return spec


def _frame_names(m: mujoco.MjModel) -> tuple[list[str], list[str]]:
    sites = [m.site(i).name for i in range(m.nsite) if m.site(i).name]
    bodies = [m.body(i).name for i in range(1, m.nbody) if m.body(i).name]
    return sites, bodies


def has_frame(m: mujoco.MjModel, frame: str) -> bool:
    """Whether ``frame`` names a site or a body (not the world) of the model."""
    if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, frame) >= 0:
        return True
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, frame) > 0


def check_model(m: mujoco.MjModel, where: str) -> None:
    """Refuse a model the controller cannot drive.

    Raises:
        UnsupportedRobot: a ball or free joint, no joint, or no collision geometry on a moving
            body; the message names the robot and the joint.
    """
    if m.njnt == 0:
        raise UnsupportedRobot(f"{where}: the robot has no joints (expected hinge or slide)")
    for j in range(m.njnt):
        jt = int(m.jnt_type[j])
        if jt not in _OK_JOINTS:
            raise UnsupportedRobot(
                f"{where}: joint {m.joint(j).name or j!r} is a {_JOINT_NAMES.get(jt, jt)} "
                "joint; springskin drives hinge and slide joints only (model a mobile base as "
                "planar x, y and yaw joints)"
            )
    moving = {int(b) for b in range(1, m.nbody) if m.body_weldid[b] != 0}
    if not any(int(m.geom_bodyid[g]) in moving for g in range(m.ngeom)):
        raise UnsupportedRobot(
            f"{where}: the robot has no collision geometry on its moving links (sensors sit on "
            "geometry: add geoms to the links)"
        )


def _urdf_velocity(path: Path, joint_names: tuple[str, ...]) -> np.ndarray | None:
    """The ``<limit velocity>`` of each joint of a URDF, None if any is missing."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        return None
    vel: dict[str, float] = {}
    for joint in root.iter("joint"):
        lim = joint.find("limit")
        if lim is not None and lim.get("velocity") is not None:
            try:
                vel[joint.get("name", "")] = float(lim.get("velocity"))
            except ValueError:
                return None
    if not all(name in vel and vel[name] > 0 for name in joint_names):
        return None
    return np.array([vel[name] for name in joint_names])


def _speed_limits(rm_name: str, m: mujoco.MjModel, info: RobotInfo, source: Path | None):
    if rm_name in DEFAULT_QDOT_MAX and rm_name in ROBOT_MODELS:
        return np.asarray(DEFAULT_QDOT_MAX[rm_name], float)
    nid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, "qdot_max")
    if nid >= 0:
        adr, size = int(m.numeric_adr[nid]), int(m.numeric_size[nid])
        vals = np.array(m.numeric_data[adr : adr + size], float)
        if vals.shape != (info.n,) or not np.all(vals > 0):
            raise InvalidFile(
                source or rm_name,
                "custom numeric 'qdot_max'",
                f"expected {info.n} positive joint speed limits, got {vals.tolist()}",
            )
        return vals
    if source is not None and source.suffix.lower() == ".urdf":
        vel = _urdf_velocity(source, info.joint_names)
        if vel is not None:
            return vel
    return np.array([FALLBACK_QDOT_MAX[t] for t in info.joint_types])


def resolve_robot(
    robot: str | Path | mujoco.MjModel | RobotModel,
    *,
    base_dir: Path | None = None,
    frame: str | None = None,
    name: str | None = None,
) -> RobotModel:
    """Load and check a robot.

    Args:
        robot: a shipped name (``youbot``, ...), a path to an MJCF (``.xml``) or URDF
            (``.urdf``) file, a compiled :class:`mujoco.MjModel` of the robot alone, or an
            already resolved :class:`RobotModel` (returned with ``frame`` applied).
        base_dir: folder a relative path is resolved against (a scenario file's folder).
        frame: the controlled frame, a site or body name; the robot's default when None.
        name: the robot's name; the shipped name, file stem or model name when None.

    Returns:
        The checked robot.

    Raises:
        InvalidName: not a shipped name and no such file (lists the shipped names), or the
            frame is neither a site nor a body (lists both).
        InvalidFile: the file does not compile (MuJoCo's message), or its speed limits are
            malformed.
        UnsupportedRobot: a ball or free joint, no joint, or no geometry.
    """
    source: Path | None = None
    shipped = False
    key = ""
    if isinstance(robot, RobotModel):
        m, source, shipped, nm = robot.model, robot.source, robot.shipped, robot.name
        qdot = robot.qdot_max
        base_info = robot.info
    else:
        qdot = None
        base_info = None
        if isinstance(robot, mujoco.MjModel):
            m = robot
            nm = name or m.names[: m.names.find(b"\0")].decode() or "robot"
        elif isinstance(robot, str | Path):
            key = str(robot)
            if key in ROBOT_MODELS:
                source, shipped, nm = model_path(key), True, key
            else:
                p = Path(robot)
                if not p.is_absolute() and base_dir is not None:
                    p = Path(base_dir) / p
                if not p.is_file():
                    if p.suffix.lower() in (".xml", ".urdf", ".mjcf"):
                        raise InvalidFile(p, "(file)", "no such robot file")
                    raise InvalidName("robot model", key, [*ROBOT_MODELS, "an MJCF/URDF path"])
                source, nm = p, p.stem
            try:
                m = _load_spec(source).compile()
            except ValueError as err:
                msg = str(err).strip().splitlines()
                raise InvalidFile(
                    source, "(model)", f"MuJoCo cannot compile it: {msg[0]}"
                ) from None
        else:
            raise InvalidName(
                "robot model", type(robot).__name__, [*ROBOT_MODELS, "an MJCF/URDF path", "MjModel"]
            )
        nm = name or nm
    where = f"robot {nm!r}" + (f" ({source})" if source is not None and not shipped else "")
    check_model(m, where)
    if base_info is None:
        info0 = robot_info(key if shipped else "", m)
        base_info = dataclasses.replace(info0, name=nm)
    info = base_info
    if frame is not None:
        if not has_frame(m, frame):
            sites, bodies = _frame_names(m)
            raise InvalidName("frame", frame, sites + bodies)
        info = dataclasses.replace(info, ee_site=frame)
    if qdot is None:
        qdot = _speed_limits(key if shipped else "", m, info, source)
    qdot = np.array(qdot, float)
    qdot.setflags(write=False)
    return RobotModel(nm, m, info, qdot, source, shipped)
