r"""Controllers as objects: what a :class:`~springskin.SkinController` is built with.

A controller is chosen by a small frozen dataclass that holds its parameters, checked at
construction, and builds the per-tick controller for a robot (its joint count, limits, tick
length and path task)::

    NSB(combination=Linear(eps=0.08), gains=Gains(1, 2), escape=Escape(1.0),
        closing=Closing(1.0, 10.0), sidestep=Sidestep(2.0))
    APF(eta=0.02)
    QPDamper(xi=1.0)  # springskin.peers (its solver, daqp, comes with the sim extra)

and is passed as ``SkinController(robot, skin, controller=NSB(...))``. The names of the
scenario files (``nsb-linear`` and its ``[robot.params]``) map to these objects in one table,
:mod:`springskin.control.registry`; nothing global changes when a controller is built.

A law of one's own is smaller still (:class:`Law`): an object with
``qdot(tick: Tick) -> numpy array``. It receives the tick's readings and Jacobians as a
:class:`Tick` (the distances already cleaned: failed, disabled and out-of-range readings are
``inf``) together with the path behaviour's velocity, and returns the joint velocities; the
safety envelope (speed and position limits, a non-finite command zeroed) and the diagnostics
are applied around it as for every built-in controller. ``examples/own_law.py`` implements
one.

Every object has ``name`` (the table's name, for records) and ``build(n=, limits=, dt=,
task=, jit=)``; ``jit`` is an argument of ``build`` (the compiled kernels or the numpy
reference; None: :func:`springskin._jit.jit_enabled`), not a parameter of the law.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, NamedTuple, Protocol, runtime_checkable

import numpy as np

from springskin.control import validate as _validate
from springskin.control.apf import APFController
from springskin.control.combination import (
    ArctanCombination,
    CrispCombination,
    LinearCombination,
    TaskCombination,
)
from springskin.control.dls import DampedLeastSquares, path_velocity
from springskin.control.nsb import NSBController
from springskin.control.params import Combination, ControllerParams, Gains
from springskin.control.skeleton import ControllerSkeleton
from springskin.control.tasks import Sensed
from springskin.control.types import Command, Controller, InvalidParameter, Limits, TickInput

__all__ = [
    "APF",
    "DLS",
    "NSB",
    "Arctan",
    "Closing",
    "ControllerSpec",
    "Crisp",
    "Escape",
    "Gains",
    "Law",
    "Linear",
    "Own",
    "OwnLawController",
    "Sidestep",
    "Tick",
]


@runtime_checkable
class ControllerSpec(Protocol):
    """What ``SkinController(..., controller=...)`` takes: a controller's parameters.

    Attributes:
        name: the controller's name in records (``nsb-linear``, ``apf``, ...).
    """

    name: str

    def build(
        self, *, n: int, limits: Limits, dt: float, task: str = "position", jit: bool | None = None
    ) -> Controller:
        """The per-tick controller for n joints (``step(TickInput) -> Command``)."""
        ...


# -- the task combination functions --------------------------------------------------------
@dataclass(frozen=True)
class Linear:
    r"""The linear ramp :math:`\lambda` of half-width :math:`\epsilon` [m] around f (> 0)."""

    eps: float = 0.08
    kind: ClassVar[str] = "linear"

    def __post_init__(self) -> None:
        object.__setattr__(self, "eps", _validate.positive("combination.eps", self.eps))

    def function(self) -> TaskCombination:
        """The combination function the controller evaluates."""
        return LinearCombination(self.eps)

    def combination(self) -> Combination:
        """As :class:`~springskin.control.params.Combination` (what ``params`` shows)."""
        return Combination("linear", eps=self.eps)


@dataclass(frozen=True)
class Arctan:
    r""":math:`\lambda = \frac{1}{\pi}\arctan(-K(d - f)) + \frac12`, steepness K [1/m] (> 0)."""

    K: float = 50.0  # noqa: N815 - the thesis's name
    kind: ClassVar[str] = "arctan"

    def __post_init__(self) -> None:
        object.__setattr__(self, "K", _validate.positive("combination.K", self.K))

    def function(self) -> TaskCombination:
        """The combination function the controller evaluates."""
        return ArctanCombination(self.K)

    def combination(self) -> Combination:
        """As :class:`~springskin.control.params.Combination` (what ``params`` shows)."""
        return Combination("arctan", K=self.K)


@dataclass(frozen=True)
class Crisp:
    r"""The crisp switch: :math:`\lambda = 1` below f, else 0 (the baseline)."""

    kind: ClassVar[str] = "crisp"

    def function(self) -> TaskCombination:
        """The combination function the controller evaluates."""
        return CrispCombination()

    def combination(self) -> Combination:
        """As :class:`~springskin.control.params.Combination` (what ``params`` shows)."""
        return Combination("crisp")


_COMBINATIONS = {c.kind: c for c in (Linear, Arctan, Crisp)}


# -- the options of the NSB law ------------------------------------------------------------
@dataclass(frozen=True)
class Escape:
    r"""The deadlock escape (:mod:`springskin.control.escape`): gain :math:`k_e \ge 0`."""

    gain: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "gain", _validate.nonnegative("escape_gain", self.gain))


@dataclass(frozen=True)
class Closing:
    r"""Springs grown by closing speed (:mod:`springskin.control.closing`).

    Attributes:
        gain: :math:`k_c \ge 0` [s].
        bandwidth: :math:`\omega` [rad/s] of the closing-speed observers, > 0.
    """

    gain: float = 1.0
    bandwidth: float = 10.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "gain", _validate.nonnegative("closing_gain", self.gain))
        object.__setattr__(
            self, "bandwidth", _validate.positive("closing_bandwidth", self.bandwidth)
        )


@dataclass(frozen=True)
class Sidestep:
    r"""Step out of a fast obstacle's line (:mod:`springskin.control.sidestep`).

    Attributes:
        gain: :math:`k_s \ge 0` (dimensionless; the push turns by up to :math:`\arctan k_s`).
        speed: :math:`v_r` [m/s], the robot's straight retreat speed, > 0.
        bandwidth: :math:`\omega` [rad/s] of the obstacle-point observers, > 0.
    """

    gain: float = 2.0
    speed: float = 0.8
    bandwidth: float = 5.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "gain", _validate.nonnegative("sidestep_gain", self.gain))
        object.__setattr__(self, "speed", _validate.positive("sidestep_speed", self.speed))
        object.__setattr__(
            self, "bandwidth", _validate.positive("sidestep_bandwidth", self.bandwidth)
        )

    def extra(self) -> dict[str, float]:
        """As a flat table's keys."""
        return {
            "sidestep_gain": self.gain,
            "sidestep_speed": self.speed,
            "sidestep_bandwidth": self.bandwidth,
        }


_SIDESTEP_KEYS = ("sidestep_gain", "sidestep_speed", "sidestep_bandwidth")


@dataclass(frozen=True)
class DLS:
    """The path task's damped least squares: damping and singular-value threshold."""

    damping: float = 0.04
    threshold: float = 0.04

    def __post_init__(self) -> None:
        object.__setattr__(self, "damping", _validate.positive("dls_damping", self.damping))
        object.__setattr__(
            self,
            "threshold",
            _validate.positive("dls_threshold", self.threshold, allow_inf=True),
        )

    def solver(self) -> DampedLeastSquares:
        """The solver the controllers use."""
        return DampedLeastSquares(self.damping, self.threshold)

    @classmethod
    def from_extra(cls, extra: dict[str, Any]) -> DLS:
        """From a flat table's ``dls_damping`` and ``dls_threshold`` (defaults when absent)."""
        return cls(**{k.removeprefix("dls_"): extra[k] for k in _DLS_KEYS if k in extra})

    def extra(self) -> dict[str, float]:
        """As a flat table's keys."""
        return {"dls_damping": self.damping, "dls_threshold": self.threshold}


_DLS_KEYS = ("dls_damping", "dls_threshold")


def _weights(name: str, value: Any) -> tuple[float, ...] | None:
    if value is None:
        return None
    if isinstance(value, str) or not hasattr(value, "__len__"):
        raise InvalidParameter(name, f"positive numbers, got {type(value).__name__}")
    return _validate.positive_vector(name, value, len(value))


def _check(name: str, value: Any, cls: type | tuple[type, ...], what: str) -> None:
    if not isinstance(value, cls):
        raise InvalidParameter(name, f"{what}, got {type(value).__name__}")


# -- the controllers -----------------------------------------------------------------------
@dataclass(frozen=True)
class NSB:
    r"""The null-space-based behavioural controller (:mod:`springskin.control.nsb`).

    Attributes:
        combination: the task combination function :math:`\lambda`: :class:`Linear`,
            :class:`Arctan` or :class:`Crisp`.
        gains: :math:`\gamma_o` (avoidance) and :math:`\gamma_g` (path) [1/s].
        escape: the deadlock escape, or None (the thesis's law).
        closing: springs grown by closing speed, or None (the thesis's law).
        dls: the path task's damped least squares.
        joint_weights: per-joint costs (one per joint, > 0), or None.
        sidestep: step out of a fast obstacle's line, or None (the thesis's law).
    """

    combination: Linear | Arctan | Crisp = field(default_factory=Linear)
    gains: Gains = field(default_factory=Gains)
    escape: Escape | None = None
    closing: Closing | None = None
    dls: DLS = field(default_factory=DLS)
    joint_weights: tuple[float, ...] | None = None
    sidestep: Sidestep | None = None

    def __post_init__(self) -> None:
        _check("NSB.combination", self.combination, (Linear, Arctan, Crisp),
               "a Linear, Arctan or Crisp")  # fmt: skip
        _check("NSB.gains", self.gains, Gains, "a Gains")
        if self.gains.gamma_o is None:
            raise InvalidParameter("NSB.gains.gamma_o", "a number > 0, got None")
        if self.escape is not None:
            _check("NSB.escape", self.escape, Escape, "an Escape or None")
        if self.closing is not None:
            _check("NSB.closing", self.closing, Closing, "a Closing or None")
        if self.sidestep is not None:
            _check("NSB.sidestep", self.sidestep, Sidestep, "a Sidestep or None")
        _check("NSB.dls", self.dls, DLS, "a DLS")
        object.__setattr__(self, "joint_weights", _weights("joint_weights", self.joint_weights))

    @property
    def name(self) -> str:
        """``nsb-`` and the combination's kind (``nsb-linear``, ...)."""
        return f"nsb-{self.combination.kind}"

    def build(
        self, *, n: int, limits: Limits, dt: float, task: str = "position", jit: bool | None = None
    ) -> NSBController:
        """The :class:`~springskin.control.nsb.NSBController` for n joints."""
        options: dict[str, float] = {}
        if self.escape is not None:
            options["escape_gain"] = self.escape.gain
        if self.closing is not None:
            options["closing_gain"] = self.closing.gain
            options["closing_bandwidth"] = self.closing.bandwidth
        if self.sidestep is not None:
            options.update(self.sidestep.extra())
        return NSBController(
            n,
            limits,
            dt,
            self.combination.function(),
            task=task,
            gamma_o=self.gains.gamma_o,
            gamma_g=self.gains.gamma_g,
            dls=self.dls.solver(),
            name=self.name,
            joint_weights=self.joint_weights,
            jit=jit,
            **options,
        )

    def params(self) -> ControllerParams:
        """The same parameters as a scenario's ``[robot.params]`` groups them."""
        extra: dict[str, Any] = {}
        if (self.dls) != DLS():
            extra.update(self.dls.extra())
        if self.joint_weights is not None:
            extra["joint_weights"] = self.joint_weights
        if self.escape is not None:
            extra["escape_gain"] = self.escape.gain
        if self.closing is not None:
            extra["closing_gain"] = self.closing.gain
            extra["closing_bandwidth"] = self.closing.bandwidth
        if self.sidestep is not None:
            extra.update(self.sidestep.extra())
        return ControllerParams(self.gains, self.combination.combination(), extra)

    @classmethod
    def from_params(cls, kind: str, params: ControllerParams) -> NSB:
        """From a scenario's parameters (extras checked by the table, ``jit`` left out)."""
        extra = dict(params.extra)
        c = params.combination or Combination(kind)
        comb = {"linear": lambda: Linear(c.eps), "arctan": lambda: Arctan(c.K), "crisp": Crisp}
        escape = Escape(extra["escape_gain"]) if "escape_gain" in extra else None
        closing = None
        if "closing_gain" in extra or "closing_bandwidth" in extra:
            closing = Closing(extra.get("closing_gain", 0.0), extra.get("closing_bandwidth", 10.0))
        sidestep = None
        if any(k in extra for k in _SIDESTEP_KEYS):
            sidestep = Sidestep(
                **{k.removeprefix("sidestep_"): extra[k] for k in _SIDESTEP_KEYS if k in extra}
            )
        return cls(
            comb[kind](),
            params.gains or Gains(),
            escape,
            closing,
            DLS.from_extra(extra),
            extra.get("joint_weights"),
            sidestep,
        )


@dataclass(frozen=True)
class APF:
    r"""The artificial potential field baseline (:mod:`springskin.control.apf`).

    Attributes:
        k_p: attraction gain [1/s], > 0.
        eta: repulsion gain, > 0.
        rho_0: influence distance [m]; None: each sensor's rest length :math:`r_k`.
        damping: divides both velocities, > 0.
        rho_min: the smallest distance the repulsion divides by [m], > 0.
        feedforward: add the path's feed-forward velocity.
        dls: the feed-forward's damped least squares.
        joint_weights: per-joint costs (one per joint, > 0), or None.
    """

    k_p: float = 2.0
    eta: float = 0.02
    rho_0: float | None = None
    damping: float = 1.0
    rho_min: float = 1e-3
    feedforward: bool = True
    dls: DLS = field(default_factory=DLS)
    joint_weights: tuple[float, ...] | None = None

    name: ClassVar[str] = "apf"

    def __post_init__(self) -> None:
        for key in ("k_p", "eta", "damping", "rho_min"):
            object.__setattr__(self, key, _validate.positive(key, getattr(self, key)))
        if self.rho_0 is not None:
            object.__setattr__(self, "rho_0", _validate.positive("rho_0", self.rho_0))
        _validate.flag("feedforward", self.feedforward)
        _check("APF.dls", self.dls, DLS, "a DLS")
        object.__setattr__(self, "joint_weights", _weights("joint_weights", self.joint_weights))

    def build(
        self, *, n: int, limits: Limits, dt: float, task: str = "position", jit: bool | None = None
    ) -> APFController:
        """The :class:`~springskin.control.apf.APFController` for n joints."""
        return APFController(
            n,
            limits,
            dt,
            task=task,
            k_p=self.k_p,
            eta=self.eta,
            rho_0=self.rho_0,
            damping=self.damping,
            rho_min=self.rho_min,
            feedforward=self.feedforward,
            dls=self.dls.solver(),
            joint_weights=self.joint_weights,
            name="apf",
            jit=jit,
        )

    def params(self) -> ControllerParams:
        """The same parameters as a scenario's ``[robot.params]`` groups them."""
        extra: dict[str, Any] = {"k_p": self.k_p, "eta": self.eta}
        if self.rho_0 is not None:
            extra["rho_0"] = self.rho_0
        extra.update(damping=self.damping, rho_min=self.rho_min, feedforward=self.feedforward)
        extra.update(self.dls.extra())
        if self.joint_weights is not None:
            extra["joint_weights"] = self.joint_weights
        return ControllerParams(None, None, extra)

    @classmethod
    def from_params(cls, params: ControllerParams) -> APF:
        r"""From a scenario's parameters: ``k_p`` defaults to the gains' :math:`\gamma_g`."""
        extra = dict(params.extra)
        kw = {k: extra[k] for k in _APF_KEYS if k in extra}
        kw.setdefault("k_p", (params.gains or Gains()).gamma_g)
        return cls(**kw, dls=DLS.from_extra(extra))


_APF_KEYS = ("k_p", "eta", "rho_0", "damping", "rho_min", "feedforward", "joint_weights")


# -- a law of one's own --------------------------------------------------------------------
class Tick(NamedTuple):
    r"""What a :class:`Law` receives each tick (n joints, N sensors; arrays read-only).

    Attributes:
        q: (n,) joint positions [m, rad].
        distance: (N,) distances :math:`d_k` [m]; ``inf`` where nothing is seen or the
            reading failed or the sensor is disabled (the law need not check).
        direction: (N, 3) unit vectors :math:`v_k` from each sensor to its obstacle point.
        sensor_jac: (N, 3, n) sensor Jacobians :math:`J_{s_k}`.
        rest_length: (N,) spring rest lengths :math:`r_k` [m].
        threshold: (N,) thresholds :math:`f_k` [m].
        qdot_path: (n,) the path behaviour's velocity :math:`\dot q_g` (closed-loop inverse
            kinematics towards the target with gain :math:`\gamma_g`).
        dt: the tick length [s].
        t: time [s].
        inp: everything else of the tick (the controlled frame's pose and Jacobian, the
            target, the raw readings): the :class:`~springskin.control.types.TickInput`.
    """

    q: np.ndarray
    distance: np.ndarray
    direction: np.ndarray
    sensor_jac: np.ndarray
    rest_length: np.ndarray
    threshold: np.ndarray
    qdot_path: np.ndarray
    dt: float
    t: float
    inp: TickInput


@runtime_checkable
class Law(Protocol):
    """A control law of one's own: one method.

    ``qdot(tick)`` receives the tick's :class:`Tick` and returns the (n,) joint velocities
    [m/s, rad/s]. The safety envelope limits them afterwards (a non-finite command is
    zeroed). A ``reset()`` method, if present, is called by ``SkinController.reset``.
    """

    def qdot(self, tick: Tick) -> np.ndarray:
        """The joint velocities for this tick."""
        ...


@dataclass(frozen=True)
class Own:
    r"""A :class:`Law` with the path behaviour it receives (what ``controller=law`` builds).

    Attributes:
        law: the law (an object with ``qdot(tick)``).
        gamma_g: the path behaviour's gain :math:`\gamma_g` [1/s], > 0.
        dls: the path behaviour's damped least squares.
        name: the name in records; the law's ``name`` attribute, else its class name.
    """

    law: Law
    gamma_g: float = 2.0
    dls: DLS = field(default_factory=DLS)
    name: str = ""

    def __post_init__(self) -> None:
        if not callable(getattr(self.law, "qdot", None)):
            raise InvalidParameter(
                "controller", f"an object with qdot(tick), got {type(self.law).__name__}"
            )
        object.__setattr__(self, "gamma_g", _validate.positive("gamma_g", self.gamma_g))
        _check("Own.dls", self.dls, DLS, "a DLS")
        if not self.name:
            name = getattr(self.law, "name", None)
            object.__setattr__(
                self, "name", name if isinstance(name, str) and name else type(self.law).__name__
            )

    def build(
        self, *, n: int, limits: Limits, dt: float, task: str = "position", jit: bool | None = None
    ) -> OwnLawController:
        """The controller that runs the law inside the shared skeleton."""
        return OwnLawController(self, n, limits, dt, task=task, jit=jit)

    def params(self) -> ControllerParams:
        """The path gain (the law's own parameters are its own)."""
        return ControllerParams(Gains(None, self.gamma_g), None, self.dls.extra())


class OwnLawController(ControllerSkeleton):
    r"""A :class:`Law` run as a controller: readings cleaned, path velocity, safety envelope.

    The diagnostics are those of every controller: the springs (:math:`\sigma`,
    :math:`J_o`, compressed ones) for the record, ``lam`` = 1 when a spring is compressed
    (else 0), ``qdot_o`` the law's command before the limits.
    """

    def __init__(
        self,
        own: Own,
        n: int,
        limits: Limits,
        dt: float,
        *,
        task: str = "position",
        jit: bool | None = None,
    ) -> None:
        super().__init__(n, limits, dt, task=task, name=own.name, jit=jit)
        self.own = own
        self.law = own.law
        self._dls = own.dls.solver()
        self._ones = np.ones(self.n)
        self._ones.setflags(write=False)

    def _parameters(self) -> tuple[Any, Any, dict[str, Any]]:
        p = self.own.params()
        return p.gains, p.combination, dict(p.extra)

    def _repr_fields(self) -> dict[str, Any]:
        return {"law": self.law, "gamma_g": self.own.gamma_g}

    def _reset_state(self) -> None:
        reset = getattr(self.law, "reset", None)
        if callable(reset):
            reset()

    def _law(self, inp: TickInput, sensed: Sensed) -> Command:
        e, J, xdot = self.task.evaluate(inp)
        d = self._dls
        qdot_g, _ = path_velocity(
            J,
            xdot.tolist(),
            e.tolist(),
            self.own.gamma_g,
            self._ones,
            False,
            d.damping * d.damping,
            1.0 / (d.threshold * d.threshold),
        )
        tick = Tick(
            inp.q,
            sensed.d_eff,
            inp.direction,
            inp.sensor_jac,
            inp.rest_length,
            inp.threshold,
            qdot_g,
            self.dt,
            inp.t,
            inp,
        )
        raw = self.law.qdot(tick)
        try:
            qdot = np.asarray(raw, dtype=float)
        except (TypeError, ValueError):
            raise InvalidParameter(
                f"{self.name}.qdot", f"{self.n} numbers, got {type(raw).__name__}"
            ) from None
        if qdot.shape != (self.n,):
            raise InvalidParameter(f"{self.name}.qdot", f"shape ({self.n},), got {qdot.shape}")
        out, limited = self._safe(qdot, inp.q, qdot_g)
        lam = 1.0 if sensed.spring.active.any() else 0.0
        return self._command(sensed, out, limited, lam, qdot, qdot_g, e)
