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

Each formula is written once, element by element, in :mod:`springskin.control.growth`: the
rate of approach (:func:`~springskin.control.growth.approach_rate`), the observer's tick
(:func:`~springskin.control.growth.observer_step`) and the closing speed
(:func:`~springskin.control.growth.closing_speed`). :meth:`ClosingSpeed.update`, the numpy
reference, calls them once on the arrays of all sensors; the compiled loop
:func:`springskin.control._kernels.closing` compiles these very functions
(:func:`springskin._jit.njit_reference`) and calls them per sensor.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from springskin.control.growth import approach_rate, closing_speed, observer_step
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
        jit: run :func:`springskin.control._kernels.closing` (the same functions compiled)
            instead of the Python loop of :meth:`update`; chosen once, here.
    """

    def __init__(self, gain: float, bandwidth: float, dt: float, *, jit: bool = False) -> None:
        self.gain = gain
        self.bandwidth = bandwidth
        self.dt = dt
        self.jit = bool(jit)
        self.reset()
        if self.jit:
            from springskin.control import _kernels

            # a plain tuple: the dispatcher types it without Python (ClosingConstants' fields)
            self._consts = tuple(_kernels.closing_constants(bandwidth, JUMP, gain))
            self._kernel = _kernels.closing
            self._apply = self._apply_kernel
        else:
            self._apply = self._apply_numpy

    def reset(self) -> None:
        """Forget every sensor's estimate."""
        # [d_hat; v_hat; u1; u_hat]: the observer, and the sensors' own rates of approach
        # after the first lag and after the second [m, m/s, m/s, m/s]
        self._state = np.empty((4, 0))
        self._p = np.empty((0, 3))  # the sensor points of the last tick [m]
        self._t = -np.inf

    @property
    def closing(self) -> np.ndarray:
        """(N,) the closing speeds :math:`c_k` [m/s] of the last tick (a copy)."""
        return closing_speed(self._state[1], self._state[3])

    def update(self, inp: TickInput) -> np.ndarray:
        r"""Advance the observers with this tick's readings (the numpy reference).

        :func:`approach_rate` and :func:`observer_step` once, on the arrays of all sensors.

        Returns:
            (N,) the growth :math:`\Delta_k = k_c c_k` [m].
        """
        dt = self._advance(inp)
        ok = np.asarray(inp.valid, bool) & np.asarray(inp.enabled, bool)
        d = np.asarray(inp.distance, float)
        p = np.array(inp.sensor_pos, float)
        v = np.asarray(inp.direction, float)
        d_hat, v_hat, u1, u_hat = self._state
        # both sides of each choice are computed (the untracked ones from NaN or inf)
        with np.errstate(invalid="ignore", over="ignore"):
            dp = p - self._p
            u = approach_rate(v[:, 0], v[:, 1], v[:, 2], dp[:, 0], dp[:, 1], dp[:, 2], dt)
            step = observer_step(d_hat, v_hat, u1, u_hat, d, ok, u, self.bandwidth, dt, JUMP)
        self._state = np.array(step, float).reshape(4, -1)
        self._p = p
        return self.gain * self.closing

    def _advance(self, inp: TickInput) -> float:
        """Size the observers for this N and return the time since the last tick [s]."""
        N = inp.distance.shape[0]
        if self._state.shape[1] != N:
            self._state = np.zeros((4, N))
            self._state[0] = np.nan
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
        return self._apply(inp)

    def _apply_numpy(self, inp: TickInput) -> TickInput:
        grow = self.update(inp)
        return replace(inp, rest_length=inp.rest_length + grow, threshold=inp.threshold + grow)

    def _apply_kernel(self, inp: TickInput) -> TickInput:
        dt = self._advance(inp)
        readings = (
            inp.distance,
            inp.valid,
            inp.enabled,
            inp.rest_length,
            inp.threshold,
            inp.sensor_pos,
            inp.direction,
        )
        rest, thr = self._kernel(self._consts, readings, self._state, self._p, dt)
        return replace(inp, rest_length=rest, threshold=thr)

    def __repr__(self) -> str:
        return f"ClosingSpeed(gain={self.gain!r}, bandwidth={self.bandwidth!r})"
