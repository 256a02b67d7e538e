"""Controllers by name.

:func:`make_controller` builds any registered controller from one set of parameters;
:func:`register` adds new ones (a factory taking the same keyword arguments).

Built in (:data:`CONTROLLER_NAMES`):

- ``nsb-arctan``, ``nsb-linear``, ``nsb-crisp``: :class:`~springskin.control.nsb.NSBController`
  with the arctan (``K``), linear (``eps``) or crisp task combination function.
- ``apf``: :class:`~springskin.control.apf.APFController`.

``extra`` keyword arguments: ``dls_damping`` and ``dls_threshold`` (the path task's
:class:`~springskin.control.dls.DampedLeastSquares`) for every built-in controller;
``joint_weights`` (per-joint costs, see :class:`~springskin.control.nsb.NSBController`); for
``apf`` also ``k_p`` (default ``gamma_g``), ``eta``, ``rho_0``, ``damping``, ``rho_min`` and
``feedforward``. Parameters a controller does not use (``K`` for ``nsb-linear``, ``gamma_o``
for ``apf``, ...) are accepted and ignored; unknown ones are an error.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from springskin.control import _validate
from springskin.control.apf import APFController
from springskin.control.combination import (
    ArctanCombination,
    CrispCombination,
    LinearCombination,
)
from springskin.control.dls import DampedLeastSquares
from springskin.control.nsb import NSBController
from springskin.control.tasks import PATH_TASK_NAMES
from springskin.control.types import Controller, InvalidParameter, Limits
from springskin.errors import InvalidName, SpringskinError, did_you_mean

__all__ = [
    "CONTROLLER_NAMES",
    "ControllerFactory",
    "COMMON_KEYS",
    "check_parameters",
    "controller_names",
    "make_controller",
    "register",
]

#: A controller factory: called with keyword arguments ``n``, ``limits``, ``dt``, ``task``,
#: ``gamma_o``, ``gamma_g``, ``K``, ``eps`` (already validated) and the ``extra`` ones.
ControllerFactory = Callable[..., Controller]

#: The built-in controllers (see :func:`controller_names` for all registered ones).
CONTROLLER_NAMES: tuple[str, ...] = ("nsb-arctan", "nsb-linear", "nsb-crisp", "apf")

_DLS_KEYS = ("dls_damping", "dls_threshold")
_APF_KEYS = ("k_p", "eta", "rho_0", "damping", "rho_min", "feedforward", "joint_weights")


#: The parameters every controller accepts (validated by :func:`make_controller`).
COMMON_KEYS = ("gamma_o", "gamma_g", "K", "eps")


def check_parameters(name: str, extra: dict[str, Any], allowed: tuple[str, ...]) -> None:
    """Refuse unknown controller parameters, listing every parameter the controller accepts.

    Args:
        name: the controller's name, for the message.
        extra: the controller-specific keyword arguments given.
        allowed: the controller-specific keys it accepts (the common ones, ``gamma_o``,
            ``gamma_g``, ``K`` and ``eps``, are listed with them).

    Raises:
        InvalidParameter: a key is unknown; the message suggests the closest valid one.
    """
    unknown = sorted(set(extra) - set(allowed))
    if unknown:
        every = sorted(set(allowed) | set(COMMON_KEYS), key=str.lower)
        hint = did_you_mean(unknown[0], every)
        err = InvalidParameter(unknown[0], "")
        also = f" (also unknown: {', '.join(unknown[1:])})" if len(unknown) > 1 else ""
        err.expected = f"a parameter of controller {name!r}"
        err.args = (
            f"{unknown[0]}: unknown parameter of controller {name!r}{hint or ';'} "
            f"valid: {', '.join(every)}{also}",
        )
        raise err


_check_extra = check_parameters


def _dls(extra: dict[str, Any]) -> DampedLeastSquares:
    return DampedLeastSquares(
        **{key.removeprefix("dls_"): extra[key] for key in _DLS_KEYS if key in extra}
    )


def _nsb_factory(name: str, combination: Callable[[float, float], Any]) -> ControllerFactory:
    def factory(
        *,
        n: int,
        limits: Limits,
        dt: float,
        task: str,
        gamma_o: float,
        gamma_g: float,
        K: float,
        eps: float,
        **extra: Any,
    ) -> Controller:
        _check_extra(name, extra, _DLS_KEYS + ("joint_weights", "jit"))
        return NSBController(
            n,
            limits,
            dt,
            combination(K, eps),
            task=task,
            gamma_o=gamma_o,
            gamma_g=gamma_g,
            dls=_dls(extra),
            name=name,
            joint_weights=extra.get("joint_weights"),
            jit=extra.get("jit"),
        )

    return factory


def _apf_factory(
    *,
    n: int,
    limits: Limits,
    dt: float,
    task: str,
    gamma_o: float,
    gamma_g: float,
    K: float,
    eps: float,
    **extra: Any,
) -> Controller:
    _check_extra("apf", extra, _APF_KEYS + _DLS_KEYS)
    params = {key: extra[key] for key in _APF_KEYS if key in extra}
    params.setdefault("k_p", gamma_g)
    return APFController(n, limits, dt, task=task, dls=_dls(extra), name="apf", **params)


_REGISTRY: dict[str, ControllerFactory] = {
    "nsb-arctan": _nsb_factory("nsb-arctan", lambda K, eps: ArctanCombination(K)),
    "nsb-linear": _nsb_factory("nsb-linear", lambda K, eps: LinearCombination(eps)),
    "nsb-crisp": _nsb_factory("nsb-crisp", lambda K, eps: CrispCombination()),
    "apf": _apf_factory,
}


def controller_names() -> tuple[str, ...]:
    """All registered controller names: the built-in ones first, then in registration order."""
    return tuple(_REGISTRY)


def register(name: str, factory: ControllerFactory, *, replace: bool = False) -> None:
    """Register a controller factory under ``name``.

    Args:
        name: the controller name, e.g. ``qp-damper``.
        factory: called as ``factory(n=..., limits=..., dt=..., task=..., gamma_o=...,
            gamma_g=..., K=..., eps=..., **extra)`` with the common parameters already
            validated; it must validate ``extra`` itself (raise a ``SpringskinError`` naming
            an unknown key) and return a :class:`~springskin.control.types.Controller`.
        replace: allow replacing an existing registration.

    Raises:
        SpringskinError: ``name`` is empty or taken (without ``replace``), or ``factory`` is
            not callable.
    """
    if not isinstance(name, str) or not name:
        raise InvalidParameter("name", f"a non-empty string, got {name!r}")
    if not callable(factory):
        raise InvalidParameter("factory", f"a callable, got {type(factory).__name__}")
    if name in _REGISTRY and not replace:
        raise SpringskinError(f"controller {name!r} is already registered (pass replace=True)")
    _REGISTRY[name] = factory


def make_controller(
    name: str,
    *,
    n: int,
    limits: Limits,
    dt: float,
    task: str = "position",
    gamma_o: float = 1.0,
    gamma_g: float = 2.0,
    K: float = 50.0,
    eps: float = 0.08,
    **extra: Any,
) -> Controller:
    r"""Build a controller by name.

    Args:
        name: one of :func:`controller_names`.
        n: number of joints.
        limits: joint limits for ``n`` joints.
        dt: tick length :math:`t_s` [s].
        task: path task, one of ``position``, ``pose``, ``planar``.
        gamma_o: avoidance gain :math:`\gamma_o` [1/s].
        gamma_g: path gain :math:`\gamma_g` [1/s].
        K: arctan steepness [1/m] (``nsb-arctan``).
        eps: linear ramp half-width :math:`\epsilon` [m] (``nsb-linear``).
        **extra: controller-specific parameters (see the module docstring).

    Returns:
        The controller.

    Raises:
        InvalidName: unknown controller or task name (the message lists the valid ones).
        SpringskinError: a parameter is unknown, ill-typed or out of range (the message
            names it).
    """
    try:
        factory = _REGISTRY[name]
    except (KeyError, TypeError):
        raise InvalidName("controller", str(name), _REGISTRY) from None
    if not isinstance(task, str) or task not in PATH_TASK_NAMES:
        raise InvalidName("path task", str(task), PATH_TASK_NAMES)
    n = _validate.positive_int("n", n)
    if not isinstance(limits, Limits):
        raise InvalidParameter("limits", f"a Limits, got {type(limits).__name__}")
    if limits.n != n:
        raise InvalidParameter("limits", f"limits for n={n} joints, got {limits.n}")
    common = {
        "n": n,
        "limits": limits,
        "dt": _validate.positive("dt", dt),
        "task": task,
        "gamma_o": _validate.positive("gamma_o", gamma_o),
        "gamma_g": _validate.positive("gamma_g", gamma_g),
        "K": _validate.positive("K", K),
        "eps": _validate.positive("eps", eps),
    }
    return factory(**common, **extra)
