"""Controllers by name: the one table from a scenario's ``controller`` to a controller object.

A scenario file names its controller (``controller = "nsb-linear"``) and gives its parameters
flat (``[robot.params]``); :data:`CONTROLLERS` maps each name and its typed parameters to the
controller object (``nsb-linear`` with ``eps`` to ``NSB(combination=Linear(eps))`` of
:mod:`springskin.control.laws`, ``qp-damper`` to :class:`springskin.peers.QPDamper`), which
builds the controller. :func:`spec_for` gives a name's object, :func:`make_controller` builds
it. The table is read-only and nothing adds to it: a law of one's own is passed as an object
(``SkinController(..., controller=NSB(...))`` or a :class:`~springskin.control.laws.Law`), not
registered under a name. A maker receives the controller's typed parameters, grouped as the
thesis groups them (:class:`~springskin.control.params.ControllerParams`: gains, combination,
and the controller-specific ``extra``), never a flat union of everybody's keywords.

The names (:data:`CONTROLLER_NAMES`):

- ``nsb-arctan``, ``nsb-linear``, ``nsb-crisp``: :class:`~springskin.control.nsb.NSBController`
  with the arctan (``K``), linear (``eps``) or crisp task combination function.
- ``apf``: :class:`~springskin.control.apf.APFController`.
- ``qp-damper``: the peer of :mod:`springskin.peers` (a layer above this package, so its
  entry names its maker by module path, imported when the name is used: importing
  :mod:`springskin.control` imports no peer).

``extra`` keyword arguments: ``dls_damping`` and ``dls_threshold`` (the path task's
:class:`~springskin.control.dls.DampedLeastSquares`) for every built-in controller;
``joint_weights`` (per-joint costs, see :class:`~springskin.control.nsb.NSBController`);
``escape_gain``, ``closing_gain``, ``closing_bandwidth``, ``sidestep_gain``,
``sidestep_speed`` and ``sidestep_bandwidth`` for the NSB controllers (the deadlock escape,
the springs that see motion and the sidestep, off by default); for
``apf`` also ``k_p`` (default ``gamma_g``), ``eta``, ``rho_0``, ``damping``, ``rho_min`` and
``feedforward``. Parameters a controller does not use (``K`` for ``nsb-linear``, ``gamma_o``
for ``apf``, ...) are accepted and ignored; unknown ones are an error. ``jit`` is not a
parameter: it says how to run, not what the law is, and is an argument of
:func:`make_controller`, of ``build`` and of
:class:`~springskin.controller.SkinController` (``SPRINGSKIN_NO_JIT=1`` for a whole run).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

from springskin.control import validate as _validate
from springskin.control.laws import APF, NSB, ControllerSpec
from springskin.control.params import ControllerParams
from springskin.control.tasks import PATH_TASK_NAMES
from springskin.control.types import Controller, InvalidParameter, Limits
from springskin.errors import InvalidName, did_you_mean

__all__ = [
    "APF_PARAMETERS",
    "COMMON_KEYS",
    "CONTROLLERS",
    "CONTROLLER_NAMES",
    "NSB_PARAMETERS",
    "SpecMaker",
    "check_parameters",
    "controller_names",
    "make_controller",
    "spec_for",
]

_DLS_KEYS = ("dls_damping", "dls_threshold")
#: Options of springskin beyond the thesis (NSB controllers only; 0 or absent: off).
_NSB_OPTION_KEYS = (
    "escape_gain",
    "closing_gain",
    "closing_bandwidth",
    "sidestep_gain",
    "sidestep_speed",
    "sidestep_bandwidth",
)
_APF_KEYS = ("k_p", "eta", "rho_0", "damping", "rho_min", "feedforward", "joint_weights")
#: The controller-specific parameters the NSB controllers accept (besides COMMON_KEYS).
NSB_PARAMETERS: tuple[str, ...] = _DLS_KEYS + ("joint_weights",) + _NSB_OPTION_KEYS
#: The controller-specific parameters ``apf`` accepts (besides COMMON_KEYS).
APF_PARAMETERS: tuple[str, ...] = _APF_KEYS + _DLS_KEYS


#: The parameters every controller accepts (validated by :func:`make_controller`).
COMMON_KEYS = ("gamma_o", "gamma_g", "K", "eps")

#: Where ``jit`` goes instead of a controller's parameters (for the message that refuses it).
JIT_IS_A_RUN_OPTION = (
    "not a controller parameter: jit says how to run, not what the law is; pass "
    "SkinController(..., jit=...) or make_controller(..., jit=...), or set "
    "SPRINGSKIN_NO_JIT=1 for the numpy reference"
)


def check_parameters(name: str, extra: Mapping[str, Any], allowed: tuple[str, ...]) -> None:
    """Refuse unknown controller parameters, listing every parameter the controller accepts.

    Args:
        name: the controller's name, for the message.
        extra: the controller-specific keyword arguments given.
        allowed: the controller-specific keys it accepts (the common ones, ``gamma_o``,
            ``gamma_g``, ``K`` and ``eps``, are listed with them).

    Raises:
        InvalidParameter: a key is unknown; the message suggests the closest valid one
            (``jit``: where it goes now).
    """
    unknown = sorted(set(extra) - set(allowed))
    if "jit" in unknown:
        err = InvalidParameter("jit", "")
        err.expected = "no jit among a controller's parameters"
        err.args = (f"jit: {JIT_IS_A_RUN_OPTION}",)
        raise err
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


def _nsb(kind: str) -> SpecMaker:
    def maker(params: ControllerParams) -> NSB:
        check_parameters(f"nsb-{kind}", params.extra, NSB_PARAMETERS)
        return NSB.from_params(kind, params)

    return maker


def _apf(params: ControllerParams) -> APF:
    check_parameters("apf", params.extra, APF_PARAMETERS)
    return APF.from_params(params)


#: A name's maker: its parameters (a scenario's ``[robot.params]``, typed) to the object.
SpecMaker = Callable[[ControllerParams], ControllerSpec]

#: The one table of names: every ``controller`` a scenario file may write, to the maker of its
#: object. A maker is a function, or ``"module:attribute"`` for a controller of a layer above
#: :mod:`springskin.control` (the peers), imported the first time the name is used. Read-only:
#: nothing adds to it, nothing changes it.
CONTROLLERS: Mapping[str, SpecMaker | str] = MappingProxyType(
    {
        "nsb-arctan": _nsb("arctan"),
        "nsb-linear": _nsb("linear"),
        "nsb-crisp": _nsb("crisp"),
        "apf": _apf,
        "qp-damper": "springskin.peers:QPDamper.from_params",
    }
)

#: Every controller name, in the table's order.
CONTROLLER_NAMES: tuple[str, ...] = tuple(CONTROLLERS)


def controller_names() -> tuple[str, ...]:
    """Every controller name a scenario file may write (:data:`CONTROLLER_NAMES`)."""
    return CONTROLLER_NAMES


def _maker(name: str) -> SpecMaker:
    try:
        entry = CONTROLLERS[name]
    except (KeyError, TypeError):
        raise InvalidName("controller", str(name), CONTROLLER_NAMES) from None
    if not isinstance(entry, str):
        return entry
    module, _, attribute = entry.partition(":")
    found: Any = importlib.import_module(module)
    for part in attribute.split("."):
        found = getattr(found, part)
    return found


def spec_for(name: str, params: ControllerParams | None = None) -> ControllerSpec:
    """The controller object of a name and its parameters, as a scenario file gives them.

    Args:
        name: one of :data:`CONTROLLER_NAMES`.
        params: the typed parameters; defaults when None.

    Raises:
        InvalidName: an unknown name (the message lists every valid one).
        InvalidParameter: an unknown or invalid parameter (the message names it).
    """
    make = _maker(name)
    if params is None:
        params = ControllerParams.from_flat(name, {})
    elif not isinstance(params, ControllerParams):
        raise InvalidParameter("params", f"a ControllerParams, got {type(params).__name__}")
    return make(params.for_controller(name))


def make_controller(
    name: str,
    *,
    n: int,
    limits: Limits,
    dt: float,
    task: str = "position",
    params: ControllerParams | None = None,
    jit: bool | None = None,
    **flat: Any,
) -> Controller:
    r"""Build a controller by name.

    Args:
        name: one of :data:`CONTROLLER_NAMES`.
        n: number of joints.
        limits: joint limits for ``n`` joints.
        dt: tick length :math:`t_s` [s].
        task: path task, one of ``position``, ``pose``, ``planar``.
        params: the typed parameters (defaults when None).
        jit: the compiled kernels, or the numpy reference (None:
            :func:`springskin._jit.jit_enabled`); how to run, not a parameter of the law.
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
        PeerUnavailable: ``qp-damper`` without its solver installed.
    """
    make = _maker(name)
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
    spec = make(params.for_controller(name))
    return spec.build(n=n, limits=limits, dt=dt, task=task, jit=jit)
