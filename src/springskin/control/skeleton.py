r"""What every controller does around its law: the shared skeleton of NSB, APF and qp-damper.

A controller turns one :class:`~springskin.control.types.TickInput` into one
:class:`~springskin.control.types.Command`. Around the law itself every controller does the
same work, and :class:`ControllerSkeleton` does it once:

1. **Construction**: the joint count n, the :class:`~springskin.control.types.Limits` (for n
   joints), the tick length :math:`t_s` (the :class:`~springskin.control.safety.SafetyEnvelope`
   validates both), the path task by name, the registry name.
2. **Input validation and resize**: :meth:`TickInput.check
   <springskin.control.types.TickInput.check>` runs whenever the number of sensors N changes
   (and after :meth:`~ControllerSkeleton.reset`); the reading classifier and the controller's
   own buffers are sized then (:meth:`~ControllerSkeleton._resized`).
3. **Reading classification and springs**: :func:`~springskin.control.tasks.sensed_springs`
   (failed, disabled and non-finite readings; :math:`\epsilon_k`, :math:`\sigma`, :math:`J_o`,
   the smallest distance and the combination margin), which every controller reports; with
   ``jit`` the compiled :func:`springskin.control._kernels.sensed_springs` (the same numbers
   to rounding; its :class:`~springskin.control.tasks.SpringState` has ``dropped`` None, the
   dropped sensors being among the failed ones).
4. **The safety envelope**, applied last (:meth:`~ControllerSkeleton._safe`), with the stage
   that produced a non-finite command named in the reason.
5. **Command and diagnostics assembly** (:meth:`~ControllerSkeleton._command`).
6. **Typed parameters**: :attr:`~ControllerSkeleton.params` gives the controller's
   :class:`~springskin.control.params.ControllerParams` (gains, task combination, the
   controller's own extras), from which :func:`~springskin.control.registry.make_controller`
   builds the same controller again; ``repr`` shows them.

A controller implements its law in :meth:`~ControllerSkeleton._law`, which ends in
:meth:`~ControllerSkeleton._command` (or, like the compiled NSB
step, binds a whole step of its own) and lists its parameters in
:meth:`~ControllerSkeleton._parameters`. :meth:`~ControllerSkeleton.step` calls the step
bound at construction (``self._step``): the choice between a compiled kernel and the numpy
reference is made once, never per tick.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np

from springskin._jit import jit_enabled
from springskin.control import validate as _validate
from springskin.control.params import ControllerParams
from springskin.control.readings import ReadingClassifier
from springskin.control.safety import SafetyEnvelope
from springskin.control.tasks import Sensed, SpringState, make_path_task, sensed_springs
from springskin.control.types import Command, Diagnostics, InvalidParameter, Limits, TickInput

__all__ = ["ControllerSkeleton", "Sensed", "kernel_readings", "zero_reason"]

_tuple_new = tuple.__new__  # a NamedTuple from a tuple at half the cost, per tick


def kernel_readings(inp: TickInput) -> tuple[np.ndarray, ...]:
    """A tick's readings as the kernels take them: the fields of ``_kernels.READINGS``, in order.

    Args:
        inp: the tick's input.
    """
    return (
        inp.distance,
        inp.direction,
        inp.valid,
        inp.enabled,
        inp.threshold,
        inp.rest_length,
        inp.sensor_jac,
    )


_NONFINITE = "zeroed: non-finite command"
_PATH_NONFINITE = "zeroed: non-finite path task (x, x_d, xdot_d, R, R_d or jac_g)"
_AVOIDANCE_NONFINITE = "zeroed: non-finite avoidance task"


class ControllerSkeleton:
    """The shared part of every controller (see the module docstring).

    Args:
        n: number of joints, > 0.
        limits: joint limits for n joints.
        dt: tick length :math:`t_s` [s], > 0.
        task: path task name, ``position``, ``pose`` or ``planar``.
        name: the registry name.
        jit: classify the readings and evaluate the springs with the compiled kernel; None
            follows :func:`springskin._jit.jit_enabled`. Chosen once, here.

    Raises:
        InvalidParameter: a parameter has the wrong type or value.
        InvalidName: unknown task.
    """

    #: The step bound at construction (a subclass may bind another, e.g. a compiled one).
    _step: Callable[[TickInput], Command]

    def __init__(
        self, n: int, limits: Limits, dt: float, *, task: str, name: str, jit: bool | None = None
    ) -> None:
        if jit is not None and not isinstance(jit, bool):
            raise InvalidParameter("jit", f"true, false or unset, got {jit!r}")
        self.n = _validate.positive_int("n", n)
        self.safety = SafetyEnvelope(limits, dt)
        if limits.n != self.n:
            raise InvalidParameter("limits", f"limits for n={self.n} joints, got {limits.n}")
        self.task = make_path_task(task)
        self.name = name
        self._N = -1
        self._readings = ReadingClassifier(0)
        self.jit = jit_enabled() if jit is None else jit
        if self.jit:  # the backend of the readings and springs, chosen once
            from springskin.control import _kernels

            self._sense_kernel = _kernels.sensed_springs
            self._sense_springs = self._sense_compiled
        else:
            self._sense_springs = self._sense_numpy
        self._step = self._reference_step

    # -- what it is --------------------------------------------------------------------------
    @property
    def limits(self) -> Limits:
        """The joint limits."""
        return self.safety.limits

    @property
    def dt(self) -> float:
        """The tick length [s]."""
        return self.safety.dt

    @property
    def params(self) -> ControllerParams:
        """The controller's typed parameters: gains, task combination, its own extras.

        ``make_controller(self.name, ..., params=self.params)`` builds the same controller.
        """
        gains, combination, extra = self._parameters()
        return ControllerParams(gains, combination, extra)

    def _parameters(self) -> tuple[Any, Any, dict[str, Any]]:
        """``(gains, combination, extra)`` of :attr:`params` (None: not used by this law)."""
        raise NotImplementedError

    def _repr_fields(self) -> dict[str, Any]:
        """The parameters ``repr`` shows, in order (between the task and ``dt``)."""
        return {}

    def __repr__(self) -> str:
        fields = {"name": self.name, "n": self.n, "task": self.task.name}
        fields.update(self._repr_fields())
        fields.update(dt=self.dt, limits=self.limits)
        shown = ", ".join(f"{key}={value!r}" for key, value in fields.items())
        return f"{type(self).__name__}({shown})"

    # -- state -------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the sensor count seen last (inputs are validated again on the next step).

        Also forgets whatever state the law keeps between ticks.
        """
        self._N = -1
        self._reset_state()

    def _reset_state(self) -> None:
        """Forget the law's own state between ticks (none by default)."""

    def _resize(self, inp: TickInput) -> int:
        """Validate ``inp`` and size the classifier and the law's buffers for its N."""
        N = inp.check(self.n)
        self._readings = ReadingClassifier(N)
        if not self.jit:  # bound to this N's classifier, one call less per tick
            self._sense_springs = partial(sensed_springs, self._readings)
        self._resized(N)
        self._N = N
        return N

    def _resized(self, N: int) -> None:
        """Size the law's own buffers for N sensors (nothing by default)."""

    # -- the tick ----------------------------------------------------------------------------
    def step(self, inp: TickInput) -> Command:
        """Compute one tick's command (see the controller's module docstring for the law).

        Non-finite readings are legal input: the floating-point warnings they would raise
        are silenced inside ``step`` and their values never reach the command.

        Args:
            inp: this tick's readings, kinematics and path.

        Returns:
            The limited command and its diagnostics.

        Raises:
            InvalidParameter: the input's shapes do not fit (checked when N changes).
        """
        return self._step(inp)

    @np.errstate(invalid="ignore", over="ignore", divide="ignore")
    def _reference_step(self, inp: TickInput) -> Command:
        """Validate, classify, evaluate the springs, run the law, assemble the command."""
        if len(inp.distance) != self._N:
            self._resize(inp)
        return self._law(inp, self._sense_springs(inp))

    def _sense_numpy(self, inp: TickInput) -> Sensed:
        """The readings classified and the springs, as numpy expressions."""
        return sensed_springs(self._readings, inp)

    def _sense_compiled(self, inp: TickInput) -> Sensed:
        """The readings classified and the springs, by the compiled kernel."""
        N, n = self._N, self.n
        fbuf = np.empty(2 * N + n)
        bbuf = np.empty(2 * N, np.bool_)
        sigma, norm2, d_min, margin, clean, count = self._sense_kernel(
            kernel_readings(inp), fbuf, bbuf
        )
        spring = _tuple_new(
            SpringState, (sigma, fbuf[N : 2 * N], fbuf[2 * N :], bbuf[:N], count, norm2, None)
        )
        return _tuple_new(Sensed, (fbuf[:N], bbuf[N:], d_min, margin, clean, spring))

    def _law(self, inp: TickInput, sensed: Sensed) -> Command:
        """The controller's law for one tick, ending in :meth:`_command`.

        Floating-point warnings are already silenced.
        """
        raise NotImplementedError

    def _safe(
        self,
        qdot: np.ndarray,
        q: np.ndarray,
        qdot_g: np.ndarray,
        spring: SpringState | None = None,
    ) -> tuple[np.ndarray, str | None]:
        r"""The safety envelope, naming the stage of a non-finite command.

        Args:
            qdot: (n,) the raw command.
            q: (n,) the joint positions.
            qdot_g: (n,) the path behaviour's velocity: non-finite names the path task.
            spring: the springs, when the law uses them (non-finite :math:`J_o` or
                :math:`\sigma` names the avoidance task); None when it does not.

        Returns:
            ``(qdot_safe, limited)`` as :meth:`SafetyEnvelope.apply
            <springskin.control.safety.SafetyEnvelope.apply>`.
        """
        out, limited = self.safety.apply(qdot, q)
        if limited == _NONFINITE:
            limited = (
                zero_reason(qdot_g)
                if spring is None
                else zero_reason(qdot_g, spring.J_o, spring.sigma)
            )
        return out, limited

    @staticmethod
    def _command(
        sensed: Sensed,
        qdot: np.ndarray,
        limited: str | None,
        lam: float,
        qdot_o: np.ndarray,
        qdot_g: np.ndarray,
        task_error: np.ndarray,
    ) -> Command:
        r"""Assemble the :class:`~springskin.control.Command` and its diagnostics.

        Args:
            sensed: the tick's readings and springs.
            qdot: (n,) the command, already limited.
            limited: None or why it was changed (see :class:`~springskin.control.Diagnostics`).
            lam: the task combination value :math:`\lambda` (or the law's equivalent).
            qdot_o: (n,) the avoidance behaviour's velocity.
            qdot_g: (n,) the path behaviour's velocity.
            task_error: the path task's error.
        """
        spring = sensed.spring
        diag = Diagnostics(
            spring.sigma,
            spring.energy,
            spring.J_o,
            lam,
            sensed.d_min,
            spring.active,
            sensed.failed,
            qdot_o,
            qdot_g,
            limited,
            task_error,
        )
        return Command(qdot, diag)


def zero_reason(qdot_g: np.ndarray, J_o: np.ndarray | None = None, sigma: float = 0.0) -> str:
    """Name the stage that produced a non-finite command (slow path, zeroed ticks only).

    Args:
        qdot_g: (n,) the path behaviour's velocity.
        J_o: (n,) the avoidance Jacobian the law used, or None when it uses none.
        sigma: the pseudo-energy the law used.
    """
    if not np.isfinite(qdot_g).all():
        return _PATH_NONFINITE
    if J_o is not None and not (np.isfinite(J_o).all() and np.isfinite(sigma)):
        return _AVOIDANCE_NONFINITE
    return _NONFINITE
