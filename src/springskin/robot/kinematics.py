r"""Kinematics behind one small interface: sensor points and the controlled point.

Two implementations:

* :class:`MujocoKinematics` (used at run time): one ``mj_kinematics`` call, then all sensor
  points and their Jacobians from the joints' world axes and anchors, in one compiled kernel
  (:mod:`springskin.robot._kernels`) or, with ``jit=False``, in a few vectorized numpy
  operations, the readable reference the kernel is tested against. :meth:`MujocoKinematics.tick`
  gives a control tick's sensor points and controlled frame from one FK and one kernel call.
  It runs on its own copy of the robot model, never on the simulator's state.
* :class:`DHKinematics`: the thesis's DH table (:mod:`springskin.robot.dh`), independent of
  MuJoCo, used to cross-check the first.

For a sensor k on body b at the local offset :math:`\delta p_k`:

.. math::

    p_{s_k} = p_b + R_b\,\delta p_k, \qquad
    J_{s_k}[:, j] = \begin{cases} a_j & \text{slide joint } j \\
                    a_j \times (p_{s_k} - o_j) & \text{hinge joint } j \end{cases}

for every joint j that moves body b (zero otherwise); :math:`a_j` is the joint's world axis and
:math:`o_j` its anchor.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import mujoco
import numpy as np

from springskin._jit import jit_enabled
from springskin.errors import InvalidName, SpringskinError
from springskin.robot.dh import DHChain, youbot_dh_chain
from springskin.robot.model import RobotInfo, load_model, robot_info

__all__ = [
    "Kinematics",
    "SensorPoints",
    "FramePose",
    "MujocoKinematics",
    "DHKinematics",
]


@dataclass(slots=True)
class SensorPoints:
    """World positions, outward normals and Jacobians of N sensor points.

    Attributes:
        pos: (N, 3) positions [m].
        normal: (N, 3) unit outward normals.
        jac: (N, 3, n) position Jacobians.
    """

    pos: np.ndarray
    normal: np.ndarray
    jac: np.ndarray


@dataclass(slots=True)
class FramePose:
    """Pose and geometric Jacobian of a frame (the controlled point, the base centre).

    Attributes:
        pos: (3,) position [m].
        R: (3, 3) orientation.
        jac: (6, n) geometric Jacobian, rows [linear; angular].
    """

    pos: np.ndarray
    R: np.ndarray
    jac: np.ndarray


class RobotModelLike(Protocol):
    """What kinematics needs of a resolved robot (:class:`springskin.robot.resolve.RobotModel`)."""

    @property
    def model(self) -> mujoco.MjModel: ...  # noqa: D102

    @property
    def info(self) -> RobotInfo: ...  # noqa: D102


class SkinLike(Protocol):
    """What kinematics needs of a skin: where each sensor sits."""

    @property
    def links(self) -> tuple[str, ...]: ...  # noqa: D102

    @property
    def positions(self) -> np.ndarray: ...  # noqa: D102

    @property
    def normals(self) -> np.ndarray: ...  # noqa: D102


class Kinematics(Protocol):
    """The kinematics interface the rest of springskin relies on."""

    info: RobotInfo

    def sensor_points(self, q: np.ndarray, skin: SkinLike) -> SensorPoints:
        """All sensor positions, normals and Jacobians at q, in one call."""
        ...

    def frame_pose(self, q: np.ndarray, frame: str) -> FramePose:
        """Pose and Jacobian of a named frame ("ee", "base_center", a DH frame "dh0".."dh8")."""
        ...

    def tick(self, q: np.ndarray, skin: SkinLike, frame: str) -> tuple[SensorPoints, FramePose]:
        """``(sensor_points(q, skin), frame_pose(q, frame))``, as cheaply as the backend can."""
        ...


@dataclass(frozen=True)
class _BoundSkin:
    body: np.ndarray  # (N,) body ids (int64)
    offset: np.ndarray  # (N, 3)
    normal: np.ndarray  # (N, 3)
    moves: np.ndarray  # (N, n) float mask: joint j moves sensor k's body
    local: np.ndarray  # (N, 4, 2) homogeneous columns [offset, 1] and [normal, 0]
    homog: np.ndarray  # (N, 4) scratch rows [p_k, 1]
    mask: np.ndarray  # (N, 3, n) moves, repeated over the three rows of each Jacobian


class _TickPlan(NamedTuple):
    """What :meth:`MujocoKinematics.tick` needs for one skin and one frame, resolved once."""

    skin: SkinLike  # the skin object itself (the cache is keyed on its id)
    frame: str
    bound: _BoundSkin
    site: tuple[int, int, bool]  # the frame: (id, body, is_body)
    args: tuple  # the inputs of tick_kernel before its outputs
    vec_shape: tuple[int, int]  # (N, 3)
    jac_shape: tuple[int, int, int]  # (N, 3, n)
    frame_jac_shape: tuple[int, int]  # (6, n)


def _cross_matrix() -> np.ndarray:
    """(9, 3) C with (C a).reshape(3, 3)[col, row] = S(a)[row, col], where S(a) p = a x p."""
    c = np.zeros((3, 3, 3))  # c[col, row, m]: S(a)[row, col] = sum_m c[col, row, m] a_m
    for row, col, m, sign in [(0, 1, 2, -1), (0, 2, 1, 1), (1, 0, 2, 1), (1, 2, 0, -1)]:
        c[col, row, m] = sign
    c[0, 2, 1], c[1, 2, 0] = -1.0, 1.0
    return c.reshape(9, 3)


_CROSS = _cross_matrix()
_empty = np.empty
_mj_kinematics = mujoco.mj_kinematics


class MujocoKinematics:
    """Kinematics of one robot on its own MuJoCo model.

    Each query runs ``mj_kinematics`` on the model's own MjData, then evaluates the points
    and Jacobians either with the compiled kernels of :mod:`springskin.robot._kernels` (one
    fused loop) or with the numpy reference below; both give the same numbers to rounding.

    The controlled frame is a site or a body of the model (a site first when both exist).

    Args:
        robot: a shipped model name, or a :class:`springskin.robot.resolve.RobotModel`
            (any robot, see :func:`springskin.robot.resolve.resolve_robot`).
        model: optionally the robot's compiled model (must be the robot alone, qpos = q).
        jit: use the compiled kernels; None follows :func:`springskin._jit.jit_enabled`.
    """

    def __init__(
        self,
        robot: str | RobotModelLike = "youbot",
        model: mujoco.MjModel | None = None,
        *,
        jit: bool | None = None,
    ) -> None:
        if not isinstance(robot, str):
            self.model = robot.model if model is None else model
            self.info = robot.info
        else:
            self.model = load_model(robot) if model is None else model
            self.info = robot_info(robot, self.model)
        self.data = mujoco.MjData(self.model)
        self.jit = jit_enabled() if jit is None else bool(jit)
        m = self.model
        self.n = m.nv
        self._jnt_body = m.jnt_bodyid.copy()
        self._slide = m.jnt_type == mujoco.mjtJoint.mjJNT_SLIDE
        self._bound: dict[int, tuple[SkinLike, _BoundSkin]] = {}
        self._jacp = np.zeros((3, self.n))
        self._jacr = np.zeros((3, self.n))
        self._hinge = (~self._slide).astype(float)
        self._slide_idx = np.flatnonzero(self._slide)
        self._pose = np.zeros((m.nbody, 3, 4))  # [R_b | p_b] of every body
        self._lin = np.zeros((4, 3, self.n))  # J_k = [p_k, 1] @ _lin, before the mask
        self._frames: dict[str, tuple[int, int, bool]] = {}
        # The kernels' inputs. MjData allocates its buffers once, so these views stay valid.
        d = self.data
        self._qpos = d.qpos
        moves = np.array([self._moves(b) for b in range(m.nbody)], dtype=np.bool_)
        joints = (moves.reshape(m.nbody, m.njnt), self._slide.copy(), m.jnt_dofadr.astype(np.int64))
        self._body_moves = joints[0]
        self._sensor_inputs = (d.xpos, d.xmat, d.xanchor, d.xaxis, *joints)
        self._site_inputs = (d.site_xpos, d.site_xmat, d.xanchor, d.xaxis, *joints)
        self._plans: dict[tuple[int, str], _TickPlan] = {}
        self._last_plan: _TickPlan | None = None
        # The backend, chosen once: the compiled kernels or the numpy reference.
        if self.jit:
            from springskin.robot import _kernels

            self._kernels = _kernels
            self._tick_kernel = _kernels.tick_kernel
            self._sensors = self._sensors_kernel
            self._frame = self._frame_kernel
            self._evaluate = self._evaluate_kernel
        else:
            self._sensors = self._sensors_numpy
            self._frame = self._frame_numpy
            self._evaluate = self._evaluate_numpy

    def __repr__(self) -> str:
        return f"MujocoKinematics(robot={self.info.name!r}, n={self.n}, jit={self.jit})"

    def _moves(self, body: int) -> np.ndarray:
        """Mask (n,) of the joints that move ``body``."""
        chain = set()
        b = body
        while b > 0:
            chain.add(b)
            b = int(self.model.body_parentid[b])
        return np.array([float(jb in chain) for jb in self._jnt_body])

    def bind(self, skin: SkinLike) -> _BoundSkin:
        """Resolve a skin's link names once (cached per skin object).

        Raises:
            InvalidName: a sensor's link is not a body of the model.
        """
        hit = self._bound.get(id(skin))
        if hit is not None and hit[0] is skin:
            return hit[1]
        bodies = []
        for link in skin.links:
            bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, link)
            if bid < 0:
                raise InvalidName("link", link, self.info.link_names)
            bodies.append(bid)
        body = np.array(bodies, dtype=np.int64)
        N = len(body)
        moves = self._body_moves[body].astype(float).reshape(N, self.n)
        offset = np.array(skin.positions, dtype=float, order="C").reshape(N, 3)
        normal = np.array(skin.normals, dtype=float, order="C").reshape(N, 3)
        local = np.zeros((N, 4, 2))
        local[:, :3, 0], local[:, 3, 0], local[:, :3, 1] = offset, 1.0, normal
        mask = np.ascontiguousarray(np.broadcast_to(moves[:, None, :], (N, 3, self.n)))
        bound = _BoundSkin(body, offset, normal, moves, local, np.ones((N, 4)), mask)
        self._bound[id(skin)] = (skin, bound)
        return bound

    def frame_ref(self, frame: str) -> tuple[int, int, bool]:
        """``(id, body, is_body)`` of a controlled frame: a site, else a body (cached).

        Raises:
            InvalidName: no site or body has that name; the message lists both.
        """
        ref = self._frames.get(frame)
        if ref is None:
            m = self.model
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, frame)
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, frame)
            if sid >= 0:
                ref = (sid, int(m.site_bodyid[sid]), False)
            elif bid > 0:
                ref = (bid, bid, True)
            else:
                valid = [m.site(i).name for i in range(m.nsite)]
                valid += [m.body(i).name for i in range(1, m.nbody)]
                raise InvalidName("frame", frame, [v for v in valid if v])
            self._frames[frame] = ref
        return ref

    def site_id(self, frame: str) -> int:
        """The id of a site of the model (cached per name).

        Raises:
            InvalidName: no site has that name; the message lists the sites.
        """
        fid, _, is_body = self.frame_ref(frame)
        if is_body:
            valid = [self.model.site(i).name for i in range(self.model.nsite)]
            raise InvalidName("site", frame, valid)
        return fid

    def _fk(self, q: np.ndarray) -> None:
        try:
            self._qpos[:] = q
        except (ValueError, TypeError):  # the check costs nothing on the good path
            got = np.shape(q) if not isinstance(q, str) else type(q).__name__
            raise SpringskinError(
                f"q: expected {self.n} joint values (one per joint, in {self.info.joint_names} "
                f"order), got {got}"
            ) from None
        mujoco.mj_kinematics(self.model, self.data)

    def _sensors_numpy(self, b: _BoundSkin) -> SensorPoints:
        """The numpy reference for the sensor points, on the poses of the last FK."""
        d = self.data
        pose = self._pose
        pose[:, :, :3] = d.xmat.reshape(-1, 3, 3)
        pose[:, :, 3] = d.xpos
        out = pose[b.body] @ b.local  # (N, 3, 2): [position, normal]
        pos = out[:, :, 0]
        b.homog[:, :3] = pos
        axis = d.xaxis
        lin = self._lin
        np.matmul(_CROSS, (axis * self._hinge[:, None]).T, out=lin[:3].reshape(9, self.n))
        np.einsum("lij,jl->ij", lin[:3], d.xanchor, out=lin[3])
        np.negative(lin[3], out=lin[3])
        lin[3][:, self._slide_idx] = axis[self._slide_idx].T
        jac = (b.homog @ lin.reshape(4, -1)).reshape(-1, 3, self.n)
        jac *= b.mask
        return SensorPoints(pos, out[:, :, 1], jac)

    def _frame_numpy(self, ref: tuple[int, int, bool]) -> FramePose:
        """The reference for the frame pose (mj_comPos, mj_jacSite/Body), on the last FK."""
        fid, _, is_body = ref
        d = self.data
        mujoco.mj_comPos(self.model, d)
        if is_body:
            mujoco.mj_jacBody(self.model, d, self._jacp, self._jacr, fid)
            pos, mat = d.xpos[fid], d.xmat[fid]
        else:
            mujoco.mj_jacSite(self.model, d, self._jacp, self._jacr, fid)
            pos, mat = d.site_xpos[fid], d.site_xmat[fid]
        return FramePose(pos.copy(), mat.reshape(3, 3).copy(), np.vstack([self._jacp, self._jacr]))

    def _frame_arrays(self, is_body: bool) -> tuple[np.ndarray, np.ndarray]:
        """The pose arrays of MjData the frame's kernel reads: sites', or bodies'."""
        d = self.data
        return (d.xpos, d.xmat) if is_body else (d.site_xpos, d.site_xmat)

    def sensor_points(self, q: np.ndarray, skin: SkinLike) -> SensorPoints:
        r"""All sensor positions, normals and Jacobians at q (one FK call).

        The numpy reference uses that a hinge column is affine in the sensor's position,
        :math:`a_j \times (p - o_j) = S(a_j)\,p - a_j \times o_j`, so the N Jacobians are
        one product of the rows :math:`[p_k, 1]` with a (4, 3n) matrix built once per call.

        Raises:
            InvalidName: a sensor's link is not a body of the model.
        """
        b = self.bind(skin)
        self._fk(q)
        return self._sensors(b)

    def _sensors_kernel(self, b: _BoundSkin) -> SensorPoints:
        N = len(b.body)
        pts = SensorPoints(np.empty((N, 3)), np.empty((N, 3)), np.empty((N, 3, self.n)))
        self._kernels.sensor_kernel(
            *self._sensor_inputs, b.body, b.offset, b.normal, pts.pos, pts.normal, pts.jac
        )
        return pts

    def frame_pose(self, q: np.ndarray, frame: str) -> FramePose:
        """Pose and geometric Jacobian of a site (or body) of the model.

        Raises:
            InvalidName: no site or body has that name.
        """
        ref = self.frame_ref(frame)
        self._fk(q)
        return self._frame(ref)

    def _frame_kernel(self, ref: tuple[int, int, bool]) -> FramePose:
        fp = FramePose(np.empty(3), np.empty((3, 3)), np.empty((6, self.n)))
        self._kernels.site_kernel(
            *self._frame_arrays(ref[2]),
            *self._site_inputs[2:],
            ref[0],
            ref[1],
            fp.pos,
            fp.R,
            fp.jac,
        )
        return fp

    def _plan(self, skin: SkinLike, frame: str) -> _TickPlan:
        """Bind a skin and a frame for :meth:`tick` (cached per skin object and frame name)."""
        b, ref = self.bind(skin), self.frame_ref(frame)
        N, n = len(b.body), self.n
        args = (
            *self._sensor_inputs[:4],
            *self._frame_arrays(ref[2]),
            *self._sensor_inputs[4:],
            b.body,
            b.offset,
            b.normal,
            ref[0],
            ref[1],
        )
        plan = _TickPlan(skin, frame, b, ref, args, (N, 3), (N, 3, n), (6, n))
        self._plans[(id(skin), frame)] = plan
        return plan

    def tick(self, q: np.ndarray, skin: SkinLike, frame: str) -> tuple[SensorPoints, FramePose]:
        """What a control tick needs at q: the sensor points and the controlled frame.

        The same numbers as ``(sensor_points(q, skin), frame_pose(q, frame))``, from one
        ``mj_kinematics`` call and, with the kernels on, one kernel call. Every returned array
        is new: the next call does not overwrite it.

        Args:
            q: (n,) joint positions [m, rad].
            skin: the sensors (bound once per skin object, see :meth:`bind`).
            frame: the controlled site's name.

        Raises:
            InvalidName: a sensor's link or the frame is not in the model.
        """
        plan = self._last_plan
        if plan is None or plan.skin is not skin or plan.frame != frame:
            plan = self._plans.get((id(skin), frame))
            if plan is None or plan.skin is not skin:
                plan = self._plan(skin, frame)
            self._last_plan = plan
        try:
            self._qpos[:] = q
        except (ValueError, TypeError):
            self._fk(q)  # raises the error that names q
        _mj_kinematics(self.model, self.data)
        return self._evaluate(plan)

    def collision_geoms(self) -> np.ndarray:
        """Ids of the model's collision geoms (``contype`` or ``conaffinity`` set, no plane)."""
        m = self.model
        hit = (m.geom_contype != 0) | (m.geom_conaffinity != 0)
        return np.flatnonzero(hit & (m.geom_type != mujoco.mjtGeom.mjGEOM_PLANE))

    def point_jacobians(self, bodies: np.ndarray, points: np.ndarray) -> np.ndarray:
        r"""Translational Jacobians of world points fixed to bodies, at the last FK.

        .. math::

            J_k[:, j] = \begin{cases} a_j & \text{slide joint } j \\
                        a_j \times (p_k - o_j) & \text{hinge joint } j \end{cases}

        for every joint j that moves body :math:`b_k` (zero otherwise), as the sensor points'
        (the poses of the last :meth:`tick`, :meth:`sensor_points` or :meth:`frame_pose`).

        Args:
            bodies: (K,) body ids.
            points: (K, 3) world points [m], each fixed to its body.

        Returns:
            (K, 3, n) Jacobians :math:`\partial p_k / \partial q`.
        """
        if self.jit:
            jac = np.empty((len(bodies), 3, self.n))
            self._kernels.point_jac_kernel(
                *self._sensor_inputs[2:4], *self._sensor_inputs[4:], bodies, points, jac
            )
            return jac
        d = self.data
        axis, anchor = d.xaxis, d.xanchor
        rel = points[:, None, :] - anchor[None, :, :]  # (K, J, 3)
        col = np.cross(np.broadcast_to(axis, rel.shape), rel)
        col[:, self._slide_idx] = axis[self._slide_idx]
        col *= self._body_moves[bodies][:, :, None]
        jac = np.zeros((len(bodies), 3, self.n))
        jac[:, :, self.model.jnt_dofadr] = col.transpose(0, 2, 1)
        return jac

    def _evaluate_kernel(self, plan: _TickPlan) -> tuple[SensorPoints, FramePose]:
        """The sensor points and the frame after ``mj_kinematics``, in one kernel call."""
        vec, jac = plan.vec_shape, plan.jac_shape
        pts = SensorPoints(_empty(vec), _empty(vec), _empty(jac))
        fp = FramePose(_empty(3), _empty((3, 3)), _empty(plan.frame_jac_shape))
        self._tick_kernel(*plan.args, pts.pos, pts.normal, pts.jac, fp.pos, fp.R, fp.jac)
        return pts, fp

    def _evaluate_numpy(self, plan: _TickPlan) -> tuple[SensorPoints, FramePose]:
        """The sensor points and the frame after ``mj_kinematics``, as numpy expressions."""
        return self._sensors_numpy(plan.bound), self._frame_numpy(plan.site)


#: Where the youBot's bodies sit relative to the DH frames: body -> (DH frame, rotation of the
#: body in that frame, body origin in that frame). Derived by hand from the DH table and the
#: model's documented layout, independently of the MJCF file.
_RX90 = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
_RX180 = np.diag([1.0, -1.0, -1.0])
_YOUBOT_BODY_IN_DH: dict[str, tuple[int, np.ndarray, np.ndarray]] = {
    "base_link": (3, np.eye(3), np.array([-0.167, 0.0, -0.014])),
    "arm_link_1": (4, _RX90.T, _RX90.T @ np.array([-0.033, 0.0, 0.0])),
    "arm_link_2": (5, _RX90.T, _RX90.T @ np.array([-0.155, 0.0, 0.0])),
    "arm_link_3": (6, _RX90.T, _RX90.T @ np.array([-0.135, 0.0, 0.0])),
    "arm_link_4": (7, _RX180, np.zeros(3)),
    "arm_link_5": (8, _RX180, _RX180 @ np.array([0.0, 0.0, 0.1039])),
    "gripper": (8, _RX180, _RX180 @ np.array([0.0, 0.0, 0.1039 - 0.05716])),
}
# Welded parts of the base, by their offsets in base_link.
for _name, _off in {
    "wheel_fl": (0.228, 0.158, -0.034),
    "wheel_fr": (0.228, -0.158, -0.034),
    "wheel_bl": (-0.228, 0.158, -0.034),
    "wheel_br": (-0.228, -0.158, -0.034),
    "plate": (-0.159, 0.0, 0.046),
    "arm_base": (0.143, 0.0, 0.046),
}.items():
    _YOUBOT_BODY_IN_DH[_name] = (3, np.eye(3), np.array([-0.167, 0.0, -0.014]) + np.array(_off))


class DHKinematics:
    """The youBot's kinematics from the thesis's DH table alone (no MuJoCo).

    Sensor points on a body are mapped into the DH frame fixed to that body; the controlled
    point "ee" is DH frame 8 and "base_center" sits on the yaw axis at the base frame height.
    Slow (a Python loop per sensor): meant for cross-checks, not for the control loop.
    """

    def __init__(self, chain: DHChain | None = None) -> None:
        self.chain = youbot_dh_chain() if chain is None else chain
        self.info = robot_info("youbot")
        self.n = self.chain.n

    def __repr__(self) -> str:
        return f"DHKinematics(n={self.n})"

    def _in_dh(self, link: str, p_body: np.ndarray) -> tuple[int, np.ndarray]:
        if link not in _YOUBOT_BODY_IN_DH:
            raise InvalidName("link", link, _YOUBOT_BODY_IN_DH)
        frame, R, o = _YOUBOT_BODY_IN_DH[link]
        return frame, R @ p_body + o

    def sensor_points(self, q: np.ndarray, skin: SkinLike) -> SensorPoints:
        """Sensor positions, normals and Jacobians from the DH chain."""
        T = self.chain.frames(q)
        N = len(skin.links)
        pos, normal, jac = np.zeros((N, 3)), np.zeros((N, 3)), np.zeros((N, 3, self.n))
        for k, link in enumerate(skin.links):
            frame, p_local = self._in_dh(link, np.asarray(skin.positions[k], float))
            pos[k], jac[k] = self.chain.point_jacobian(q, frame, p_local)
            R = _YOUBOT_BODY_IN_DH[link][1]
            normal[k] = T[frame, :3, :3] @ (R @ np.asarray(skin.normals[k], float))
        return SensorPoints(pos, normal, jac)

    def frame_pose(self, q: np.ndarray, frame: str) -> FramePose:
        """Pose and geometric Jacobian of "ee" (DH frame 8), "base_center" or "dh0".."dh8"."""
        T = self.chain.frames(q)
        if frame == "ee":
            frame = "dh8"
        if frame == "base_center":
            p, Jp = self.chain.point_jacobian(q, 3, np.array([-0.167, 0.0, -0.014]))
            J = np.zeros((6, self.n))
            J[:3] = Jp
            J[3:, 2] = T[2, :3, 2]
            return FramePose(p, T[3, :3, :3], J)
        if not (frame.startswith("dh") and frame[2:].isdigit() and int(frame[2:]) <= self.n):
            raise InvalidName("frame", frame, ["ee", "base_center"] + [f"dh{i}" for i in range(9)])
        i = int(frame[2:])
        p = T[i, :3, 3]
        J = np.zeros((6, self.n))
        for j in range(i):
            z, o = T[j, :3, 2], T[j, :3, 3]
            if self.chain.joints[j].prismatic:
                J[:3, j] = z
            else:
                J[:3, j] = np.cross(z, p - o)
                J[3:, j] = z
        return FramePose(p.copy(), T[i, :3, :3].copy(), J)

    def tick(self, q: np.ndarray, skin: SkinLike, frame: str) -> tuple[SensorPoints, FramePose]:
        """The sensor points and a frame at q (two separate evaluations of the chain)."""
        return self.sensor_points(q, skin), self.frame_pose(q, frame)
