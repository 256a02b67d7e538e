r"""Task combination functions: how much of the avoidance behaviour to use.

A task combination function maps the *margin* :math:`m` to :math:`\lambda \in [0, 1]`, the
weight of the avoidance behaviour in :math:`\dot q = \lambda \dot q_o + (1 - \lambda)
\dot q_g`. With per-sensor thresholds :math:`f_k` the margin is the worst clearance past its
threshold over the enabled, non-failed sensors that see something:

.. math::

    m = \min_k (d_k - f_k) \qquad (m = +\infty \text{ when no sensor sees anything})

When all thresholds equal f this is :math:`m = d - f` with :math:`d = \min_k d_k`, and the
three functions below are the thesis's :math:`\lambda(d)`:

.. math::

    \lambda_{crisp}(d) &= 1 \text{ if } d < f \text{ else } 0 \\
    \lambda_{arctan}(d) &= \tfrac{1}{\pi} \arctan(-K (d - f)) + \tfrac12 \\
    \lambda_{linear}(d) &= \begin{cases} 1 & d < f - \epsilon \\
        -\frac{d - f - \epsilon}{2 \epsilon} & f - \epsilon \le d \le f + \epsilon \\
        0 & d > f + \epsilon \end{cases}

All three give :math:`\lambda = 0` at :math:`m = +\infty`; arctan and linear give 1/2 at
:math:`m = 0`.

Each formula is written once, as a plain function of floats (:func:`crisp`, :func:`arctan`,
:func:`linear`, and :func:`combination_value`, which picks one by its code): the classes call
them, and the compiled NSB step compiles these very functions
(:func:`springskin._jit.njit_reference`). A built-in class names its formula explicitly with
:attr:`~CrispCombination.code` (:data:`CRISP`, :data:`ARCTAN`, :data:`LINEAR`) and
:attr:`~CrispCombination.param` (K or :math:`\epsilon`); a user's own combination function has
neither, and the NSB controller then runs the numpy step.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from springskin.control import validate as _validate

__all__ = [
    "ARCTAN",
    "ArctanCombination",
    "CRISP",
    "CrispCombination",
    "LINEAR",
    "LinearCombination",
    "TaskCombination",
    "arctan",
    "combination_margin",
    "combination_value",
    "crisp",
    "linear",
]

_INV_PI = 1.0 / math.pi

#: The formula codes of :func:`combination_value` (and of the compiled NSB step).
CRISP = 0
ARCTAN = 1
LINEAR = 2


def crisp(margin: float) -> float:
    r""":math:`\lambda_{crisp}`: 1 if :math:`m < 0` else 0; NaN gives 1 (avoidance)."""
    return 0.0 if margin >= 0.0 else 1.0


def arctan(K: float, margin: float) -> float:
    r""":math:`\lambda_{arctan} = \frac{1}{\pi} \arctan(-K m) + \frac12`; NaN gives 1.

    Args:
        K: steepness [1/m].
        margin: m [m].
    """
    if margin != margin:  # NaN: err on the side of avoidance
        return 1.0
    return _INV_PI * math.atan(-K * margin) + 0.5


def linear(eps: float, margin: float) -> float:
    r""":math:`\lambda_{linear}`: 1 below :math:`-\epsilon`, 0 above :math:`\epsilon`, a ramp.

    Args:
        eps: the ramp's half-width :math:`\epsilon` [m].
        margin: m [m]; NaN gives 1.
    """
    if margin < -eps or margin != margin:
        return 1.0
    if margin > eps:
        return 0.0
    return (eps - margin) / (2.0 * eps)


def combination_value(code: int, param: float, margin: float) -> float:
    """The built-in function of formula ``code`` at ``margin``.

    Args:
        code: :data:`CRISP`, :data:`ARCTAN` (``param`` = K) or :data:`LINEAR` (``param`` = eps).
        param: the function's parameter (ignored by crisp).
        margin: m [m].
    """
    if code == CRISP:
        return crisp(margin)
    if code == ARCTAN:
        return arctan(param, margin)
    return linear(param, margin)


def combination_margin(d_eff: np.ndarray, threshold: np.ndarray) -> float:
    r"""The margin :math:`m = \min_k (d_k - f_k)` over the sensors that see something.

    Args:
        d_eff: (N,) effective distances [m], inf for sensors that are disabled, failed or see
            nothing.
        threshold: (N,) thresholds :math:`f_k` [m]; a NaN threshold leaves its sensor out.

    Returns:
        m [m]; ``inf`` when no sensor counts.
    """
    return float(np.fmin.reduce(d_eff - threshold, initial=math.inf))


class TaskCombination(Protocol):
    r"""A task combination function :math:`\lambda(m)`.

    Attributes:
        name: short name used in controller names (``nsb-<name>``).
    """

    name: str

    def __call__(self, margin: float) -> float:
        r"""Return :math:`\lambda \in [0, 1]` for the margin ``margin`` [m]."""
        ...


class CrispCombination:
    r"""The crisp supervisor: :math:`\lambda = 1` if :math:`m < 0` else 0 (it chatters).

    Attributes:
        code: :data:`CRISP`, the formula's code.
        param: 0.0 (crisp has no parameter).
    """

    __slots__ = ()
    name = "crisp"
    code = CRISP
    param = 0.0

    def __call__(self, margin: float) -> float:
        """See :class:`TaskCombination`."""
        return crisp(margin)

    def __repr__(self) -> str:
        return "CrispCombination()"


class ArctanCombination:
    r""":math:`\lambda = \frac{1}{\pi} \arctan(-K m) + \frac12`.

    Args:
        K: steepness [1/m], > 0; the slope at :math:`m = 0` is :math:`-K/\pi`.

    Attributes:
        code: :data:`ARCTAN`, the formula's code.
    """

    __slots__ = ("K",)
    name = "arctan"
    code = ARCTAN

    def __init__(self, K: float = 50.0) -> None:
        self.K = _validate.positive("K", K)

    @property
    def param(self) -> float:
        """The formula's parameter, K [1/m]."""
        return self.K

    def __call__(self, margin: float) -> float:
        """See :class:`TaskCombination`."""
        return arctan(self.K, margin)

    def __repr__(self) -> str:
        return f"ArctanCombination(K={self.K!r})"


class LinearCombination:
    r""":math:`\lambda` ramps linearly from 1 at :math:`m = -\epsilon` to 0 at :math:`m = \epsilon`.

    Args:
        eps: half-width of the ramp :math:`\epsilon` [m], > 0.

    Attributes:
        code: :data:`LINEAR`, the formula's code.
    """

    __slots__ = ("eps",)
    name = "linear"
    code = LINEAR

    def __init__(self, eps: float = 0.08) -> None:
        self.eps = _validate.positive("eps", eps)

    @property
    def param(self) -> float:
        """The formula's parameter, the half-width eps [m]."""
        return self.eps

    def __call__(self, margin: float) -> float:
        """See :class:`TaskCombination`."""
        return linear(self.eps, margin)

    def __repr__(self) -> str:
        return f"LinearCombination(eps={self.eps!r})"
