r"""The latency-aware margin: springs that grow with the closing speed times the reading's age.

A time-of-flight reading is old when the controller uses it: its scene was sampled ``age``
seconds ago (at least the sensor's latency, up to a frame period more). While it was in
flight the sensor kept closing in on the obstacle, so the true distance is smaller than the
reading by up to the closing speed times the age. The margin adds exactly that to the
supervisor threshold and to the spring's rest length of each sensor:

.. math::

    m_k = \min\bigl(m_{\max},\ (\max(0,\ v_k^\top J_{s_k} \dot q) + u_o)\, a_k\bigr),
    \qquad f_k' = f_k + m_k, \qquad r_k' = r_k + m_k,

where :math:`v_k` is the reading's direction (towards the obstacle), :math:`J_{s_k}\dot q` the
sensor's own velocity under the last command :math:`\dot q` (known to the controller),
:math:`u_o` an assumed bound on the obstacles' speed towards the robot (``obstacle_speed``,
0 for static scenes) and :math:`a_k` the reading's age. Sensors moving away, ideal sensors
(age 0) and failed readings get no margin, so with the ideal model every result is unchanged.
:math:`m_{\max}` bounds the margin (a reading hours old must not inflate a spring without
end); the rest length may then exceed the sensor's range, which only means the spring is
compressed as soon as anything is seen.

Off by default; ``[sensor_model] latency_margin = true`` (or ``--latency-margin``) turns it
on. The margin, with the rule of which readings get one, is written once, element by element,
as :func:`~springskin.control.growth.sensor_margin`: :func:`latency_margin` (the numpy
reference) calls it on the arrays of all sensors, and :mod:`._latency_kernel` compiles it
(:func:`springskin._jit.njit_reference`) into the loop that :class:`LatencyMargin` uses when
``jit`` is on.
"""

from __future__ import annotations

import numpy as np

from springskin._jit import jit_enabled
from springskin.control import validate as _validate
from springskin.control.growth import sensor_margin

__all__ = ["LatencyMargin", "latency_margin"]


def latency_margin(
    direction: np.ndarray,
    sensor_jac: np.ndarray,
    qdot: np.ndarray,
    age: np.ndarray,
    valid: np.ndarray,
    margin_max: float,
    obstacle_speed: float,
) -> np.ndarray:
    r"""The margin :math:`m_k` of every sensor [m] (the numpy reference).

    The closing speeds :math:`v_k^\top J_{s_k} \dot q` as array products, then
    :func:`~springskin.control.growth.sensor_margin` on the arrays of all sensors.

    Args:
        direction: (N, 3) unit directions towards the obstacles (zeros where none).
        sensor_jac: (N, 3, n) sensor Jacobians.
        qdot: (n,) the last joint velocity command.
        age: (N,) reading ages [s] (inf: no reading yet).
        valid: (N,) False for failed readings.
        margin_max: the bound :math:`m_{\max}` [m].
        obstacle_speed: :math:`u_o` [m/s].

    Returns:
        (N,) margins in [0, margin_max].
    """
    # the margins of the readings not seen are computed too (from inf ages), then dropped
    with np.errstate(invalid="ignore", over="ignore"):
        closing = np.einsum("ij,ij->i", direction, sensor_jac @ qdot)  # (N,) v_k^T J_s qdot
        m = sensor_margin(
            np.asarray(valid, bool),
            np.asarray(age, float),
            np.abs(direction).sum(axis=1),
            closing,
            margin_max,
            obstacle_speed,
        )
    return np.asarray(m, dtype=float)


class LatencyMargin:
    r"""Inflate thresholds and rest lengths by the latency-aware margin.

    Args:
        margin_max: the bound :math:`m_{\max}` [m], >= 0.
        obstacle_speed: assumed obstacle speed towards the robot :math:`u_o` [m/s], >= 0.
        jit: use the compiled loop; None: when :func:`springskin._jit.jit_enabled`.

    Raises:
        InvalidParameter: a negative or non-finite parameter.
    """

    def __init__(
        self, margin_max: float = 0.3, obstacle_speed: float = 0.0, *, jit: bool | None = None
    ) -> None:
        self.margin_max = _validate.nonnegative("margin_max", margin_max)
        self.obstacle_speed = _validate.nonnegative("obstacle_speed", obstacle_speed)
        self.jit = jit_enabled() if jit is None else bool(jit)
        if self.jit:  # the backend, chosen once
            from springskin.control import _latency_kernel

            # a plain tuple: the dispatcher types it without Python (LatencyConstants' fields)
            self._consts = tuple(
                _latency_kernel.LatencyConstants(float(self.margin_max), float(self.obstacle_speed))
            )
            self._kernel = _latency_kernel.inflate
            self._apply = self._apply_kernel
        else:
            self._apply = self._apply_numpy

    def __repr__(self) -> str:
        return (
            f"LatencyMargin(margin_max={self.margin_max}, "
            f"obstacle_speed={self.obstacle_speed}, jit={self.jit})"
        )

    def apply(
        self,
        threshold: np.ndarray,
        rest_length: np.ndarray,
        direction: np.ndarray,
        sensor_jac: np.ndarray,
        qdot: np.ndarray,
        age: np.ndarray,
        valid: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The inflated thresholds :math:`f_k'` and rest lengths :math:`r_k'` (fresh arrays).

        Args:
            threshold: (N,) :math:`f_k` [m].
            rest_length: (N,) :math:`r_k` [m].
            direction: (N, 3) reading directions.
            sensor_jac: (N, 3, n) sensor Jacobians.
            qdot: (n,) the last joint velocity command.
            age: (N,) reading ages [s].
            valid: (N,) False for failed readings.
        """
        return self._apply(threshold, rest_length, direction, sensor_jac, qdot, age, valid)

    def _apply_kernel(
        self,
        threshold: np.ndarray,
        rest_length: np.ndarray,
        direction: np.ndarray,
        sensor_jac: np.ndarray,
        qdot: np.ndarray,
        age: np.ndarray,
        valid: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        out = np.empty((2, threshold.shape[0]))
        self._kernel(
            self._consts,
            np.ascontiguousarray(threshold, dtype=float),
            np.ascontiguousarray(rest_length, dtype=float),
            np.ascontiguousarray(direction, dtype=float),
            np.ascontiguousarray(sensor_jac, dtype=float),
            np.ascontiguousarray(qdot, dtype=float),
            np.ascontiguousarray(age, dtype=float),
            np.ascontiguousarray(valid, dtype=np.bool_),
            out,
        )
        return out[0], out[1]

    def _apply_numpy(
        self,
        threshold: np.ndarray,
        rest_length: np.ndarray,
        direction: np.ndarray,
        sensor_jac: np.ndarray,
        qdot: np.ndarray,
        age: np.ndarray,
        valid: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        m = latency_margin(
            direction, sensor_jac, qdot, age, valid, self.margin_max, self.obstacle_speed
        )
        return threshold + m, rest_length + m
