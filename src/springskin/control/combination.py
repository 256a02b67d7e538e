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
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from springskin.control import validate as _validate

__all__ = [
    "ArctanCombination",
    "CrispCombination",
    "LinearCombination",
    "TaskCombination",
    "combination_margin",
]

_INV_PI = 1.0 / math.pi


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
    r"""The crisp supervisor: :math:`\lambda = 1` if :math:`m < 0` else 0 (it chatters)."""

    __slots__ = ()
    name = "crisp"

    def __call__(self, margin: float) -> float:
        """See :class:`TaskCombination`."""
        return 0.0 if margin >= 0.0 else 1.0  # NaN gives 1: err on the side of avoidance

    def __repr__(self) -> str:
        return "CrispCombination()"


class ArctanCombination:
    r""":math:`\lambda = \frac{1}{\pi} \arctan(-K m) + \frac12`.

    Args:
        K: steepness [1/m], > 0; the slope at :math:`m = 0` is :math:`-K/\pi`.
    """

    __slots__ = ("K",)
    name = "arctan"

    def __init__(self, K: float = 50.0) -> None:
        self.K = _validate.positive("K", K)

    def __call__(self, margin: float) -> float:
        """See :class:`TaskCombination`."""
        if margin != margin:  # NaN: err on the side of avoidance
            return 1.0
        return _INV_PI * math.atan(-self.K * margin) + 0.5

    def __repr__(self) -> str:
        return f"ArctanCombination(K={self.K!r})"


class LinearCombination:
    r""":math:`\lambda` ramps linearly from 1 at :math:`m = -\epsilon` to 0 at :math:`m = \epsilon`.

    Args:
        eps: half-width of the ramp :math:`\epsilon` [m], > 0.
    """

    __slots__ = ("eps",)
    name = "linear"

    def __init__(self, eps: float = 0.08) -> None:
        self.eps = _validate.positive("eps", eps)

    def __call__(self, margin: float) -> float:
        """See :class:`TaskCombination`."""
        eps = self.eps
        if margin < -eps or margin != margin:
            return 1.0
        if margin > eps:
            return 0.0
        return (eps - margin) / (2.0 * eps)

    def __repr__(self) -> str:
        return f"LinearCombination(eps={self.eps!r})"
