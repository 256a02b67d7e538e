r"""A controller's parameters, typed and grouped as the thesis groups them.

- :class:`Springs`: the springs around the sensors, rest length :math:`r_k` and supervisor
  threshold :math:`f` [m] (and the sensor range :math:`f_s`), bound with the skin, so that
  :math:`f \le r_k \le f_s` is checked once, for every sensor;
- :class:`Combination`: the task combination function :math:`\lambda`, its kind (``arctan``,
  ``linear``, ``crisp``) and its one parameter, the steepness K [1/m] or the ramp
  half-width :math:`\epsilon` [m];
- :class:`Gains`: the behaviours' gains :math:`\gamma_o` (avoidance) and :math:`\gamma_g` (path)
  [1/s];
- :class:`ControllerParams`: the three together with the controller-specific extras (the path
  task's damped least squares, the APF's :math:`\eta` and :math:`\rho_0`, the QP's gains),
  which the controller's factory validates and which are shown in ``repr``.

Every value is checked at construction; an error names the parameter and what was expected.
:meth:`ControllerParams.from_flat` reads the flat ``[robot.params]`` table of a scenario.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from springskin.control import validate as _validate
from springskin.errors import InvalidParameter

__all__ = ["COMBINATION_KINDS", "Combination", "ControllerParams", "Gains", "Springs"]

#: The task combination functions of the thesis (and the crisp baseline).
COMBINATION_KINDS = ("arctan", "linear", "crisp")


@dataclass(frozen=True)
class Springs:
    r"""Spring parameters applied to every sensor of the skin (None keeps the skin's own).

    Attributes:
        rest_length: :math:`r_k` [m], > 0.
        threshold: the supervisor threshold :math:`f` [m], >= 0 (where :math:`\lambda = 1/2`).
        range: the sensor range :math:`f_s` [m], > 0.
    """

    rest_length: float | None = None
    threshold: float | None = None
    range: float | None = None

    def __post_init__(self) -> None:
        for key, check in (
            ("rest_length", _validate.positive),
            ("threshold", _validate.nonnegative),
            ("range", _validate.positive),
        ):
            value = getattr(self, key)
            if value is not None:
                object.__setattr__(self, key, check(f"springs.{key}", value))
        r, f, fs = self.rest_length, self.threshold, self.range
        if r is not None and f is not None and f > r:
            raise InvalidParameter("springs.threshold", f"f <= r_k, got f = {f} > r_k = {r}")
        if r is not None and fs is not None and r > fs:
            raise InvalidParameter("springs.rest_length", f"r_k <= f_s, got {r} > {fs}")

    def overrides(self) -> dict[str, float]:
        """The fields that are set, for :meth:`springskin.robot.skin.Skin.with_params`."""
        keys = ("rest_length", "threshold", "range")
        return {k: getattr(self, k) for k in keys if getattr(self, k) is not None}


@dataclass(frozen=True)
class Combination:
    r"""The task combination function :math:`\lambda(d)`.

    Attributes:
        kind: ``arctan`` (:math:`\frac{1}{\pi}\arctan(-K(d - f)) + \frac12`), ``linear`` (a ramp
            of half-width :math:`\epsilon` around f) or ``crisp`` (1 below f, else 0).
        K: arctan steepness [1/m], > 0 (read by ``arctan`` only).
        eps: linear ramp half-width :math:`\epsilon` [m], > 0 (read by ``linear`` only).
    """

    kind: str = "linear"
    K: float = 50.0
    eps: float = 0.08

    def __post_init__(self) -> None:
        if self.kind not in COMBINATION_KINDS:
            raise InvalidParameter(
                "combination.kind", f"one of {', '.join(COMBINATION_KINDS)}, got {self.kind!r}"
            )
        object.__setattr__(self, "K", _validate.positive("combination.K", self.K))
        object.__setattr__(self, "eps", _validate.positive("combination.eps", self.eps))

    def __repr__(self) -> str:
        param = {"arctan": f", K={self.K:g}", "linear": f", eps={self.eps:g}"}.get(self.kind, "")
        return f"Combination({self.kind!r}{param})"


@dataclass(frozen=True)
class Gains:
    r"""The behaviours' gains.

    Attributes:
        gamma_o: avoidance gain :math:`\gamma_o` [1/s], > 0; None for a controller without an
            avoidance behaviour of that form (``qp-damper`` shows its gains this way).
        gamma_g: path (CLIK) gain :math:`\gamma_g` [1/s], > 0.
    """

    gamma_o: float | None = 1.0
    gamma_g: float = 2.0

    def __post_init__(self) -> None:
        for key in ("gamma_o", "gamma_g"):
            value = getattr(self, key)
            if value is None and key == "gamma_o":
                continue
            object.__setattr__(self, key, _validate.positive(f"gains.{key}", value))

    def __repr__(self) -> str:
        if self.gamma_o is None:
            return f"Gains(gamma_g={self.gamma_g:g})"
        return f"Gains(gamma_o={self.gamma_o:g}, gamma_g={self.gamma_g:g})"


def _combination_of(name: str) -> str | None:
    """The combination kind a registry name implies (``nsb-arctan`` -> ``arctan``)."""
    head, _, kind = name.partition("-")
    return kind if head == "nsb" and kind in COMBINATION_KINDS else None


@dataclass(frozen=True)
class ControllerParams:
    """Everything that parameterizes a controller, grouped.

    Attributes:
        gains: the gains γ_o and γ_g; None for a controller without them (``apf``).
        combination: the kind of λ and its parameter (K or ε); None for a controller without
            a task combination function (``apf``, ``qp-damper``) or with a user's own one.
        extra: controller-specific parameters by name (``dls_damping``, ``dls_threshold``;
            ``eta``, ``rho_0``, ``k_p``, ... for ``apf``; see :mod:`springskin.control.registry`
            and :mod:`springskin.peers`), validated by the controller's factory.
    """

    gains: Gains | None = field(default_factory=Gains)
    combination: Combination | None = field(default_factory=Combination)
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.gains is not None and not isinstance(self.gains, Gains):
            raise InvalidParameter("gains", f"a Gains, got {type(self.gains).__name__}")
        if self.combination is not None and not isinstance(self.combination, Combination):
            raise InvalidParameter(
                "combination", f"a Combination, got {type(self.combination).__name__}"
            )
        if not isinstance(self.extra, Mapping):
            raise InvalidParameter("extra", f"a mapping, got {type(self.extra).__name__}")
        for key, value in self.extra.items():
            if key in _FLAT_KEYS:
                raise InvalidParameter(f"extra.{key}", f"{key} in gains or combination")
            if isinstance(value, float) and not math.isfinite(value):
                raise InvalidParameter(f"extra.{key}", f"a finite number, got {value}")
        object.__setattr__(self, "extra", MappingProxyType(dict(self.extra)))

    @classmethod
    def from_flat(cls, name: str, flat: Mapping[str, Any]) -> ControllerParams:
        """Read a flat table (a scenario's ``[robot.params]``) for the controller ``name``.

        ``gamma_o`` and ``gamma_g`` go to :class:`Gains`; ``K`` and ``eps`` to
        :class:`Combination`, whose kind the name gives (``nsb-arctan``: arctan; other
        controllers keep the default); every other key to ``extra``.

        Raises:
            InvalidParameter: a value is out of range (the message names it).
        """
        flat = dict(flat)
        gains = Gains(**{k: flat.pop(k) for k in ("gamma_o", "gamma_g") if k in flat})
        kind = _combination_of(name) or "linear"
        comb = Combination(kind, **{k: flat.pop(k) for k in ("K", "eps") if k in flat})
        return cls(gains, comb, flat)

    def for_controller(self, name: str) -> ControllerParams:
        """These parameters with the combination kind that controller ``name`` implies.

        Raises:
            InvalidParameter: the combination's kind contradicts the name.
        """
        kind = _combination_of(name)
        if kind is None or (self.combination is not None and kind == self.combination.kind):
            return self
        if self.combination is not None and self.combination != Combination():
            raise InvalidParameter(
                "combination.kind",
                f"{kind!r} for controller {name!r}, got {self.combination.kind!r}",
            )
        return ControllerParams(self.gains, Combination(kind), self.extra)

    def __repr__(self) -> str:
        extra = ", ".join(f"{k}={v!r}" for k, v in self.extra.items())
        return f"ControllerParams({self.gains!r}, {self.combination!r}" + (
            f", extra={{{extra}}})" if extra else ")"
        )


_FLAT_KEYS = ("gamma_o", "gamma_g", "K", "eps")
