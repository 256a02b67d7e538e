r"""Sensor readings: which ones count this tick, and mapping per-sensor vectors to joint space.

A reading of an enabled sensor k *fails* when the driver flags it (``valid[k]`` False), when
the distance is NaN or :math:`-\infty`, or when the distance is finite but the direction
:math:`v_k` is not. Failed and disabled sensors are replaced by "nothing seen": their
*effective distance* is :math:`+\infty`, so every later stage (springs, supervisor,
repulsion) ignores them without further masks. A distance of :math:`+\infty` (nothing within
range) is an ordinary reading, whatever its direction holds.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "ReadingClassifier",
    "classify_readings",
    "joint_sum",
    "nonfinite_rows",
    "usable_reading",
]

_Num = float | np.ndarray
_Flag = bool | np.ndarray

_ONES3 = np.ones(3)
_ONES3.setflags(write=False)
_INF = np.inf


def usable_reading(valid: _Flag, distance: _Num, direction_sum: _Num) -> _Flag:
    r"""The rule of the module docstring: does an enabled sensor's reading count?

    It fails when the driver flags it, when the distance is NaN or :math:`-\infty`, or when
    the distance is finite and the direction is not (its component sum is not finite). Written
    once with operators that work on bools and floats as on arrays: the numpy reference calls
    it on all N sensors at once, the compiled step compiles it for one.

    Args:
        valid: the driver's flag(s).
        distance: the distance(s) [m].
        direction_sum: :math:`v_{k,x} + v_{k,y} + v_{k,z}`, finite iff the direction is.
    """
    return valid & (distance > -_INF) & ((distance == _INF) | np.isfinite(direction_sum))


def classify_readings(
    distance: np.ndarray, direction: np.ndarray, valid: np.ndarray, enabled: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Split the readings into usable ones and failed ones.

    Args:
        distance: (N,) distances :math:`d_k` [m] (inf: nothing seen; NaN: failed).
        direction: (N, 3) unit vectors :math:`v_k`.
        valid: (N,) bool, the driver's own validity flags.
        enabled: (N,) bool; disabled sensors are ignored and never reported as failed.

    Returns:
        ``(d_eff, failed)``: a fresh (N,) array equal to ``distance`` for usable readings and
        ``inf`` elsewhere, and the (N,) bool mask of failed readings of enabled sensors.
    """
    # A finite distance needs a finite direction; the row sum is non-finite iff a component is.
    usable = usable_reading(valid, distance, np.dot(direction, _ONES3))
    usable &= enabled
    failed = enabled > usable
    return np.where(usable, distance, _INF), failed


class ReadingClassifier:
    r""":func:`classify_readings` plus the two clearances, with a fast path for clean ticks.

    Besides ``d_eff`` and ``failed`` it returns the smallest effective distance
    :math:`d_{min} = \min_k d_k` and the supervisor's margin
    :math:`m = \min_k (d_k - f_k)` (see :func:`~springskin.control.combination.combination_margin`),
    both over the usable readings and :math:`+\infty` when nothing is seen.

    A tick is *clean* when every sensor is enabled and valid, no distance is NaN or
    :math:`-\infty`, every direction is finite and no :math:`d_k - f_k` is NaN. Then
    ``d_eff`` is the input ``distance`` itself (not a copy: callers must not modify it) and
    nothing failed; otherwise the general :func:`classify_readings` runs.

    Args:
        n_sensors: N, the number of sensors this classifier is sized for (work buffers).
    """

    __slots__ = ("n_sensors", "_ones", "_work")

    def __init__(self, n_sensors: int) -> None:
        self.n_sensors = n_sensors
        self._ones = np.ones(3 * n_sensors)
        self._work = np.empty((2, n_sensors))

    def __call__(
        self,
        distance: np.ndarray,
        direction: np.ndarray,
        valid: np.ndarray,
        enabled: np.ndarray,
        threshold: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, float, float, bool]:
        """Classify one tick's readings.

        Args:
            distance: (N,) distances [m].
            direction: (N, 3) unit vectors.
            valid: (N,) bool driver flags.
            enabled: (N,) bool.
            threshold: (N,) supervisor thresholds :math:`f_k` [m].

        Returns:
            ``(d_eff, failed, d_min, margin, clean)``.
        """
        N = self.n_sensors
        if np.count_nonzero(enabled) + np.count_nonzero(valid) == 2 * N and math.isfinite(
            np.dot(direction.reshape(-1), self._ones)
        ):
            work = self._work
            work[0] = distance
            np.subtract(distance, threshold, out=work[1])
            d_min, margin = np.minimum.reduce(work, axis=1, initial=_INF).tolist()  # NaN stays
            if d_min > -_INF and margin == margin:
                return distance, np.zeros(N, dtype=bool), d_min, margin, True
        d_eff, failed = classify_readings(distance, direction, valid, enabled)
        d_min = float(np.minimum.reduce(d_eff, initial=_INF))
        margin = float(np.fmin.reduce(d_eff - threshold, initial=_INF))
        return d_eff, failed, d_min, margin, False

    def __repr__(self) -> str:
        return f"ReadingClassifier(n_sensors={self.n_sensors})"


def joint_sum(vecs: np.ndarray, jac_sel: np.ndarray) -> np.ndarray:
    r"""Map per-sensor Cartesian vectors to one joint-space vector.

    .. math::

        g = \sum_k c_k^T J_{s_k}

    Args:
        vecs: (k, 3) vectors :math:`c_k` (C-contiguous).
        jac_sel: (k, 3, n) the matching sensor Jacobians (C-contiguous).

    Returns:
        The (n,) vector :math:`g`.
    """
    return np.dot(vecs.reshape(-1), jac_sel.reshape(-1, jac_sel.shape[2]))


def nonfinite_rows(vecs: np.ndarray, jac_sel: np.ndarray) -> np.ndarray:
    """Which sensors make :func:`joint_sum` non-finite (the slow path, run only then).

    Args:
        vecs: (k, 3) vectors :math:`c_k`.
        jac_sel: (k, 3, n) sensor Jacobians.

    Returns:
        (k,) bool, True where :math:`c_k^T J_{s_k}` has a non-finite entry.
    """
    with np.errstate(invalid="ignore", over="ignore"):
        rows = np.einsum("ki,kij->kj", vecs, jac_sel)
    return ~(np.isfinite(rows).all(axis=1) & np.isfinite(vecs).all(axis=1))
