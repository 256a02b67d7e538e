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
controlled frame). Before it does, :mod:`springskin.robot.files` resolves ``package://`` URIs,
converts meshes MuJoCo cannot read and repairs invalid inertias. Then, once, here:

- the controlled joints are chosen (``joints=``; the others are *locked*: welded at the
  position of ``locked=``, or at 0 clipped into their range); a *mimic* joint (an equality
  constraint ``q_f = c_0 + c_1 q_l``, which MuJoCo makes of a URDF ``<mimic>``) is never
  controlled: it follows its leader in the simulation, and the controller's kinematics see
  it through :attr:`RobotModel.coupling`, :math:`q_{mujoco} = c + E\,q`;
- the default frame is chosen by name (:data:`FRAME_NAMES`, sites before bodies), else the
  last body before the chain branches (a hand, not one of its fingers);
- a joint without a speed limit gets :data:`FALLBACK_QDOT_MAX` for itself alone, with a
  :class:`RobotFileWarning` that lists such joints;
- an allowed-collision matrix beside the file (``FILE.acm.toml``, written by
  ``springskin robot check FILE --write``) excludes its pairs from contacts and self-sensing.

Everything is recorded in :attr:`RobotModel.notes`, which ``springskin robot check`` prints.
"""

from __future__ import annotations

import dataclasses
import re
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from springskin.errors import InvalidFile, InvalidName, InvalidParameter, UnsupportedRobot
from springskin.robot.files import PLANAR_BASE_SPEED, RobotFile, read_robot_file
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
    "FRAME_NAMES",
    "RobotFileWarning",
    "RobotModel",
    "check_model",
    "resolve_robot",
]

#: Speed limits used when neither the model nor the user gives any: slide [m/s], hinge [rad/s].
FALLBACK_QDOT_MAX = {"slide": 0.5, "hinge": 1.0}
#: Names that make a site or body the default controlled frame, in order of preference; a name
#: matches when it is the whole name or one of its words (``tool0``, ``panda_hand``, ``ee_link``).
FRAME_NAMES = ("tcp", "tool", "flange", "ee", "end_effector", "attachment_site", "hand", "gripper")


#: Poses drawn for an allowed-collision matrix computed at load (no ``FILE.acm.toml``).
ACM_SAMPLES = 1000


class RobotFileWarning(UserWarning):
    """Something of a robot file was repaired or defaulted (the message says what)."""


_OK_JOINTS = {int(mujoco.mjtJoint.mjJNT_SLIDE): "slide", int(mujoco.mjtJoint.mjJNT_HINGE): "hinge"}
_JOINT_NAMES = {
    int(mujoco.mjtJoint.mjJNT_BALL): "ball",
    int(mujoco.mjtJoint.mjJNT_FREE): "free",
}


@dataclass(frozen=True)
class JointChoice:
    """Which joints of a robot file the controller drives, and what the others do.

    Attributes:
        controlled: the driven joints, in the file's order.
        locked: joint -> the position it is welded at [m, rad].
        mimic: follower -> (leader, offset c_0 [m, rad], multiplier c_1) of
            ``q_f = c_0 + c_1 q_l``; only followers of a controlled leader (a follower of a
            locked one is locked).
    """

    controlled: tuple[str, ...]
    locked: dict[str, float] = field(default_factory=dict)
    mimic: dict[str, tuple[str, float, float]] = field(default_factory=dict)


@dataclass(frozen=True)
class RobotModel:
    """A robot checked and ready for kinematics and world assembly.

    Attributes:
        name: a shipped name, the file's stem, or the MjModel's name.
        model: the robot alone, compiled, its locked joints welded (qpos = q, or
            ``c + E q`` when it has mimic joints, see :attr:`coupling`).
        info: the controlled joints, their limits, links with geometry, default frames.
        qdot_max: (n,) joint speed limits [m/s, rad/s].
        source: the MJCF or URDF file it was read from (None for an MjModel given directly).
        shipped: True for a robot shipped with springskin (its MJCF carries its own servos).
        file: the file as read and rewritten for MuJoCo (None for a shipped robot or MjModel).
        joints: the controlled, locked and mimic joints.
        coupling: ``(E, c)`` with ``qpos = c + E q`` ((nq, n) and (nq,)) when the model has
            joints that are not controlled (mimic followers); None when qpos = q.
        qdot_source: (n,) where each speed limit came from.
        excluded: body pairs kept out of contacts and self-sensing (allowed collisions).
        acm: the :class:`~springskin.robot.collision.Acm` computed at load (None when read
            from a file or not used).
        notes: what was chosen, defaulted or repaired, one line each.
    """

    name: str
    model: mujoco.MjModel
    info: RobotInfo
    qdot_max: np.ndarray
    source: Path | None = None
    shipped: bool = False
    file: RobotFile | None = None
    joints: JointChoice | None = None
    coupling: tuple[np.ndarray, np.ndarray] | None = None
    qdot_source: tuple[str, ...] = ()
    excluded: tuple[tuple[str, str], ...] = ()
    notes: tuple[str, ...] = ()
    acm: object | None = None

    @property
    def n(self) -> int:
        """Number of controlled joints."""
        return self.info.n

    def full_q(self, q: np.ndarray) -> np.ndarray:
        """The model's qpos for the controlled joints' q (mimic followers placed)."""
        if self.coupling is None:
            return np.asarray(q, float)
        E, c = self.coupling
        return c + E @ np.asarray(q, float)

    def spec(self) -> mujoco.MjSpec:
        """The robot as an editable :class:`mujoco.MjSpec` (for a simulated world).

        The same robot as :attr:`model`: locked joints welded, allowed collisions excluded.

        Raises:
            UnsupportedRobot: the robot was given as a compiled MjModel (no source file).
        """
        if self.source is None:
            raise UnsupportedRobot(
                f"robot {self.name!r}: a simulated world needs the robot's MJCF or URDF file, "
                "not a compiled MjModel"
            )
        spec = self.file.spec() if self.file is not None else _load_spec(self.source)
        if self.joints is not None and self.joints.locked:
            _weld(spec, self.joints.locked)
        for b1, b2 in self.excluded:
            spec.add_exclude(bodyname1=b1, bodyname2=b2)
        return spec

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


def _weld(spec: mujoco.MjSpec, locked: Mapping[str, float]) -> None:
    r"""Weld each locked joint's body at the joint's position and delete the joint.

    A hinge at angle :math:`\theta` about the unit axis a through the point p (body frame)
    moves the body's frame to :math:`(P + Q(p - R p),\ Q R)` with :math:`R = R_a(\theta)`;
    a slide by s along a to :math:`(P + Q a s,\ Q)`. Actuators, equality constraints and
    keyframes that name a deleted joint go too (keyframes list every joint).
    """
    m0 = spec.copy().compile()
    for jname, value in locked.items():
        j = spec.joint(jname)
        jid = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_JOINT, jname)
        bid = int(m0.jnt_bodyid[jid])
        body = spec.body(m0.body(bid).name)
        P, Q = np.array(m0.body_pos[bid]), np.array(m0.body_quat[bid])
        a, p = np.array(m0.jnt_axis[jid]), np.array(m0.jnt_pos[jid])
        Qm = np.empty(9)
        mujoco.mju_quat2Mat(Qm, Q)
        Qm = Qm.reshape(3, 3)
        if int(m0.jnt_type[jid]) == int(mujoco.mjtJoint.mjJNT_HINGE):
            r = np.empty(4)
            mujoco.mju_axisAngle2Quat(r, a, float(value))
            Rm = np.empty(9)
            mujoco.mju_quat2Mat(Rm, r)
            newpos = P + Qm @ (p - Rm.reshape(3, 3) @ p)
            newq = np.empty(4)
            mujoco.mju_mulQuat(newq, Q, r)
        else:
            newpos, newq = P + Qm @ (a * float(value)), Q
        body.pos = newpos
        body.quat = newq
        body.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
        spec.delete(j)
        for act in list(spec.actuators):
            if act.target == jname:
                spec.delete(act)
        for eq in list(spec.equalities):
            if eq.type == mujoco.mjtEq.mjEQ_JOINT and jname in (eq.name1, eq.name2):
                spec.delete(eq)
    for key in list(spec.keys):
        spec.delete(key)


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


def _mimics(m: mujoco.MjModel) -> dict[str, tuple[str, float, float]]:
    """Follower -> (leader, c_0, c_1) of the model's active joint equality constraints."""
    out = {}
    for e in range(m.neq):
        if int(m.eq_type[e]) != int(mujoco.mjtEq.mjEQ_JOINT) or not m.eq_active0[e]:
            continue
        f, lead = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
        if lead < 0:
            continue
        out[m.joint(f).name] = (m.joint(lead).name, float(m.eq_data[e, 0]), float(m.eq_data[e, 1]))
    return out


def choose_joints(
    m: mujoco.MjModel,
    where: str,
    joints: Sequence[str] | None = None,
    locked: Mapping[str, float] | None = None,
) -> JointChoice:
    """The controlled, locked and mimic joints of a model (see the module).

    Args:
        m: the robot's model with all its joints.
        where: the robot, for messages.
        joints: the joints to drive; all but the mimic followers and ``locked`` when None.
        locked: joint -> position [m, rad] to weld it at; the other joints not driven are
            welded at 0, clipped into their range.

    Raises:
        InvalidName: an unknown joint (lists the joints).
        InvalidParameter: a mimic follower asked to be driven, a joint both driven and
            locked, or a locked position outside the joint's range.
    """
    names = [m.joint(j).name for j in range(m.njnt)]
    mim = _mimics(m)
    locked = dict(locked or {})
    for nm in [*(joints or []), *locked]:
        if nm not in names:
            raise InvalidName(f"joint of {where}", nm, names)
    for nm in joints or []:
        if nm in mim:
            raise InvalidParameter(
                "joints",
                f"joints the controller can drive; {nm!r} follows {mim[nm][0]!r} "
                "(a mimic joint): drive its leader",
            )
        if nm in locked:
            raise InvalidParameter("joints", f"{nm!r} is both driven and locked")
    if joints is None:
        controlled = [nm for nm in names if nm not in mim and nm not in locked]
    else:
        controlled = [nm for nm in names if nm in set(joints)]
    out_locked: dict[str, float] = {}
    for j, nm in enumerate(names):
        if nm in controlled or nm in mim:
            continue
        lo, hi = m.jnt_range[j] if m.jnt_limited[j] else (-np.inf, np.inf)
        if nm in locked:
            v = float(locked[nm])
            if not (np.isfinite(v) and lo - 1e-9 <= v <= hi + 1e-9):
                raise InvalidParameter(
                    f"locked.{nm}", f"a position within [{lo:g}, {hi:g}], got {locked[nm]!r}"
                )
        else:
            v = float(np.clip(0.0, lo, hi))
        out_locked[nm] = v
    follow: dict[str, tuple[str, float, float]] = {}
    for nm in names:  # followers of a locked leader are locked where the constraint puts them
        if nm not in mim:
            continue
        lead, c0, c1 = mim[nm]
        while lead in mim and lead not in controlled:  # a follower of a follower
            lead2, d0, d1 = mim[lead]
            lead, c0, c1 = lead2, c0 + c1 * d0, c1 * d1
        if lead in out_locked:
            out_locked[nm] = c0 + c1 * out_locked[lead]
        else:
            follow[nm] = (lead, c0, c1)
    if not controlled:
        raise InvalidParameter("joints", f"at least one joint of {where} to drive; got none")
    return JointChoice(tuple(controlled), out_locked, follow)


def _coupling(m: mujoco.MjModel, choice: JointChoice) -> tuple[np.ndarray, np.ndarray] | None:
    """``(E, c)`` with qpos = c + E q for the controlled joints q; None when qpos = q."""
    if not choice.mimic:
        return None
    idx = {nm: i for i, nm in enumerate(choice.controlled)}
    E, c = np.zeros((m.nq, len(idx))), np.zeros(m.nq)
    for j in range(m.njnt):
        nm, adr = m.joint(j).name, int(m.jnt_qposadr[j])
        if nm in idx:
            E[adr, idx[nm]] = 1.0
        else:
            lead, c0, c1 = choice.mimic[nm]
            E[adr, idx[lead]], c[adr] = c1, c0
    E.setflags(write=False)
    c.setflags(write=False)
    return E, c


def _words(name: str) -> str:
    return "_" + re.sub(r"[^a-z]+", "_", name.lower()) + "_"


def choose_frame(m: mujoco.MjModel) -> tuple[str, list[str], str]:
    """The default controlled frame of a robot that is not shipped.

    The first name of :data:`FRAME_NAMES` that some site or body carries (as its whole name or
    one of its words); of several, a site before a body, then the deepest. Without such a name,
    the last body before the chain branches (a hand before its fingers), else the deepest.

    Returns:
        ``(frame, candidates, why)``: the frame, every site and body that matched a name, and
        how it was chosen.
    """
    depth = np.zeros(m.nbody, int)
    for b in range(1, m.nbody):
        depth[b] = depth[m.body_parentid[b]] + 1
    sites = [(m.site(i).name, int(depth[m.site_bodyid[i]]) + 1, 0) for i in range(m.nsite)]
    bodies = [(m.body(b).name, int(depth[b]), 1) for b in range(1, m.nbody)]
    frames = [f for f in sites + bodies if f[0]]
    matched: list[str] = []
    best = None
    for key in FRAME_NAMES:
        hits = [f for f in frames if f[0].lower() == key or f"_{key}_" in _words(f[0])]
        hits = [f for f in hits if not any(f"_{w}_" in _words(f[0]) for w in ("finger", "knuckle"))]
        matched += [f[0] for f in hits if f[0] not in matched]
        if hits and best is None:
            best = (key, sorted(hits, key=lambda f: (f[2], -f[1]))[0])
    if best is not None:
        key, f = best
        kind = "site" if f[2] == 0 else "body"
        return f[0], matched, f"by name ({kind} matching {key!r})"
    kids: dict[int, list[int]] = {}
    for b in range(1, m.nbody):
        kids.setdefault(int(m.body_parentid[b]), []).append(b)
    moving = {b for b in range(1, m.nbody) if m.body_weldid[b] != 0}

    def has_joint_below(b: int) -> bool:
        return m.body_jntnum[b] > 0 or any(has_joint_below(k) for k in kids.get(b, []))

    b = 0
    while True:
        jointed = [k for k in kids.get(b, []) if has_joint_below(k)]
        if len(jointed) != 1:
            break
        b = jointed[0]
    if b in moving:
        return m.body(b).name, matched, "the last body before the chain branches"
    deepest = int(np.flatnonzero(depth == depth.max())[-1])
    return m.body(deepest).name, matched, "the deepest body"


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


def _speed_limits(
    rm_name: str, m: mujoco.MjModel, info: RobotInfo, source: Path | None, rf: RobotFile | None
) -> tuple[np.ndarray, tuple[str, ...]]:
    """Each controlled joint's speed limit [m/s, rad/s] and where it came from."""
    if rm_name in DEFAULT_QDOT_MAX and rm_name in ROBOT_MODELS:
        vals = np.asarray(DEFAULT_QDOT_MAX[rm_name], float)
        return vals, ("shipped default",) * len(vals)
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
        return vals, ("numeric qdot_max",) * info.n
    velocity = dict(rf.velocity) if rf is not None else {}
    if rf is None and source is not None and source.suffix.lower() == ".urdf":
        got = _urdf_velocity(source, info.joint_names)
        if got is not None:
            velocity = dict(zip(info.joint_names, got.tolist(), strict=True))
    vals, where = [], []
    for nm, kind in zip(info.joint_names, info.joint_types, strict=True):
        if nm in velocity:
            vals.append(velocity[nm])
            planar = rf is not None and rf.planar and nm in PLANAR_BASE_SPEED
            where.append("planar base default" if planar else "URDF <limit velocity>")
        else:
            vals.append(FALLBACK_QDOT_MAX[kind])
            where.append(f"default for a {kind} (none in the file)")
    return np.array(vals, float), tuple(where)


def resolve_robot(
    robot: str | Path | mujoco.MjModel | RobotModel,
    *,
    base_dir: Path | None = None,
    frame: str | None = None,
    name: str | None = None,
    packages: Mapping[str, str | Path] | None = None,
    joints: Sequence[str] | None = None,
    locked: Mapping[str, float] | None = None,
    base: str = "fixed",
    acm: str | Path | None = "auto",
) -> RobotModel:
    """Load and check a robot.

    Args:
        robot: a shipped name (``youbot``, ...), a path to an MJCF (``.xml``) or URDF
            (``.urdf``) file, a compiled :class:`mujoco.MjModel` of the robot alone, or an
            already resolved :class:`RobotModel` (returned with ``frame`` applied).
        base_dir: folder a relative path is resolved against (a scenario file's folder).
        frame: the controlled frame, a site or body name; the robot's default when None.
        name: the robot's name; the shipped name, file stem or model name when None.
        packages: ROS package name -> folder, for ``package://`` URIs (relative to the robot
            file's folder); also searched: ``ROS_PACKAGE_PATH``, ``AMENT_PREFIX_PATH``, the
            folders above the file.
        joints: the joints to drive (all but mimic followers when None); the others locked.
        locked: joint -> position [m, rad] of the joints not driven (0, clipped, otherwise).
        base: ``fixed``, or ``planar`` to give a fixed-base URDF an omnidirectional base.
        acm: an allowed-collision matrix file (``FILE.acm.toml``); ``auto`` reads the one beside
            the robot file, or computes one (:data:`ACM_SAMPLES` poses) when there is none;
            None uses none. Shipped robots use none.

    Returns:
        The checked robot.

    Raises:
        InvalidName: not a shipped name and no such file (lists the shipped names), the frame
            is neither a site nor a body (lists both), or an unknown joint.
        InvalidFile: the file does not compile (MuJoCo's whole message), a package or mesh is
            missing, or its speed limits are malformed.
        InvalidParameter: a bad joint choice.
        UnsupportedRobot: a ball or free joint, no joint, or no geometry.
    """
    source: Path | None = None
    shipped = False
    key = ""
    rf: RobotFile | None = None
    if isinstance(robot, RobotModel):
        if frame is None:
            return robot
        if not has_frame(robot.model, frame):
            sites, bodies = _frame_names(robot.model)
            raise InvalidName("frame", frame, sites + bodies)
        info = dataclasses.replace(robot.info, ee_site=frame)
        notes = (*robot.notes, f"frame {frame!r} (given)")
        return dataclasses.replace(robot, info=info, notes=notes)
    notes: list[str] = []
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
        if shipped:
            spec = _load_spec(source)
        else:
            rf = read_robot_file(source, packages, base)
            spec = rf.spec()
            notes += rf.repairs
        try:
            m = spec.compile()
        except ValueError as err:
            lines = [ln.strip() for ln in str(err).strip().splitlines() if ln.strip()]
            raise InvalidFile(
                source, "(model)", "MuJoCo cannot compile it: " + "; ".join(lines)
            ) from None
    else:
        raise InvalidName(
            "robot model", type(robot).__name__, [*ROBOT_MODELS, "an MJCF/URDF path", "MjModel"]
        )
    nm = name or nm
    where = f"robot {nm!r}" + (f" ({source})" if source is not None and not shipped else "")
    check_model(m, where)
    choice = choose_joints(m, where, joints, locked)
    if choice.locked and source is not None:
        spec = rf.spec() if rf is not None else _load_spec(source)
        _weld(spec, choice.locked)
        m = spec.compile()
        notes += [f"joint {j!r} locked at {v:g}" for j, v in choice.locked.items()]
    elif choice.locked:
        raise UnsupportedRobot(f"{where}: locking joints needs the robot's file, not an MjModel")
    notes += [f"joint {f!r} follows {lead!r} (mimic)" for f, (lead, _, _) in choice.mimic.items()]
    excluded: tuple[tuple[str, str], ...] = ()
    matrix = None
    if acm is not None and source is not None and not shipped:
        from springskin.robot.collision import acm_path, body_pairs, compute_acm, read_acm

        path = acm_path(source) if acm == "auto" else Path(acm)
        if acm != "auto" or path.is_file():
            allowed = read_acm(path, m)
            origin = f"allowed-collision matrix {path.name}"
        else:
            sub = _info_of(m, choice.controlled)
            cpl = _coupling(m, choice)
            full_q = None if cpl is None else (lambda q, E=cpl[0], c=cpl[1]: c + E @ q)
            matrix = compute_acm(m, ACM_SAMPLES, 0, full_q=full_q, q_min=sub.q_min, q_max=sub.q_max)
            allowed = matrix.allowed
            origin = (
                f"allowed-collision matrix computed ({ACM_SAMPLES} poses; none beside the file: "
                "springskin robot check FILE --write saves it)"
            )
        excluded = body_pairs(m, allowed)
        if excluded:
            spec = rf.spec() if rf is not None else _load_spec(source)
            if choice.locked:
                _weld(spec, choice.locked)
            for b1, b2 in excluded:
                spec.add_exclude(bodyname1=b1, bodyname2=b2)
            m = spec.compile()
        notes.append(f"{origin}: {len(allowed)} link pairs allowed to touch")
    info0 = robot_info(key if shipped else "", m) if not choice.mimic else None
    if info0 is None:
        info0 = _info_of(m, choice.controlled)
    info = dataclasses.replace(info0, name=nm)
    if not shipped:
        ee, candidates, why = choose_frame(m)
        if rf is not None and rf.planar:
            info = dataclasses.replace(info, base_site=_planar_root(m))
        info = dataclasses.replace(info, ee_site=ee)
        line = f"frame {ee!r} chosen {why}"
        if len(candidates) > 1:
            line += "; candidates: " + ", ".join(candidates) + " (choose one with frame=)"
            if frame is None:
                warnings.warn(f"{nm!r}: {line}", RobotFileWarning, stacklevel=2)
        notes.append(line)
    if frame is not None:
        if not has_frame(m, frame):
            sites, bodies = _frame_names(m)
            raise InvalidName("frame", frame, sites + bodies)
        info = dataclasses.replace(info, ee_site=frame)
        notes.append(f"frame {frame!r} (given)")
    qdot, qsrc = _speed_limits(key if shipped else "", m, info, source, rf)
    defaulted = [j for j, w in zip(info.joint_names, qsrc, strict=True) if w.startswith("default")]
    if defaulted:
        msg = (
            f"{where}: no speed limit in the file for joints {', '.join(defaulted)}; each gets "
            f"the default {FALLBACK_QDOT_MAX['hinge']} rad/s (hinge) or "
            f"{FALLBACK_QDOT_MAX['slide']} m/s (slide), the others keep theirs"
        )
        notes.append(msg)
        warnings.warn(msg, RobotFileWarning, stacklevel=2)
    repaired = [n_ for n_ in notes if "repaired" in n_]
    if repaired:
        warnings.warn(f"{where}: " + "; ".join(repaired), RobotFileWarning, stacklevel=2)
    qdot = np.array(qdot, float)
    qdot.setflags(write=False)
    return RobotModel(
        nm,
        m,
        info,
        qdot,
        source,
        shipped,
        file=rf,
        joints=choice,
        coupling=_coupling(m, choice),
        qdot_source=qsrc,
        excluded=excluded,
        notes=tuple(notes),
        acm=matrix,
    )


def _planar_root(m: mujoco.MjModel) -> str:
    """The robot's own root link under a planar base.

    The body that ``base_yaw`` moves: a URDF's root link; for an MJCF, the one body the yaw
    body holds (else the yaw body itself).
    """
    jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "base_yaw")
    b = int(m.jnt_bodyid[jid])
    kids = [k for k in range(m.nbody) if m.body_parentid[k] == b and k != b]
    if m.body(b).name == "base_yaw_link" and len(kids) == 1:
        return m.body(kids[0]).name
    return m.body(b).name


def _info_of(m: mujoco.MjModel, controlled: tuple[str, ...]) -> RobotInfo:
    """The :class:`RobotInfo` of the controlled joints of a model with mimic followers."""
    full = robot_info("", m)
    keep = [full.joint_names.index(nm) for nm in controlled]

    def pick(a: np.ndarray) -> np.ndarray:
        out = np.asarray(a)[keep].copy()
        out.setflags(write=False)
        return out

    return dataclasses.replace(
        full,
        joint_names=tuple(full.joint_names[i] for i in keep),
        joint_types=tuple(full.joint_types[i] for i in keep),
        q_min=pick(full.q_min),
        q_max=pick(full.q_max),
    )
