"""Peer methods to compare springskin's controllers with, on the same readings and scenes.

- :mod:`~springskin.peers.qp_damper`: ``qp-damper``, the velocity-damper avoidance of mink's
  ``CollisionAvoidanceLimit`` and the NEO controller as one QP per tick, on the same
  :class:`~springskin.control.TickInput` as every controller. It needs ``qpsolvers`` and
  ``daqp``, imported when a controller is built.
- mink itself, timed on the same youBot and scene, is a benchmark:
  :mod:`springskin.bench.mink` (needs ``mink``; :func:`mink_available` says whether it is
  installed).

:func:`register_peers` adds ``qp-damper`` to the controller registry (importing this package
does not; a second call does nothing), so that ``make_controller("qp-damper", ...)`` and
``springskin run --controller qp-damper`` work like the built-in names. Its ``extra``
parameters: ``d_i``, ``d_s``, ``d_s_fraction``, ``xi``, ``mu``, ``solver``, ``via_qpsolvers``,
``primal_tol`` (see :class:`QPDamperController`) and ``jit`` (the compiled readings and
springs); ``gamma_o``, ``K``, ``eps``,
``dls_damping`` and ``dls_threshold`` are accepted and ignored, as for the built-in
controllers that do not use them.

This package imports numpy and :mod:`springskin.control` only; the solvers, MuJoCo and mink
are imported where they are used.
"""

from __future__ import annotations

import importlib.util

from springskin.control import validate as _validate
from springskin.control.params import ControllerParams, Gains
from springskin.control.registry import check_parameters, controller_names, register
from springskin.control.types import Controller, Limits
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
    "PEER_CONTROLLERS",
    "QP_DAMPER_KEYS",
    "DamperProblem",
    "PeerUnavailable",
    "QPDamperController",
    "mink_available",
    "qp_damper_available",
    "qp_damper_factory",
    "register_peers",
]

#: The controller names :func:`register_peers` adds.
PEER_CONTROLLERS: tuple[str, ...] = ("qp-damper",)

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
QP_DAMPER_PARAMETERS: tuple[str, ...] = QP_DAMPER_KEYS + _IGNORED_KEYS + ("jit",)


def qp_damper_factory(
    *, n: int, limits: Limits, dt: float, task: str, params: ControllerParams
) -> Controller:
    """The registry factory of ``qp-damper`` (see :func:`register_peers`).

    Raises:
        InvalidParameter: an unknown or invalid parameter (the message names it).
        PeerUnavailable: qpsolvers or daqp is not installed.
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
    gamma_g = (params.gains or Gains()).gamma_g
    jit = extra.get("jit")
    return QPDamperController(n, limits, dt, task=task, gamma_g=gamma_g, jit=jit, **kw)


def mink_available() -> bool:
    """True when the ``mink`` package can be imported (for :mod:`springskin.bench.mink`)."""
    try:
        return importlib.util.find_spec("mink") is not None
    except (ImportError, ValueError):  # a broken or blocked installation
        return False


def register_peers() -> None:
    """Register the peer controllers (``qp-damper``) by name; calling it again does nothing.

    A name already registered (by an earlier call, or by the user) is left as it is.
    """
    names = controller_names()
    if "qp-damper" not in names:
        register("qp-damper", qp_damper_factory)
