r"""The latency-aware margin as one compiled loop (see :mod:`springskin.control.latency`).

The margin of each sensor is :func:`springskin.control.growth.sensor_margin` itself,
compiled; the loop only adds the closing speed :math:`v_k^\top J_{s_k} \dot q` and the sums.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from springskin._jit import njit, njit_reference
from springskin.control import growth

__all__ = ["LatencyConstants", "inflate"]


class LatencyConstants(NamedTuple):
    r"""The constants of a :class:`~springskin.control.latency.LatencyMargin`.

    :func:`inflate` takes them as a plain tuple (``tuple(constants)``), which numba's
    dispatcher types in C, and names the fields again inside.

    Attributes:
        margin_max: the bound :math:`m_{\max}` [m].
        obstacle_speed: the assumed obstacle speed towards the robot :math:`u_o` [m/s].
    """

    margin_max: float
    obstacle_speed: float


_pick = njit_reference(growth.pick)
_margin_seen = njit_reference(growth.margin_seen)
_sensor_margin = njit_reference(growth.sensor_margin, margin_seen=_margin_seen, select=_pick)


@njit
def inflate(
    consts: tuple[float, float],
    threshold: np.ndarray,
    rest_length: np.ndarray,
    direction: np.ndarray,
    sensor_jac: np.ndarray,
    qdot: np.ndarray,
    age: np.ndarray,
    valid: np.ndarray,
    out: np.ndarray,
) -> None:
    """:func:`~springskin.control.latency.latency_margin` added to f and r, into ``out``.

    Args:
        consts: ``tuple(LatencyConstants)`` of the :class:`LatencyMargin
            <springskin.control.latency.LatencyMargin>`.
        threshold: (N,) :math:`f_k` [m].
        rest_length: (N,) :math:`r_k` [m].
        direction: (N, 3) reading directions.
        sensor_jac: (N, 3, n) sensor Jacobians.
        qdot: (n,) the last joint velocity command.
        age: (N,) reading ages [s].
        valid: (N,) False for failed readings.
        out: (2, N) receives ``[f'; r']``.
    """
    c = LatencyConstants(*consts)
    margin_max = c.margin_max
    obstacle_speed = c.obstacle_speed
    n_joints = qdot.shape[0]
    for k in range(threshold.shape[0]):
        v0, v1, v2 = direction[k, 0], direction[k, 1], direction[k, 2]
        s = abs(v0) + abs(v1) + abs(v2)
        c = 0.0
        if _margin_seen(valid[k], age[k], s):  # the closing speed only where it is read
            for j in range(n_joints):
                c += (
                    v0 * sensor_jac[k, 0, j] + v1 * sensor_jac[k, 1, j] + v2 * sensor_jac[k, 2, j]
                ) * qdot[j]
        m = _sensor_margin(valid[k], age[k], s, c, margin_max, obstacle_speed)
        out[0, k] = threshold[k] + m
        out[1, k] = rest_length[k] + m
