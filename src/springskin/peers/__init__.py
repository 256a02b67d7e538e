"""Peer methods to compare springskin's controllers with, on the same readings and scenes.

- :mod:`~springskin.peers.qp_damper`: ``qp-damper``, the velocity-damper avoidance of mink's
  ``CollisionAvoidanceLimit`` and the NEO controller as one QP per tick, on the same
  :class:`~springskin.control.TickInput` as every controller. It needs ``qpsolvers`` and
  ``daqp``, imported when a controller is built.
- mink itself, timed on the same youBot and scene, is a benchmark:
  :mod:`springskin.bench.mink` (needs ``mink``; :func:`mink_available` says whether it is
  installed).

:class:`QPDamper` is ``qp-damper`` as an object (``SkinController(..., controller=QPDamper())``);
the name ``qp-damper`` maps to :meth:`QPDamper.from_params` in the one table of names,
:data:`springskin.control.registry.CONTROLLERS` (which imports this package when the name is
first used; nothing is registered), so ``make_controller("qp-damper", ...)`` works like the
built-in names. Its ``extra`` parameters: ``d_i``, ``d_s``, ``d_s_fraction``, ``xi``, ``mu``,
``solver``, ``via_qpsolvers``, ``primal_tol`` (see :class:`QPDamperController`); ``gamma_o``,
``K``, ``eps``, ``dls_damping`` and ``dls_threshold`` are accepted and ignored, as for the
built-in controllers that do not use them. ``jit`` (the compiled readings and springs) is an
argument of :meth:`QPDamper.build`, not a parameter.

This package imports numpy and :mod:`springskin.control` only; the solvers, MuJoCo and mink
are imported where they are used.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from typing import ClassVar

from springskin.control import validate as _validate
from springskin.control.params import ControllerParams, Gains
from springskin.control.registry import check_parameters
from springskin.control.types import InvalidParameter, Limits
from springskin.peers.qp_damper import (
    DAMPER_DEFAULTS,
    MIN_DAMPER_SPAN,
    DamperProblem,
    PeerUnavailable,
    QPDamperController,
    qp_damper_available,
)

__all__ = [
    "DAMPER_DEFAULTS",
    "MIN_DAMPER_SPAN",
    "QPDamper",
    "QP_DAMPER_KEYS",
    "DamperProblem",
    "PeerUnavailable",
    "QPDamperController",
    "mink_available",
    "qp_damper_available",
]

#: The ``extra`` parameters ``qp-damper`` reads.
QP_DAMPER_KEYS: tuple[str, ...] = (
    "d_i",
    "d_s",
    "d_s_fraction",
    "xi",
    "mu",
    "solver",
    "via_qpsolvers",
    "primal_tol",
)
_IGNORED_KEYS = ("dls_damping", "dls_threshold")
#: Every controller-specific parameter ``qp-damper`` accepts (besides the common ones).
QP_DAMPER_PARAMETERS: tuple[str, ...] = QP_DAMPER_KEYS + _IGNORED_KEYS


@dataclass(frozen=True)
class QPDamper:
    r"""The peer ``qp-damper`` as an object (see :class:`QPDamperController` for the law).

    Attributes:
        gamma_g: path gain :math:`\gamma_g` [1/s], > 0.
        d_i: influence distance [m]; None: each sensor's rest length.
        d_s: security distance [m]; None: each sensor's threshold times ``d_s_fraction``.
        d_s_fraction: see ``d_s``, >= 0.
        xi: the damper's gain [m/s], > 0.
        mu: the regulariser's weight, > 0.
        solver: ``daqp``, or any solver of qpsolvers with ``via_qpsolvers``.
        via_qpsolvers: solve through qpsolvers instead of DAQP's own API.
        primal_tol: the solver's primal tolerance, > 0.
    """

    gamma_g: float = 2.0
    d_i: float | None = DAMPER_DEFAULTS["d_i"]
    d_s: float | None = DAMPER_DEFAULTS["d_s"]
    d_s_fraction: float = DAMPER_DEFAULTS["d_s_fraction"]
    xi: float = DAMPER_DEFAULTS["xi"]
    mu: float = DAMPER_DEFAULTS["mu"]
    solver: str = "daqp"
    via_qpsolvers: bool = False
    primal_tol: float = 1e-9

    name: ClassVar[str] = "qp-damper"

    def __post_init__(self) -> None:
        for key in ("gamma_g", "xi", "mu", "primal_tol"):
            object.__setattr__(self, key, _validate.positive(key, getattr(self, key)))
        if self.d_i is not None:
            object.__setattr__(self, "d_i", _validate.positive("d_i", self.d_i))
        if self.d_s is not None:
            object.__setattr__(self, "d_s", _validate.nonnegative("d_s", self.d_s))
        object.__setattr__(
            self, "d_s_fraction", _validate.nonnegative("d_s_fraction", self.d_s_fraction)
        )
        _validate.flag("via_qpsolvers", self.via_qpsolvers)
        if not isinstance(self.solver, str) or not self.solver:
            raise InvalidParameter("solver", f"a QP solver name, got {self.solver!r}")

    def build(
        self, *, n: int, limits: Limits, dt: float, task: str = "position", jit: bool | None = None
    ) -> QPDamperController:
        """The :class:`QPDamperController` for n joints.

        Raises:
            PeerUnavailable: qpsolvers or daqp is not installed.
        """
        kw = {key: getattr(self, key) for key in QP_DAMPER_KEYS}
        return QPDamperController(n, limits, dt, task=task, gamma_g=self.gamma_g, jit=jit, **kw)

    def params(self) -> ControllerParams:
        """The same parameters as a scenario's ``[robot.params]`` groups them."""
        extra = {k: getattr(self, k) for k in QP_DAMPER_KEYS if getattr(self, k) is not None}
        return ControllerParams(Gains(None, self.gamma_g), None, extra)

    @classmethod
    def from_params(cls, params: ControllerParams) -> QPDamper:
        """From a scenario's parameters (a flat table gives ``via_qpsolvers`` as 0 or 1).

        Raises:
            InvalidParameter: an unknown or invalid parameter (the message names it).
        """
        extra = dict(params.extra)
        check_parameters("qp-damper", extra, QP_DAMPER_PARAMETERS)
        kw = {key: extra[key] for key in QP_DAMPER_KEYS if key in extra}
        if "via_qpsolvers" in kw and not isinstance(kw["via_qpsolvers"], bool):
            # scenario files give numbers only: accept 0 and 1
            value = kw["via_qpsolvers"]
            if value in (0, 1):
                kw["via_qpsolvers"] = bool(value)
            _validate.flag("via_qpsolvers", kw["via_qpsolvers"])
        return cls(gamma_g=(params.gains or Gains()).gamma_g, **kw)


def mink_available() -> bool:
    """True when the ``mink`` package can be imported (for :mod:`springskin.bench.mink`)."""
    try:
        return importlib.util.find_spec("mink") is not None
    except (ImportError, ValueError):  # a broken or blocked installation
        return False
