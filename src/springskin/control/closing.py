r"""Springs that see motion: each sensor's closing speed grows its spring (an option).

The thesis's springs react to distance only, so an obstacle approaching fast is handled no
earlier than a still one. Each sensor here estimates its own closing speed from its own
readings, with a critically damped second-order observer of bandwidth :math:`\omega`
[rad/s] (an :math:`\alpha\beta` tracker in continuous form, integrated with the elapsed time
:math:`\Delta t` of each tick):

.. math::

    r &= d_k - \hat d_k, \qquad
    \hat v_k \leftarrow \hat v_k + \omega^2 r\, \Delta t, \qquad
    \hat d_k \leftarrow \hat d_k + (\hat v_k + 2 \omega r)\, \Delta t, \\
    c_k &= \max(-\hat v_k, 0) \quad \text{[m/s]}, \qquad
    \Delta_k = k_c\, c_k, \qquad r_k' = r_k + \Delta_k, \qquad f_k' = f_k + \Delta_k,

with :math:`k_c` ``closing_gain`` [s] (the spring reaches as far ahead as the obstacle
closes in :math:`k_c` seconds; 0 is the thesis's law). Both the rest length and the
combination threshold grow by the same :math:`\Delta_k`, so :math:`f_k' \le r_k'` still
holds. The observer differentiates through a low-pass filter, so measurement noise reaches
:math:`\hat v_k` attenuated (its noise gain falls with :math:`\omega`), and a sensor read at
a lower rate than the control loop (a held value) is smoothed rather than differentiated
tick by tick. A reading that is failed, disabled or ``inf`` (nothing seen), or that jumps by
more than :data:`JUMP` from the estimate (another obstacle became the nearest), restarts
that sensor's observer at the reading with :math:`\hat v_k = 0`: nothing grows from a
reading the observer has not tracked.

The estimate includes the robot's own motion: what matters for contact is the relative
speed (time to contact :math:`d_k / c_k`). But the spring it grows makes the robot flee, and
the flight lowers the relative speed: with :math:`\gamma_o k_c = 1` a robot fleeing straight
from an obstacle closing at :math:`v_o` settles at :math:`(v_o + \gamma_o (r_k - d_k)) / 2`,
half the obstacle's speed plus half the spring's push, and an obstacle faster than that
catches it (SkinBench's person crossings #5 and #8 of version 0.2). The robot's own
*retreat* is therefore added back: each sensor's own rate of approach
:math:`u_k = v_k^\top \dot p_{s_k}` (its velocity, from its positions tick to tick, along
the direction it sees; positive towards the obstacle) goes through the transfer function the
observer applies to :math:`\dot d_k` (:math:`\omega^2 / (s + \omega)^2`, two first-order
lags, so that :math:`\hat u_k` and :math:`\hat v_k` stay consistent while either changes),
and

.. math::

    c_k = \max(-\hat v_k - \min(\hat u_k, 0),\ 0):

the obstacle's own approach is kept while the robot backs away from it (fleeing does not
shrink the spring that makes it flee), and nothing changes while the robot moves towards
what it sees (:math:`\hat u_k \ge 0`, approaching a standing obstacle grows the spring as
before). A restarted observer restarts :math:`\hat u_k` at 0 too.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from springskin.control.types import TickInput

__all__ = ["JUMP", "ClosingSpeed"]

#: A reading this far [m] from the observer's estimate restarts it (a new nearest obstacle).
JUMP = 0.25


class ClosingSpeed:
    r"""Per-sensor closing-speed observers and the springs they grow.

    Args:
        gain: :math:`k_c` [s], > 0.
        bandwidth: :math:`\omega` [rad/s], > 0.
        dt: the tick length [s], used when the input's time does not advance.
        jit: run :func:`_closing_loop` compiled (the same numbers, one loop) instead of
            the numpy expressions of :meth:`update`.
    """

    def __init__(self, gain: float, bandwidth: float, dt: float, *, jit: bool = False) -> None:
        self.gain = gain
        self.bandwidth = bandwidth
        self.dt = dt
        self.jit = jit
        self.reset()

    def reset(self) -> None:
        """Forget every sensor's estimate."""
        self._d = np.empty(0)
        self._v = np.empty(0)
        self._u1 = np.empty(0)  # the own rate of approach after the first lag [m/s]
        self._u = np.empty(0)  # and after the second: u_hat
        self._p = np.empty((0, 3))  # the sensor points of the last tick [m]
        self._t = -np.inf

    @property
    def closing(self) -> np.ndarray:
        """(N,) the closing speeds :math:`c_k` [m/s] of the last tick (a copy)."""
        return np.maximum(-self._v - np.minimum(self._u, 0.0), 0.0)

    @np.errstate(invalid="ignore", over="ignore")
    def update(self, inp: TickInput) -> np.ndarray:
        r"""Advance the observers with this tick's readings.

        Returns:
            (N,) the growth :math:`\Delta_k = k_c c_k` [m].
        """
        d = inp.distance
        ok = inp.valid & inp.enabled & np.isfinite(d)
        dt = self._advance(inp)
        r = d - self._d
        track = self._tracked(inp)
        w = self.bandwidth
        v = np.where(track, self._v + (w * w * dt) * r, 0.0)
        self._d = np.where(track, self._d + (v + 2.0 * w * r) * dt, np.where(ok, d, np.nan))
        self._v = v
        self._own(inp, track, dt)
        return self.gain * self.closing

    @np.errstate(invalid="ignore")
    def _tracked(self, inp: TickInput) -> np.ndarray:
        """(N,) bool: the sensors whose observer tracks this reading (the others restart)."""
        d = inp.distance
        ok = inp.valid & inp.enabled & np.isfinite(d)
        return ok & (np.abs(d - self._d) <= JUMP)  # False where _d is NaN (no estimate yet)

    @np.errstate(invalid="ignore")
    def _own(self, inp: TickInput, track: np.ndarray, dt: float) -> None:
        r"""Advance :math:`\hat u_k`, the sensors' own rates of approach, with ``track``."""
        p = inp.sensor_pos
        u = np.einsum("ij,ij->i", inp.direction, p - self._p) / dt
        u = np.where(track & np.isfinite(u), u, 0.0)
        a = self.bandwidth * dt
        self._u1 = np.where(track, self._u1 + a * (u - self._u1), 0.0)
        self._u = np.where(track, self._u + a * (self._u1 - self._u), 0.0)
        self._p = np.array(p, float)

    def _advance(self, inp: TickInput) -> float:
        """Size the observers for this N and return the time since the last tick [s]."""
        N = inp.distance.shape[0]
        if self._d.shape[0] != N:
            self._d = np.full(N, np.nan)
            self._v = np.zeros(N)
            self._u1 = np.zeros(N)
            self._u = np.zeros(N)
            self._p = np.array(inp.sensor_pos, float)
        dt = float(inp.t) - self._t
        if not dt > 0.0 or not np.isfinite(dt):
            dt = self.dt
        self._t = float(inp.t)
        return dt

    def apply(self, inp: TickInput) -> TickInput:
        """This tick's input with each spring's rest length and threshold grown.

        The caller's arrays are not changed; the returned input shares all others.
        """
        if self.jit:
            dt = self._advance(inp)
            rest, thr = _compiled()(
                inp.distance,
                inp.valid,
                inp.enabled,
                inp.rest_length,
                inp.threshold,
                inp.sensor_pos,
                inp.direction,
                self._d,
                self._v,
                self._u1,
                self._u,
                self._p,
                dt,
                self.bandwidth,
                JUMP,
                self.gain,
            )
            return replace(inp, rest_length=rest, threshold=thr)
        grow = self.update(inp)
        return replace(inp, rest_length=inp.rest_length + grow, threshold=inp.threshold + grow)

    def __repr__(self) -> str:
        return f"ClosingSpeed(gain={self.gain!r}, bandwidth={self.bandwidth!r})"


_LOOP: Any = None


def _compiled() -> Any:
    """:func:`_closing_loop` compiled with numba (on first use)."""
    global _LOOP
    if _LOOP is None:
        from springskin._jit import njit

        _LOOP = njit(_closing_loop)
    return _LOOP


def _closing_loop(
    distance,
    valid,
    enabled,
    rest_length,
    threshold,
    sensor_pos,
    direction,
    est_d,
    est_v,
    own1,
    own,
    prev_p,
    dt,
    w,
    jump,
    gain,
):  # pragma: no cover - compiled; the tests compare it with the numpy expressions
    """:meth:`ClosingSpeed.update` and the grown springs as one loop (state updated in place).

    Returns:
        ``(rest_length', threshold')``: the grown springs.
    """
    N = distance.shape[0]
    rest = np.empty(N)
    thr = np.empty(N)
    ww = w * w * dt
    a = w * dt
    for k in range(N):
        d = distance[k]
        ok = valid[k] and enabled[k] and math.isfinite(d)
        r = d - est_d[k]
        if ok and abs(r) <= jump:  # False where est_d is NaN (no estimate yet)
            v = est_v[k] + ww * r
            est_d[k] = est_d[k] + (v + 2.0 * w * r) * dt
            u = 0.0
            for j in range(3):
                u += direction[k, j] * (sensor_pos[k, j] - prev_p[k, j])
            u = u / dt
            if not math.isfinite(u):
                u = 0.0
            own1[k] = own1[k] + a * (u - own1[k])
            own[k] = own[k] + a * (own1[k] - own[k])
        else:
            v = 0.0
            est_d[k] = d if ok else np.nan
            own1[k] = 0.0
            own[k] = 0.0
        est_v[k] = v
        for j in range(3):
            prev_p[k, j] = sensor_pos[k, j]
        g = gain * max(-v - min(own[k], 0.0), 0.0)
        rest[k] = rest_length[k] + g
        thr[k] = threshold[k] + g
    return rest, thr
