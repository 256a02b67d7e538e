"""Controllers by name: the one table from a scenario's ``controller`` to a controller object.

A scenario file names its controller (``controller = "nsb-linear"``) and gives its parameters
flat (``[robot.params]``); :data:`BUILT_IN` maps each name and its typed parameters to the
object of :mod:`springskin.control.laws` (``nsb-linear`` with ``eps`` to
``NSB(combination=Linear(eps))``), which builds the controller. :func:`make_controller` builds
any name; :func:`register` adds a name of one's own (a factory). A factory receives the
controller's typed parameters, grouped as the thesis groups them
(:class:`~springskin.control.params.ControllerParams`: gains, combination, and the
controller-specific ``extra``), never a flat union of everybody's keywords.

Built in (:data:`CONTROLLER_NAMES`):

- ``nsb-arctan``, ``nsb-linear``, ``nsb-crisp``: :class:`~springskin.control.nsb.NSBController`
  with the arctan (``K``), linear (``eps``) or crisp task combination function.
- ``apf``: :class:`~springskin.control.apf.APFController`.

``extra`` keyword arguments: ``dls_damping`` and ``dls_threshold`` (the path task's
:class:`~springskin.control.dls.DampedLeastSquares`) for every built-in controller;
``joint_weights`` (per-joint costs, see :class:`~springskin.control.nsb.NSBController`);
``escape_gain``, ``closing_gain`` and ``closing_bandwidth`` for the NSB controllers (the
deadlock escape and the springs that see motion, off by default); for
``apf`` also ``k_p`` (default ``gamma_g``), ``eta``, ``rho_0``, ``damping``, ``rho_min`` and
``feedforward``; ``jit`` for all of them (the compiled step or springs, or the numpy
reference; unset: :func:`springskin._jit.jit_enabled`). Parameters a controller does not use
(``K`` for ``nsb-linear``, ``gamma_o`` for ``apf``, ...) are accepted and ignored; unknown ones
are an error.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from springskin.control import validate as _validate
from springskin.control.laws import APF, NSB, ControllerSpec
from springskin.control.params import ControllerParams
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
    "spec_for",
    "BUILT_IN",
]

#: A controller factory: called with keyword arguments ``n``, ``limits``, ``dt``, ``task`` and
#: ``params`` (a :class:`~springskin.control.params.ControllerParams`, already validated); it
#: validates ``params.extra`` itself.
ControllerFactory = Callable[..., Controller]

#: The built-in controllers (see :func:`controller_names` for all registered ones).
CONTROLLER_NAMES: tuple[str, ...] = ("nsb-arctan", "nsb-linear", "nsb-crisp", "apf")

_DLS_KEYS = ("dls_damping", "dls_threshold")
#: Options of springskin beyond the thesis (NSB controllers only; 0 or absent: off).
_NSB_OPTION_KEYS = ("escape_gain", "closing_gain", "closing_bandwidth")
_APF_KEYS = ("k_p", "eta", "rho_0", "damping", "rho_min", "feedforward", "joint_weights")
#: The controller-specific parameters the NSB controllers accept (besides COMMON_KEYS).
NSB_PARAMETERS: tuple[str, ...] = _DLS_KEYS + ("joint_weights", "jit") + _NSB_OPTION_KEYS
#: The controller-specific parameters ``apf`` accepts (besides COMMON_KEYS).
APF_PARAMETERS: tuple[str, ...] = _APF_KEYS + _DLS_KEYS + ("jit",)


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


def _nsb(kind: str) -> SpecMaker:
    def maker(params: ControllerParams) -> NSB:
        extra = dict(params.extra)
        extra.pop("jit", None)
        _check_extra(f"nsb-{kind}", extra, NSB_PARAMETERS)
        return NSB.from_params(kind, params)

    return maker


def _apf(params: ControllerParams) -> APF:
    extra = dict(params.extra)
    extra.pop("jit", None)
    _check_extra("apf", extra, APF_PARAMETERS)
    return APF.from_params(params)


#: A name's entry: its parameters (a scenario's ``[robot.params]``, typed) to the object.
SpecMaker = Callable[[ControllerParams], ControllerSpec]

#: The one table of names: a scenario's ``controller`` and its parameters to the controller
#: object (:mod:`springskin.control.laws`). The peer ``qp-damper`` (:mod:`springskin.peers`,
#: a layer above) is found by :func:`springskin.controller.controller_spec` without being
#: registered here.
BUILT_IN: dict[str, SpecMaker] = {
    "nsb-arctan": _nsb("arctan"),
    "nsb-linear": _nsb("linear"),
    "nsb-crisp": _nsb("crisp"),
    "apf": _apf,
}


def _spec_factory(maker: SpecMaker) -> ControllerFactory:
    def factory(
        *, n: int, limits: Limits, dt: float, task: str, params: ControllerParams
    ) -> Controller:
        return maker(params).build(n=n, limits=limits, dt=dt, task=task, jit=_jit_of(params))

    return factory


def _jit_of(params: ControllerParams) -> bool | None:
    """The ``jit`` a flat table carries (scenario files may set it), None when absent."""
    return params.extra.get("jit")


_REGISTRY: dict[str, ControllerFactory] = {
    name: _spec_factory(maker) for name, maker in BUILT_IN.items()
}


def spec_for(name: str, params: ControllerParams) -> ControllerSpec | None:
    """The object of a built-in name and its parameters; None for a name not built in.

    Raises:
        InvalidParameter: an unknown or invalid parameter (the message names it).
    """
    maker = BUILT_IN.get(name)
    return None if maker is None else maker(params.for_controller(name))


def controller_names() -> tuple[str, ...]:
    """All registered controller names: the built-in ones first, then in registration order."""
    return tuple(_REGISTRY)


def register(name: str, factory: ControllerFactory, *, replace: bool = False) -> None:
    """Register a controller factory under ``name``.

    Args:
        name: the controller name, e.g. ``qp-damper``.
        factory: called as ``factory(n=..., limits=..., dt=..., task=..., params=...)`` with
            ``params`` a validated :class:`~springskin.control.params.ControllerParams`; it
            must validate ``params.extra`` itself (raise a ``SpringskinError`` naming an
            unknown key) and return a :class:`~springskin.control.types.Controller`.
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
    params: ControllerParams | None = None,
    **flat: Any,
) -> Controller:
    r"""Build a controller by name.

    Args:
        name: one of :func:`controller_names`.
        n: number of joints.
        limits: joint limits for ``n`` joints.
        dt: tick length :math:`t_s` [s].
        task: path task, one of ``position``, ``pose``, ``planar``.
        params: the typed parameters (defaults when None).
        **flat: instead of ``params``, the flat table of a scenario's ``[robot.params]``:
            ``gamma_o``, ``gamma_g`` [1/s], ``K`` [1/m], ``eps`` [m] and the controller's
            extras (see the module docstring), read by
            :meth:`~springskin.control.params.ControllerParams.from_flat`.

    Returns:
        The controller.

    Raises:
        InvalidName: unknown controller or task name (the message lists the valid ones).
        SpringskinError: a parameter is unknown, ill-typed or out of range (the message
            names it), or both ``params`` and flat parameters are given.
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
    dt = _validate.positive("dt", dt)
    if params is None:
        params = ControllerParams.from_flat(name, flat)
    elif flat:
        raise InvalidParameter(
            "params", f"either params or flat parameters, got both (and {sorted(flat)})"
        )
    elif not isinstance(params, ControllerParams):
        raise InvalidParameter("params", f"a ControllerParams, got {type(params).__name__}")
    return factory(n=n, limits=limits, dt=dt, task=task, params=params.for_controller(name))
