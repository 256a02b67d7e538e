"""Robot models shipped with springskin, loaded as MuJoCo models or specs."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from springskin.errors import InvalidName

__all__ = [
    "ROBOT_MODELS",
    "DEFAULT_QDOT_MAX",
    "RobotInfo",
    "model_path",
    "load_spec",
    "load_model",
    "robot_info",
    "default_frames",
    "FRAME_CANDIDATES",
]

#: Shipped robot models: name -> (MJCF file, controlled-point site, base-centre site).
ROBOT_MODELS: dict[str, tuple[str, str, str]] = {
    "youbot": ("youbot.xml", "ee", "base_center"),
    "panda": ("panda.xml", "ee", "base_center"),
    "panda-mobile": ("panda_mobile.xml", "ee", "base_center"),
}

#: Default joint velocity limits [m/s, rad/s]: the youBot base's 0.8 m/s, about 1 rad/s of yaw,
#: and 1.5 rad/s on the arm joints (the real arm's joints reach about 1.5-3 rad/s).
DEFAULT_QDOT_MAX: dict[str, tuple[float, ...]] = {
    "youbot": (0.8, 0.8, 1.0, 1.5, 1.5, 1.5, 1.5, 1.5),
}


def model_path(name: str) -> Path:
    """Path of a shipped robot model's MJCF file.

    Raises:
        InvalidName: the name is not a shipped model.
    """
    if name not in ROBOT_MODELS:
        raise InvalidName("robot model", name, ROBOT_MODELS)
    return Path(str(resources.files("springskin.models").joinpath(ROBOT_MODELS[name][0])))


def load_spec(name: str) -> mujoco.MjSpec:
    """The robot as an editable :class:`mujoco.MjSpec` (for assembling worlds)."""
    return mujoco.MjSpec.from_file(str(model_path(name)))


def load_model(name: str) -> mujoco.MjModel:
    """The robot alone, compiled."""
    return mujoco.MjModel.from_xml_path(str(model_path(name)))


@dataclass(frozen=True)
class RobotInfo:
    """Joint data of a robot model, read from the model itself.

    Attributes:
        name: the model's name.
        joint_names: the n joints in qpos order.
        joint_types: "slide" or "hinge" per joint.
        q_min: lower limits (n,) [m, rad]; -inf where unlimited.
        q_max: upper limits (n,); +inf where unlimited.
        ee_site: the controlled point's site.
        base_site: the base centre's site.
        link_names: the bodies that carry geometry (where sensors may sit).
    """

    name: str
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]
    q_min: np.ndarray
    q_max: np.ndarray
    ee_site: str
    base_site: str
    link_names: tuple[str, ...]

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_names)


#: Site names tried, in order, for the default controlled frame of a robot that is not shipped.
FRAME_CANDIDATES = ("ee", "tool", "tcp", "flange", "end_effector", "attachment_site")


def default_frames(m: mujoco.MjModel) -> tuple[str, str]:
    """The default controlled frame and base frame of a robot that is not shipped.

    The controlled frame is the first site of :data:`FRAME_CANDIDATES` the model has, else its
    deepest body; the base frame is a site ``base_center``, else the first body.
    """
    sites = {m.site(i).name for i in range(m.nsite)}
    ee = next((s for s in FRAME_CANDIDATES if s in sites), None)
    if ee is None:
        depth = np.zeros(m.nbody, int)
        for b in range(1, m.nbody):
            depth[b] = depth[m.body_parentid[b]] + 1
        deepest = int(np.flatnonzero(depth == depth.max())[-1])
        ee = m.body(deepest).name
    base = "base_center" if "base_center" in sites else m.body(min(1, m.nbody - 1)).name
    return ee, base


def _has_site(m: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name) >= 0


def robot_info(name: str, model: mujoco.MjModel | None = None) -> RobotInfo:
    """Read joint names, types and limits of a robot from its model.

    Args:
        name: a shipped model's name (its model is loaded when ``model`` is None), or any
            name for the robot of ``model``.
        model: the robot's compiled model.

    Raises:
        InvalidName: no model given and ``name`` is not shipped; or a joint is neither a
            hinge nor a slide.
    """
    m = load_model(name) if model is None else model
    names, types, lo, hi = [], [], [], []
    for j in range(m.njnt):
        jt = int(m.jnt_type[j])
        if jt not in (int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE)):
            raise InvalidName("joint type (slide or hinge expected)", str(jt), ["slide", "hinge"])
        names.append(m.joint(j).name)
        types.append("slide" if jt == int(mujoco.mjtJoint.mjJNT_SLIDE) else "hinge")
        if m.jnt_limited[j]:
            lo.append(m.jnt_range[j, 0])
            hi.append(m.jnt_range[j, 1])
        else:
            lo.append(-np.inf)
            hi.append(np.inf)
    links = tuple(
        sorted({m.body(int(b)).name for b in m.geom_bodyid if b != 0}, key=lambda s: m.body(s).id)
    )
    q_min, q_max = np.array(lo), np.array(hi)
    q_min.setflags(write=False)
    q_max.setflags(write=False)
    if name in ROBOT_MODELS and _has_site(m, ROBOT_MODELS[name][1]):
        _, ee, base = ROBOT_MODELS[name]
    else:
        ee, base = default_frames(m)
    return RobotInfo(name, tuple(names), tuple(types), q_min, q_max, ee, base, links)
