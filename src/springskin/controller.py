r"""The one object a user builds: :class:`SkinController`, for any robot.

The method needs only the robot's kinematics, where its sensors sit and their readings. A
control tick has two phases, because the sensors must be read where the kinematics puts them:

1. :meth:`SkinController.prepare` ``(q)``: the sensor points :math:`p_{s_k}(q)`, their outward
   normals and Jacobians :math:`J_{s_k}`, and the controlled frame's pose and Jacobian
   :math:`J_g`, from one forward-kinematics call. A simulator reads its simulated sensors at
   the returned poses; a real robot ignores them (its sensors sit where they sit).
2. :meth:`SkinController.step` ``(distance, direction, valid, target, t)``: the readings
   :math:`d_k` [m] (``inf``: nothing seen, ``NaN`` or ``valid = False``: a failed reading),
   the unit vectors :math:`v_k` towards the nearest obstacle point, and the target of the
   controlled frame (a :class:`Target`: position, orientation for the ``pose`` task,
   feed-forward twist) give the :class:`~springskin.control.types.Command` with its
   :class:`~springskin.control.types.Diagnostics`.

Everything that does not change from tick to tick — the skin's r_k, f and enabled flags, the
controller, its parameters and limits, the frame — is bound once, at construction. The
simulator (:mod:`springskin.sim`), the benchmarks and the examples are clients of this class;
none repeats its tick. Minimal use::

    ctl = SkinController("robots/arm.xml", skin="auto:24", task="position")
    poses = ctl.prepare(q)                       # where the sensors are
    cmd = ctl.step(d, v, valid, Target(x_d), t)  # cmd.qdot: joint velocities
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from springskin.control import CONTROLLER_NAMES, Limits, TickInput, make_controller
from springskin.control.params import ControllerParams, Springs
from springskin.control.tasks import PATH_TASK_NAMES
from springskin.control.types import Command, Controller
from springskin.errors import InvalidFile, InvalidName, InvalidParameter, SpringskinError
from springskin.robot.kinematics import FramePose, MujocoKinematics, SensorPoints
from springskin.robot.resolve import RobotModel, has_frame, resolve_robot
from springskin.robot.skin import Skin
from springskin.robot.skin_source import resolve_skin

__all__ = ["SkinController", "Target"]

_ZERO_TWIST = np.zeros(6)
_ZERO_TWIST.setflags(write=False)
#: The controllers whose parameters take ``jit`` (the built-in ones and the peer qp-damper).
_JIT_CONTROLLERS = (*CONTROLLER_NAMES, "qp-damper")
_ndarray = np.ndarray
_bool = np.dtype(bool)
_float = np.dtype(float)
_SHAPE3 = (3,)
_SHAPE33 = (3, 3)
_SHAPE6 = (6,)


@dataclass(slots=True)
class Target:
    """Where the controlled frame should be this tick.

    Attributes:
        pos: (3,) desired position [m] (for the ``planar`` task only x and y count).
        twist: (6,) feed-forward twist [linear m/s; angular rad/s]; zero when None.
        R: (3, 3) desired orientation (``pose`` task); None keeps the frame's orientation at
            the first :meth:`SkinController.prepare`.
    """

    pos: np.ndarray
    twist: np.ndarray | None = None
    R: np.ndarray | None = None


def _vector(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    if np.iscomplexobj(value):
        raise InvalidParameter(name, f"real numbers of shape {shape}, got complex ones")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(name, f"numbers of shape {shape}, got {value!r}") from None
    if arr.shape != shape:
        raise InvalidParameter(name, f"shape {shape}, got {arr.shape}")
    return arr


class SkinController:
    r"""Reactive whole-body obstacle avoidance for one robot with a sensor skin.

    Args:
        robot: a shipped name (``youbot``), an MJCF or URDF path, a :class:`mujoco.MjModel`
            of the robot alone, or a resolved :class:`~springskin.robot.resolve.RobotModel`.
        skin: a :class:`~springskin.robot.skin.Skin`, a preset name, a TOML path, or
            ``auto:N`` (N sensors spread over the moving links).
        controller: a registered controller name (``nsb-linear``, ``nsb-arctan``,
            ``nsb-crisp``, ``apf``, ``qp-damper``).
        params: the controller's :class:`~springskin.control.params.ControllerParams`, or a
            flat mapping as a scenario's ``[robot.params]`` (``gamma_o``, ``gamma_g``, ``K``,
            ``eps``, extras); defaults when None.
        springs: r_k, f and f_s for every sensor (:class:`~springskin.control.params.Springs`),
            replacing the skin's.
        task: ``position`` (3-D point), ``pose`` (6-D) or ``planar`` (x, y of the base).
        frame: the controlled site or body; the robot's end effector (``position``, ``pose``)
            or base frame (``planar``) when None.
        limits: joint limits; from the model (ranges and speed limits) when None.
        dt: the control period :math:`t_s` [s].
        base_dir: folder relative robot and skin paths are resolved against.
        seed: seed of an automatic skin layout.
        jit: use the compiled kernels (None: :func:`springskin._jit.jit_enabled`).

    Raises:
        SpringskinError: an unknown name or a bad parameter; every message names the
            parameter and what was expected (:class:`~springskin.errors.InvalidName`,
            :class:`~springskin.errors.InvalidParameter`,
            :class:`~springskin.errors.UnsupportedRobot`, ...).
    """

    def __init__(
        self,
        robot: str | Path | mujoco.MjModel | RobotModel = "youbot",
        skin: Skin | str | Path = "auto",
        controller: str = "nsb-linear",
        *,
        params: ControllerParams | Mapping[str, Any] | None = None,
        springs: Springs | None = None,
        task: str = "position",
        frame: str | None = None,
        limits: Limits | None = None,
        dt: float = 0.001,
        base_dir: Path | None = None,
        seed: int = 0,
        jit: bool | None = None,
    ) -> None:
        from springskin.peers import register_peers

        register_peers()  # qp-damper is a controller name too
        if not isinstance(task, str) or task not in PATH_TASK_NAMES:
            raise InvalidName("task", str(task), PATH_TASK_NAMES)
        self.robot = resolve_robot(robot, base_dir=base_dir)
        info = self.robot.info
        if frame is None:
            frame = info.base_site if task == "planar" else info.ee_site
        elif not isinstance(frame, str) or not has_frame(self.robot.model, frame):
            raise InvalidName("frame", str(frame), _frames(self.robot.model))
        self.frame = frame
        self.task = task
        skin_obj = resolve_skin(
            skin, self.robot.model, info.link_names, base_dir=base_dir, seed=seed
        )
        if springs is not None:
            if not isinstance(springs, Springs):
                raise InvalidParameter("springs", f"a Springs, got {type(springs).__name__}")
            try:
                skin_obj = skin_obj.with_params(**springs.overrides())
            except InvalidFile as err:
                msg = err.expected.removeprefix("expected ")
                raise InvalidParameter("springs", f"{msg}, at {err.field}") from None
        self.skin = skin_obj
        if params is None:
            params = ControllerParams.from_flat(controller, {})
        elif isinstance(params, Mapping):
            params = ControllerParams.from_flat(controller, params)
        elif not isinstance(params, ControllerParams):
            raise InvalidParameter(
                "params", f"a ControllerParams or a mapping, got {type(params).__name__}"
            )
        self.params = params.for_controller(controller)
        if limits is None:
            limits = Limits(self.robot.qdot_max, info.q_min, info.q_max)
        elif not isinstance(limits, Limits):
            raise InvalidParameter("limits", f"a Limits, got {type(limits).__name__}")
        self.limits = limits
        self.dt = float(dt)
        typed = self.params
        if jit is not None and controller in _JIT_CONTROLLERS:
            typed = ControllerParams(typed.gains, typed.combination, {**typed.extra, "jit": jit})
        self.controller = make_controller(
            controller, n=info.n, limits=limits, dt=dt, task=task, params=typed
        )
        self.name = controller
        self.kin = MujocoKinematics(self.robot, jit=jit)
        self.kin.tick(np.zeros(info.n), self.skin, frame)  # binds the skin and frame once
        # bound once: what TickInput carries every tick but never changes
        self._rest = self.skin.rest_length
        self._threshold = self.skin.threshold
        self._enabled = self.skin.enabled
        self._q: np.ndarray | None = None
        self._sp: SensorPoints | None = None
        self._fp: FramePose | None = None
        self._R_hold: np.ndarray | None = None
        self._R_explicit: np.ndarray | None = None
        self._inp: TickInput | None = None  # refilled every step
        self._qshape = (info.n,)
        self._Nshape = (len(self.skin),)
        self._N3shape = (len(self.skin), 3)
        self._tick = self.kin.tick
        self._step = self.controller.step

    # -- what it is --------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of joints."""
        return self.kin.n

    @property
    def N(self) -> int:  # noqa: N802 - the thesis's name
        """Number of sensors."""
        return len(self.skin)

    @property
    def frame_pose(self) -> FramePose | None:
        """The controlled frame at the last :meth:`prepare` (None before the first)."""
        return self._fp

    @property
    def sensor_points(self) -> SensorPoints | None:
        """The sensor points at the last :meth:`prepare` (None before the first)."""
        return self._sp

    def __repr__(self) -> str:
        def span(a: np.ndarray) -> str:
            if a.size == 0:
                return "-"
            lo, hi = float(a.min()), float(a.max())
            return f"{lo:g}" if lo == hi else f"{lo:g}..{hi:g}"

        return (
            f"SkinController(robot={self.robot.name!r}, n={self.n}, skin={self.skin.name!r}, "
            f"N={self.N}, controller={self.name!r}, task={self.task!r}, frame={self.frame!r}, "
            f"f={span(self._threshold)}, r_k={span(self._rest)}, {self.params.combination!r}, "
            f"{self.params.gains!r}, dt={self.dt:g})"
        )

    # -- the tick ----------------------------------------------------------------------------
    def prepare(self, q: np.ndarray) -> SensorPoints:
        """Kinematics at q: the sensor poses (and, kept for :meth:`step`, the frame's).

        Args:
            q: (n,) joint positions [m, rad].

        Returns:
            The sensor points: ``pos`` (N, 3) [m], ``normal`` (N, 3), ``jac`` (N, 3, n).

        Raises:
            InvalidParameter: q is not n numbers.
        """
        if q.__class__ is not _ndarray or q.shape != self._qshape:
            q = _vector("q", q, self._qshape)
        sp, fp = self._tick(q, self.skin, self.frame)
        self._q = q
        self._sp = sp
        self._fp = fp
        if self._R_hold is None:
            self._R_hold = fp.R.copy()
        return sp

    def step(
        self,
        distance: np.ndarray,
        direction: np.ndarray,
        valid: np.ndarray,
        target: Target | np.ndarray,
        t: float = 0.0,
        *,
        enabled: np.ndarray | None = None,
        springs: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> Command:
        """One control step on this tick's readings, at the q of the last :meth:`prepare`.

        Args:
            distance: (N,) distances :math:`d_k` [m]; ``inf``: nothing seen; ``NaN``: failed.
            direction: (N, 3) unit vectors from each sensor to its nearest obstacle point.
            valid: (N,) bool; False where the driver reports a failed reading.
            target: a :class:`Target`, or a desired position (3,) [m] with zero twist.
            t: time [s].
            enabled: (N,) bool, this tick's enabled sensors; the skin's when None.
            springs: ``(threshold, rest_length)``, (N,) each [m]: this tick's f_k and r_k in
                place of the bound ones (e.g. a latency-aware margin,
                :class:`springskin.control.latency.LatencyMargin`); the skin's when None.

        Returns:
            The command: ``qdot`` (n,) within the limits, and its diagnostics.

        Raises:
            SpringskinError: :meth:`prepare` was not called; a reading or the target has the
                wrong shape or type (the message names it).
        """
        fp = self._fp
        if fp is None:
            raise SpringskinError("SkinController.step: call prepare(q) first")
        if target.__class__ is Target:
            x_d, twist, R_d = target.pos, target.twist, target.R
            if twist is None:
                twist = _ZERO_TWIST
            elif twist.__class__ is not _ndarray or twist.shape != _SHAPE6 or twist.dtype != _float:
                twist = _vector("target.twist", twist, _SHAPE6)
            if R_d is None:
                R_d = self._R_hold
            elif R_d.__class__ is not _ndarray or R_d.shape != _SHAPE33 or R_d.dtype != _float:
                R_d = _vector("target.R", R_d, _SHAPE33)
        else:
            x_d, twist, R_d = target, _ZERO_TWIST, self._R_hold
        if x_d.__class__ is not _ndarray or x_d.shape != _SHAPE3 or x_d.dtype != _float:
            x_d = _vector("target.pos", x_d, _SHAPE3)
        if (
            distance.__class__ is not _ndarray
            or distance.shape != self._Nshape
            or distance.dtype != _float
        ):
            distance = _vector("distance", distance, self._Nshape)
        if (
            direction.__class__ is not _ndarray
            or direction.shape != self._N3shape
            or direction.dtype != _float
        ):
            direction = _vector("direction", direction, self._N3shape)
        if valid.__class__ is not _ndarray or valid.dtype != _bool or valid.shape != self._Nshape:
            try:
                valid = np.asarray(valid, dtype=bool)
            except (TypeError, ValueError):
                raise InvalidParameter("valid", f"{self.N} flags, got {valid!r}") from None
            if valid.shape != self._Nshape:
                raise InvalidParameter("valid", f"shape {self._Nshape}, got {valid.shape}")
        sp = self._sp
        inp = self._inp
        if springs is not None:  # this tick only: the next tick binds the skin's again
            self._inp = None
            inp = None
        if inp is None:
            inp = self._inp = TickInput(
                self._q,
                sp.pos,
                sp.jac,
                distance,
                direction,
                valid,
                self._rest if springs is None else springs[1],
                self._threshold if springs is None else springs[0],
                self._enabled if enabled is None else enabled,
                fp.pos,
                fp.R,
                fp.jac,
                x_d,
                R_d,
                twist,
                t,
            )
            if springs is not None:
                self._inp = None
        else:  # one TickInput, refilled: cheaper than building 16 fields every tick
            inp.q = self._q
            inp.sensor_pos = sp.pos
            inp.sensor_jac = sp.jac
            inp.distance = distance
            inp.direction = direction
            inp.valid = valid
            inp.enabled = self._enabled if enabled is None else enabled
            inp.x = fp.pos
            inp.R = fp.R
            inp.jac_g = fp.jac
            inp.x_d = x_d
            inp.R_d = R_d
            inp.xdot_d = twist
            inp.t = t
        return self._step(inp)

    def reset(self) -> None:
        """Forget the state kept between ticks (the controller's, the held orientation)."""
        reset = getattr(self.controller, "reset", None)
        if reset is not None:
            reset()
        self._q = self._sp = self._fp = self._inp = None
        self._R_hold = self._R_explicit

    def use_controller(self, controller: Controller) -> None:
        """Step with another control law (any object with ``step(TickInput) -> Command``).

        The skin, kinematics, limits and frame stay; a ROS 2 bridge, for instance, stands in
        for the controller this way.

        Raises:
            InvalidParameter: the object has no ``step``.
        """
        if not callable(getattr(controller, "step", None)):
            raise InvalidParameter("controller", f"an object with step(), got {controller!r}")
        self.controller = controller
        self._step = controller.step

    def hold_orientation(self, R: np.ndarray) -> None:
        """Set the orientation a :class:`Target` without ``R`` asks for (``pose`` task)."""
        self._R_hold = self._R_explicit = _vector("R", R, (3, 3)).copy()


def _frames(m: mujoco.MjModel) -> list[str]:
    sites = [m.site(i).name for i in range(m.nsite)]
    bodies = [m.body(i).name for i in range(1, m.nbody)]
    return [s for s in sites + bodies if s]
