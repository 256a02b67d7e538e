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

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from springskin.control import Limits, TickInput
from springskin.control.health import HealthParams, SensorHealth, SkinHealth
from springskin.control.laws import ControllerSpec, Law, Own
from springskin.control.memory import SkinMemory, ZoneFrames
from springskin.control.params import ControllerParams, Springs
from springskin.control.registry import spec_for
from springskin.control.tasks import PATH_TASK_NAMES
from springskin.control.types import Command, Controller
from springskin.errors import InvalidFile, InvalidName, InvalidParameter, SpringskinError
from springskin.robot.coupled import kinematics_for
from springskin.robot.kinematics import FramePose, SensorPoints
from springskin.robot.resolve import RobotModel, has_frame, resolve_robot
from springskin.robot.skin import Skin
from springskin.robot.skin_source import resolve_skin
from springskin.sensing.body import BodyGeoms

__all__ = ["SkinController", "Target", "controller_spec", "geom_springs"]

_ZERO_TWIST = np.zeros(6)
_ZERO_TWIST.setflags(write=False)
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
        controller: a controller object (:class:`~springskin.control.laws.NSB`,
            :class:`~springskin.control.laws.APF`, :class:`~springskin.peers.QPDamper`), a
            law of one's own (:class:`~springskin.control.laws.Law`: an object with
            ``qdot(tick)``), or a name as a scenario file gives it (``nsb-linear``,
            ``nsb-arctan``, ``nsb-crisp``, ``apf``, ``qp-damper``), mapped to its object by
            the one table of names, :data:`springskin.control.registry.CONTROLLERS`.
        params: with a name only: the controller's
            :class:`~springskin.control.params.ControllerParams`, or a flat mapping as a
            scenario's ``[robot.params]`` (``gamma_o``, ``gamma_g``, ``K``, ``eps``, extras);
            defaults when None. An object carries its own parameters.
        springs: r_k, f and f_s for every sensor (:class:`~springskin.control.params.Springs`),
            replacing the skin's.
        task: ``position`` (3-D point), ``pose`` (6-D) or ``planar`` (x, y of the base).
        frame: the controlled site or body; the robot's end effector (``position``, ``pose``)
            or base frame (``planar``) when None.
        limits: joint limits; from the model (ranges and speed limits) when None.
        dt: the control period :math:`t_s` [s].
        base_dir: folder relative robot and skin paths are resolved against.
        seed: seed of an automatic skin layout.
        jit: use the compiled kernels, of the controller and the kinematics (None:
            :func:`springskin._jit.jit_enabled`); how to run, never a controller parameter.
        memory: a :class:`~springskin.control.memory.SkinMemory` of the skin's zone returns:
            every collision geom of the robot then gets a virtual sensor on the remembered
            points (:mod:`springskin.sensing.body`), appended to the skin's rows
            (:meth:`step` takes the zone frames). None: the skin's rows alone, the thesis's
            law unchanged.
        memory_springs: ``(threshold, rest_length)`` [m] of every virtual spring; None: from
            the skin, per geom (:func:`geom_springs`).
        package_dirs: ROS package name -> folder, for a URDF's ``package://`` URIs (see
            :mod:`springskin.robot.files`; ``ROS_PACKAGE_PATH`` and the folders above the
            file are searched too).
        joints: the joints to drive; the others are locked (``locked``, else at 0). All joints
            but mimic followers when None.
        locked: joint -> the position [m, rad] a joint not driven is held at.
        base: ``fixed``, or ``planar``: a fixed-base URDF on an omnidirectional base
            (joints ``base_x``, ``base_y``, ``base_yaw``).
        health: the skin's health checks (:mod:`springskin.control.health`: stale readings,
            stuck sensors, ghosts, a blind side): a :class:`HealthParams`, True for the
            defaults; None or False: the readings go to the law as they come.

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
        controller: str | ControllerSpec | Law = "nsb-linear",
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
        memory: SkinMemory | None = None,
        memory_springs: tuple[float, float] | None = None,
        package_dirs: Mapping[str, str | Path] | None = None,
        joints: list[str] | tuple[str, ...] | None = None,
        locked: Mapping[str, float] | None = None,
        base: str = "fixed",
        health: HealthParams | bool | None = None,
    ) -> None:
        if not isinstance(task, str) or task not in PATH_TASK_NAMES:
            raise InvalidName("task", str(task), PATH_TASK_NAMES)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            self.robot = resolve_robot(
                robot,
                base_dir=base_dir,
                packages=package_dirs,
                joints=joints,
                locked=locked,
                base=base,
            )
        for w in caught:  # the default frame's choice does not matter when one is given
            if frame is None or " chosen " not in str(w.message):
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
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
        if limits is None:
            limits = Limits(self.robot.qdot_max, info.q_min, info.q_max)
        elif not isinstance(limits, Limits):
            raise InvalidParameter("limits", f"a Limits, got {type(limits).__name__}")
        self.limits = limits
        self.dt = float(dt)
        if isinstance(controller, str):
            if params is None:
                params = ControllerParams.from_flat(controller, {})
            elif isinstance(params, Mapping):
                params = ControllerParams.from_flat(controller, params)
            elif not isinstance(params, ControllerParams):
                raise InvalidParameter(
                    "params", f"a ControllerParams or a mapping, got {type(params).__name__}"
                )
            self.params = params.for_controller(controller)
            spec = spec_for(controller, self.params)
        else:
            if params is not None:
                raise InvalidParameter(
                    "params", "None with a controller object (its parameters are its own)"
                )
            spec = _as_spec(controller)
            make = getattr(spec, "params", None)
            self.params = make() if callable(make) else ControllerParams(None, None, {})
        #: the controller object (a name's, from the table of names, or the one given)
        self.spec: ControllerSpec = spec
        self.controller = spec.build(n=info.n, limits=limits, dt=dt, task=task, jit=jit)
        self.name = spec.name
        self.kin = kinematics_for(self.robot, jit=jit)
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
        self.memory: SkinMemory | None = None
        self.body: BodyGeoms | None = None
        if memory is not None:
            self.use_memory(memory, memory_springs, jit=jit)
        self.health_checks: SkinHealth | None = None
        self._sensor_body: np.ndarray | None = None  # each sensor's body id (_occluders)
        if health is True:
            health = HealthParams()
        if health is not None and health is not False:
            if not isinstance(health, HealthParams):
                raise InvalidParameter(
                    "health", f"a HealthParams, True or None, got {type(health).__name__}"
                )
            self.health_checks = SkinHealth(
                len(self.skin), health, tuple(self.skin.names), self.skin.range, jit=jit
            )
        self._zones_buf: np.ndarray | None = None
        #: the virtual sensors of the last step with a memory: (link point, d, v), (G, ...)
        self.virtual: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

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

        shown = [self.params.combination, self.params.gains]
        params = "".join(f"{p!r}, " for p in shown if p is not None)
        return (
            f"SkinController(robot={self.robot.name!r}, n={self.n}, skin={self.skin.name!r}, "
            f"N={self.N}, controller={self.name!r}, task={self.task!r}, frame={self.frame!r}, "
            f"f={span(self._threshold)}, r_k={span(self._rest)}, {params}dt={self.dt:g}"
            + ("" if self.memory is None else f", memory={self.memory!r}")
            + ")"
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
        frames: ZoneFrames | None = None,
        age: np.ndarray | None = None,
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
            frames: with a memory, the newest zone frame of each sensor (its counter, sample
                time and zone distances, :class:`~springskin.control.memory.ZoneFrames`);
                None: no new zone data this tick.
            age: (N,) how old each reading is [s] (its scene's sample time to ``t``), for
                the health checks' ``max_age_s``; None: every reading is new.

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
        health = self.health_checks
        if health is not None:
            if age is not None and (
                age.__class__ is not _ndarray or age.shape != self._Nshape or age.dtype != _float
            ):
                age = _vector("age", age, self._Nshape)
            if self.memory is not None:  # "nothing seen" against what the memory holds
                health.check_empty(frames, self.memory, sp.pos, sp.normal, self._occluders())
            distance, valid = health.filter(t, self._q, distance, direction, valid, age, sp.jac)
            if frames is not None and health.any_withheld:
                buf = self._zones_buf
                if buf is None or buf.shape != frames.zones.shape:
                    buf = self._zones_buf = np.empty_like(frames.zones)
                np.copyto(buf, frames.zones)
                buf[health.withhold] = np.nan  # neither placed nor clearing
                frames = ZoneFrames(frames.frame, frames.sample_t, buf, frames.free)
            cmd = self._step_checked(
                distance, direction, valid, x_d, twist, R_d, t, enabled, springs, frames
            )
            if health.any_blind:
                qdot = cmd.qdot.copy()
                lim = self.limits
                if health.guard(
                    qdot, sp.normal, sp.jac, self._q, self.dt, np.asarray(lim.qdot_max),
                    np.asarray(lim.q_min), np.asarray(lim.q_max),
                ):  # fmt: skip
                    cmd.qdot = qdot
                    g = cmd.diagnostics
                    g.limited = "blind" if g.limited is None else f"{g.limited}+blind"
            return cmd
        return self._step_checked(
            distance, direction, valid, x_d, twist, R_d, t, enabled, springs, frames
        )

    def _occluders(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """The robot's geoms as spheres for the "nothing seen" check (its masked zones)."""
        body = self.body
        if body is None:
            return None
        if self._sensor_body is None:
            m = self.robot.model
            self._sensor_body = np.array(
                [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, ln) for ln in self.skin.links],
                np.int64,
            )
        return self.kin.data.geom_xpos[body.ids], body.rbound, body.body, self._sensor_body

    def _step_checked(
        self, distance, direction, valid, x_d, twist, R_d, t, enabled, springs, frames
    ) -> Command:
        """:meth:`step` on checked readings: the law, with or without the memory."""
        sp, fp = self._sp, self._fp
        if self.memory is not None:
            return self._step_memory(
                distance, direction, valid, x_d, twist, R_d, t, enabled, springs, frames
            )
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

    def use_memory(
        self,
        memory: SkinMemory,
        springs: tuple[float, float] | None = None,
        *,
        self_springs: bool = False,
        jit: bool | None = None,
    ) -> None:
        r"""Step with a memory: one virtual sensor per collision geom of the robot.

        Each geom's virtual sensor takes the nearest of the remembered points and, with
        ``self_springs``, of the robot's own geoms more than :data:`SELF_SKIP` jointed links
        away along the chain (the self-mask hides those from the skin; the model knows them):
        for such a pair the row is :math:`v^\top (J_g(p_g) - J_a(p_a))`, the pair's relative
        velocity along the line between its closest points (``mj_geomDistance``).

        Args:
            memory: the memory of the skin's zone returns (one entry per skin sensor).
            springs: ``(threshold, rest_length)`` [m] of every virtual spring; None: per geom
                from the skin (:func:`geom_springs`).
            self_springs: also spring each geom from the robot's own distant geoms (their
                springs are the geom's own: meant for skins whose springs suit the robot's
                own links, as a self-sensing skin's).
            jit: the compiled distance kernel; None: when :func:`springskin._jit.jit_enabled`.

        Raises:
            InvalidParameter: not a memory, one of another number of sensors, or bad springs.
        """
        if not isinstance(memory, SkinMemory):
            raise InvalidParameter("memory", f"a SkinMemory, got {type(memory).__name__}")
        if memory.n != self.N:
            raise InvalidParameter("memory", f"one per sensor ({self.N}), got {memory.n}")
        geoms = self.kin.collision_geoms()
        thr, rest, source = geom_springs(self.robot.model, self.skin, geoms)
        if springs is not None:
            try:
                f, r = (float(x) for x in springs)
            except (TypeError, ValueError):
                raise InvalidParameter(
                    "memory_springs", f"(threshold, rest_length) [m], got {springs!r}"
                ) from None
            if not 0 <= f <= r:
                raise InvalidParameter(
                    "memory_springs", f"0 <= threshold <= rest_length, got {springs!r}"
                )
            thr, rest = np.full(len(geoms), f), np.full(len(geoms), r)
        self.memory = memory
        self.body = BodyGeoms(self.robot.model, geoms, rest, jit=jit)
        self._v_rest = np.concatenate([self._rest, rest])
        self._v_threshold = np.concatenate([self._threshold, thr])
        self._v_ids = geoms
        self._v_source = source
        self._v_free = ~source.any(axis=1)  # geoms that follow no sensor's switch
        on = self._v_free | (source & self._enabled[None, :]).any(axis=1)
        self._v_enabled = np.concatenate([self._enabled, on])
        NG, n = self.N + len(geoms), self.n
        self._v_buf = (
            np.zeros((NG, 3)), np.zeros((NG, 3, n)), np.zeros(NG), np.zeros((NG, 3)),
            np.ones(NG, bool),
        )  # fmt: skip
        self._v_inp: TickInput | None = None
        pairs = _self_pairs(self.robot.model, geoms) if self_springs else []
        rows = np.array([r for r, _ in pairs], np.int64)
        gas = np.array([a for _, a in pairs], np.int64)
        gs = geoms[rows] if pairs else np.zeros(0, np.int64)
        self._pairs = (rows, gs, gas, rest[rows]) if pairs else None
        rb = self.robot.model.geom_rbound
        self._pair_rb = rb[gs] + rb[gas] if pairs else None
        self._fromto = np.zeros(6)
        self._pair_geoms = np.concatenate([gs, gas])
        # the same pairs as Python lists, read element by element every tick: (row, geom,
        # partner, reach, geom's body, partner's body) per pair
        body = self.robot.model.geom_bodyid
        self._pair_list = [
            (int(r), int(g), int(a), float(x), int(body[g]), int(body[a]))
            for r, g, a, x in zip(rows, gs, gas, rest[rows], strict=True)
        ]

    def _step_memory(
        self, distance, direction, valid, x_d, twist, R_d, t, enabled, springs, frames
    ):
        """:meth:`step` with the memory: the skin's rows plus one virtual sensor per geom."""
        sp, fp, body, mem = self._sp, self._fp, self.body, self.memory
        mem.update(t, sp.pos, sp.normal, frames)
        d = self.kin.data
        link, dist, direc = body.nearest_memory(mem, t, d.geom_xpos, d.geom_xmat)
        jac = self.kin.point_jacobians(body.body, link)
        if self._pairs is not None:
            self._self_rows(link, dist, direc, jac)
        self.virtual = (link, dist, direc)
        N = self.N
        if springs is None:
            rest, thr = self._v_rest, self._v_threshold
        else:
            rest = np.concatenate([springs[1], self._v_rest[N:]])
            thr = np.concatenate([springs[0], self._v_threshold[N:]])
        if enabled is None:
            en = self._v_enabled
        else:  # a geom is off when every sensor it took its springs from is off
            on = self._v_free | (self._v_source & enabled[None, :]).any(axis=1)
            en = np.concatenate([enabled, on])
        # the skin's rows and the virtual ones in buffers bound once (the law copies what it
        # keeps between ticks)
        pos, jc, dst, drc, vld = self._v_buf
        pos[:N], pos[N:] = sp.pos, link
        jc[:N], jc[N:] = sp.jac, jac
        dst[:N], dst[N:] = distance, dist
        drc[:N], drc[N:] = direction, direc
        vld[:N] = valid
        inp = self._v_inp
        if inp is None:
            inp = self._v_inp = TickInput(
                self._q, pos, jc, dst, drc, vld, rest, thr, en, fp.pos, fp.R, fp.jac, x_d, R_d,
                twist, t,
            )  # fmt: skip
        else:
            inp.q = self._q
            inp.rest_length, inp.threshold, inp.enabled = rest, thr, en
            inp.x, inp.R, inp.jac_g = fp.pos, fp.R, fp.jac
            inp.x_d, inp.R_d, inp.xdot_d, inp.t = x_d, R_d, twist, t
        cmd = self._step(inp)
        g = cmd.diagnostics  # the skin's rows, as without a memory (d_min counts both)
        g.energy, g.active, g.failed = g.energy[:N], g.active[:N], g.failed[:N]
        return cmd

    def _self_rows(self, link, dist, direc, jac) -> None:
        """Put each geom's nearest distant own geom into its row when nearer than its point.

        The pairs whose bounding spheres come nearer than the row's point (and than the
        spring's reach) are culled in one array expression; each of those gets MuJoCo's
        exact distance in table order (a pair nearer than the row's point so far takes the
        row); the rows taken get their two-point Jacobians in one call.
        """
        m, d = self.kin.model, self.kin.data
        rows, _, _, reach = self._pairs
        P, ft = len(rows), self._fromto
        both = d.geom_xpos[self._pair_geoms]  # both geoms of every pair, in one gather
        c = both[:P] - both[P:]
        low = np.einsum("ij,ij->i", c, c)
        np.sqrt(low, out=low)
        low -= self._pair_rb
        lim = dist[rows]
        np.minimum(reach, lim, out=lim)
        cand = (low <= lim).nonzero()[0].tolist()
        if not cand:
            return
        low_l, pairs, distance = low.tolist(), self._pair_list, mujoco.mj_geomDistance
        near = dist.tolist()  # each row's nearest so far
        taken: dict[int, tuple] = {}  # row -> (pair, from-to points, direction)
        for i in cand:
            g, gid, a, r, _, _ = pairs[i]
            lim = min(r, near[g])
            if not low_l[i] <= lim:  # an earlier pair of this row got nearer
                continue
            dd = distance(m, d, gid, a, r, ft)
            if not dd < lim:
                continue
            p = ft.tolist()
            x, y, z = p[3] - p[0], p[4] - p[1], p[5] - p[2]
            nv = math.sqrt(x * x + y * y + z * z)
            if dd <= 0 or nv < 1e-9:  # touching: along the centres
                x, y, z = (-e for e in c[i].tolist())
                nv = math.sqrt(x * x + y * y + z * z)
            near[g] = max(dd, 0.0)
            u = (x / nv, y / nv, z / nv) if nv > 0 else (0.0, 0.0, 0.0)
            taken[g] = (i, p, u)
        if not taken:
            return
        # the rows taken in one array: their from-to points, then directions, then distances
        k, flat, bodies = len(taken), [], []
        for i, p, _ in taken.values():
            flat += p
            bodies += pairs[i][4:]
        for _, _, u in taken.values():
            flat += u
        flat += (near[g] for g in taken)
        arr = np.array(flat)
        pts = arr[: 6 * k].reshape(2 * k, 3)
        two = self.kin.point_jacobians(np.array(bodies, np.int64), pts)
        idx = np.fromiter(taken, np.int64, k)
        link[idx] = pts[0::2]
        direc[idx] = arr[6 * k : 9 * k].reshape(k, 3)
        dist[idx] = arr[9 * k :]
        jac[idx] = two[0::2] - two[1::2]

    def health(self) -> list[SensorHealth] | None:
        """The skin's health: each sensor's state now and its counts since :meth:`reset`.

        None without the health checks (``health=None``).
        """
        return None if self.health_checks is None else self.health_checks.report()

    def reset(self) -> None:
        """Forget the state kept between ticks (controller, held orientation, memory, health)."""
        reset = getattr(self.controller, "reset", None)
        if reset is not None:
            reset()
        if self.health_checks is not None:
            self.health_checks.reset()
        if self.memory is not None:
            self.memory.reset()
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


def controller_spec(name: str, params: ControllerParams | None = None) -> ControllerSpec:
    """The controller object of a name and its parameters, as a scenario file gives them.

    Every name is in one table, :data:`springskin.control.registry.CONTROLLERS` (this is its
    :func:`~springskin.control.registry.spec_for`, for a caller that holds a name).

    Args:
        name: ``nsb-linear``, ``nsb-arctan``, ``nsb-crisp``, ``apf``, ``qp-damper``.
        params: the typed parameters; defaults when None.

    Raises:
        InvalidName: an unknown name (the message lists every valid one).
        InvalidParameter: an unknown or invalid parameter (the message names it).
    """
    if not isinstance(name, str):
        raise InvalidParameter("controller", f"a name or a controller object, got {name!r}")
    return spec_for(name, params)


def _as_spec(controller: Any) -> ControllerSpec:
    """A controller object as given, or a law of one's own wrapped in :class:`Own`."""
    if callable(getattr(controller, "build", None)) and isinstance(
        getattr(controller, "name", None), str
    ):
        return controller
    if callable(getattr(controller, "qdot", None)):
        return Own(controller)
    raise InvalidParameter(
        "controller",
        "a name (nsb-linear, ...), a controller object (NSB(...), APF(...), QPDamper(...)) or "
        f"a law with qdot(tick), got {type(controller).__name__}",
    )


#: Own geoms farther than this many jointed links apart along the chain spring each other
#: (as the simulated sensors' self-sensing skip).
SELF_SKIP = 2


def _self_pairs(model: mujoco.MjModel, geoms: np.ndarray) -> list[tuple[int, int]]:
    """``(row, geom id)``: each geom's own geoms more than :data:`SELF_SKIP` links away.

    A pair is listed once, on the geom deeper in the body tree (whose row gets it).
    """
    parent = model.body_parentid

    def jointed_chain(b: int) -> list[int]:
        out = []
        while b > 0:
            if model.body_jntnum[b] > 0 or parent[b] == 0:
                out.append(b)
            b = int(parent[b])
        return out

    def rigid(b: int) -> int:
        while model.body_jntnum[b] == 0 and parent[b] != 0:
            b = int(parent[b])
        return b

    chains = {int(g): jointed_chain(rigid(int(model.geom_bodyid[g]))) for g in geoms}
    pairs = []
    for row, g in enumerate(geoms):
        cg = chains[int(g)]
        for a in geoms:
            ca = chains[int(a)]
            if a == g or len(ca) >= len(cg):  # only partners nearer the root
                continue
            if ca[0] in cg:
                hops = cg.index(ca[0])
            else:
                hops = SELF_SKIP + 1
            if hops > SELF_SKIP:
                pairs.append((row, int(a)))
    return pairs


def geom_springs(
    model: mujoco.MjModel, skin: Skin, geoms: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The threshold f and rest length r of each collision geom's virtual spring, from the skin.

    A geom takes the springs of the sensors on its body (the largest f and r among them); a
    body without sensors takes those of the nearest sensorised body in the body tree
    (counted in bodies, welded parts included; on a tie the smaller springs, so that an
    unsensorised link between a stiff base and a soft arm is not held back by the base's); a
    skin without sensors gives none (zero springs).

    Returns:
        (G,) thresholds [m], (G,) rest lengths [m], and (G, N) bool: the sensors each geom
        took its springs from (a geom whose sensors are all switched off is off too).
    """
    parent = model.body_parentid
    link_of = {}
    for k, link in enumerate(skin.links):
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link)
        f, r = float(skin.threshold[k]), float(skin.rest_length[k])
        old = link_of.get(b, (0.0, 0.0))
        link_of[b] = (max(old[0], f), max(old[1], r))

    # neighbours: body tree as an undirected graph
    adj: dict[int, set[int]] = {b: set() for b in range(model.nbody)}
    for b in range(1, model.nbody):
        adj[b].add(int(parent[b]))
        adj[int(parent[b])].add(b)
    thr, rest = np.zeros(len(geoms)), np.zeros(len(geoms))
    bodies = np.array(
        [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link) for link in skin.links], int
    )
    source = np.zeros((len(geoms), len(bodies)), bool)
    for g, gid in enumerate(geoms):
        start = int(model.geom_bodyid[gid])
        if start in link_of:
            thr[g], rest[g] = link_of[start]
            source[g] = bodies == start
            continue
        seen, level = {start, 0}, [start]
        found: list[tuple[float, float]] = []
        while level and not found:
            nxt = [c for b in level for c in adj[b] if c not in seen]
            seen.update(nxt)
            found = [(link_of[b], b) for b in nxt if b in link_of]
            level = nxt
        if found:
            (thr[g], rest[g]), b = min(found, key=lambda fb: (fb[0][1], fb[0][0]))
            source[g] = bodies == b
    return thr, rest, source


def _frames(m: mujoco.MjModel) -> list[str]:
    sites = [m.site(i).name for i in range(m.nsite)]
    bodies = [m.body(i).name for i in range(1, m.nbody)]
    return [s for s in sites + bodies if s]
