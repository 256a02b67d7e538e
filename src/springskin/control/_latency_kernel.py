"""The latency-aware margin as one compiled loop (see :mod:`springskin.control.latency`)."""

from __future__ import annotations

import math

import numpy as np

from springskin._jit import njit

__all__ = ["inflate"]


@njit
def inflate(
    threshold: np.ndarray,
    rest_length: np.ndarray,
    direction: np.ndarray,
    sensor_jac: np.ndarray,
    qdot: np.ndarray,
    age: np.ndarray,
    valid: np.ndarray,
    margin_max: float,
    obstacle_speed: float,
    threshold_out: np.ndarray,
    rest_out: np.ndarray,
) -> None:
    """:func:`~springskin.control.latency.latency_margin` added to f and r, into the outputs."""
    n_joints = qdot.shape[0]
    for k in range(threshold.shape[0]):
        v0, v1, v2 = direction[k, 0], direction[k, 1], direction[k, 2]
        m = 0.0
        a = age[k]
        if valid[k] and math.isfinite(a) and abs(v0) + abs(v1) + abs(v2) > 0:
            c = 0.0
            for j in range(n_joints):
                c += (
                    v0 * sensor_jac[k, 0, j] + v1 * sensor_jac[k, 1, j] + v2 * sensor_jac[k, 2, j]
                ) * qdot[j]
            m = min((max(c, 0.0) + obstacle_speed) * a, margin_max)
        threshold_out[k] = threshold[k] + m
        rest_out[k] = rest_length[k] + m
