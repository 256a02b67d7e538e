"""Measures of a commanded joint-velocity signal.

Chattering is the rapid switching of the command, what the crisp supervisor produces and the
task combination function removes. It is measured as the total variation of the command per
second of motion.
"""

from __future__ import annotations

import numpy as np

from springskin.control import validate as _validate
from springskin.control.types import InvalidParameter

__all__ = ["chattering", "total_variation"]


def _as_series(name: str, signal: np.ndarray) -> np.ndarray:
    arr = np.asarray(signal, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise InvalidParameter(name, f"a (T,) or (T, n) array, got shape {arr.shape}")
    return arr


def total_variation(signal: np.ndarray) -> np.ndarray:
    r"""Total variation of each column of a sampled signal.

    .. math::

        TV_i = \sum_{t=1}^{T-1} |s_{t,i} - s_{t-1,i}|

    Args:
        signal: (T,) or (T, n) samples, time along axis 0.

    Returns:
        (n,) the total variation per column, in the signal's units (zeros when T < 2).
    """
    arr = _as_series("signal", signal)
    if arr.shape[0] < 2:
        return np.zeros(arr.shape[1])
    return np.abs(np.diff(arr, axis=0)).sum(axis=0)


def chattering(qdot: np.ndarray, dt: float) -> float:
    r"""Chattering of a joint-velocity command: its total variation per second of motion.

    .. math::

        C = \frac{1}{(T - 1)\, t_s} \sum_{i=1}^{n} \sum_{t=1}^{T-1}
            |\dot q_{t,i} - \dot q_{t-1,i}|

    Units: the velocity's units per second, summed over joints, i.e. [rad/s²] for revolute
    and [m/s²] for prismatic joints (a mixed robot adds both). It is the mean absolute
    acceleration of the command summed over joints, so it does not grow with the duration:
    a command that switches between :math:`\pm a` every tick scores
    :math:`2 a / t_s` per joint, a ramp from 0 to a over the run scores :math:`a / T_{run}`.

    Args:
        qdot: (T, n) commanded joint velocities sampled every ``dt`` (or (T,) for one joint).
        dt: the sampling time :math:`t_s` [s], > 0.

    Returns:
        C; 0.0 for fewer than two samples.

    Raises:
        InvalidParameter: ``qdot`` is not 1-D or 2-D, or ``dt`` is not > 0.
    """
    dt = _validate.positive("dt", dt)
    arr = _as_series("qdot", qdot)
    if arr.shape[0] < 2:
        return 0.0
    return float(total_variation(arr).sum() / ((arr.shape[0] - 1) * dt))
