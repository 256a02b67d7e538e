r"""Sidestep: step out of a fast obstacle's line instead of fleeing along it (an option).

The thesis's springs push the robot away from what each sensor sees, along :math:`-v_k`.
An obstacle walking straight at the robot faster than the robot can retreat (a person at
2.0 m/s against the youBot base's 0.8 m/s per axis) is then fled from along its own walk and
catches the robot (SkinBench's ``person-approach`` #1 and #3 at 2.0 m/s: 81-91 % of the base
motion along the walk). Stepping at right angles to the obstacle's line gets out of it; this
option turns each such spring's push towards the side of the line the robot is on.

**The obstacle's motion** (no map: only the points the sensors and the memory report). Each
sensor's obstacle point :math:`p_k = s_k + d_k v_k` (world, horizontal components) goes
through the critically damped observer of :mod:`springskin.control.closing`, of bandwidth
:math:`\omega` [rad/s], per axis:

.. math::

    r = p_k - \hat p_k, \qquad \hat u_k \leftarrow \hat u_k + \omega^2 r\, \Delta t, \qquad
    \hat p_k \leftarrow \hat p_k + (\hat u_k + 2 \omega r)\, \Delta t ,

so :math:`\hat u_k` is the point's velocity in the world, the robot's own motion not
included (a fleeing robot does not lower it). A reading that is failed, disabled or ``inf``,
or a point more than :data:`JUMP` from the estimate (another obstacle became the nearest),
restarts that sensor's observer at the point with :math:`\hat u_k = 0`.

**When.** The obstacle's own approach along the sensor's line of sight is
:math:`c_k = -\hat u_k^\top v_k` (horizontal components). A straight retreat at the robot's
speed :math:`v_r` (``sidestep_speed``, the base's speed limit) keeps an obstacle closing at
:math:`c_k \le v_r` off; one closing faster catches it after :math:`d_k / (c_k - v_r)`
whatever the springs do. The activation ramps from half that speed to the speed, continuous
in the state:

.. math::

    a_k = \min\left(\max\left(\frac{c_k - v_r/2}{v_r/2},\ 0\right),\ 1\right):

0 for a standing obstacle (:math:`\hat u_k = 0`) and for a walker slower than
:math:`v_r / 2`, 1 for one faster than the retreat.

**Where to.** With :math:`\hat e_k = \hat u_k / \lVert \hat u_k \rVert` the obstacle's
heading and :math:`g` the mean of the skin's sensor points (the robot's middle), the side of
the line the robot is on is :math:`n_k = (g - \hat p_k) - ((g - \hat p_k)^\top \hat e_k)\,
\hat e_k`; the unit side vector :math:`\hat n_k = s_k\, \hat z \times \hat e_k`,
:math:`s_k = \mathrm{sign}(n_k^\top (\hat z \times \hat e_k))`, the same for every sensor
that sees the obstacle. Within :data:`SIDE_BAND` of the line (head-on) the sensor keeps its
previous side (+1 after a reset: :math:`\hat z \times \hat e_k`, the obstacle's left, which
passes it on its left and the robot's right). The spring's direction becomes

.. math::

    v_k' = -\frac{-v_k + k_s a_k \hat n_k}{\lVert -v_k + k_s a_k \hat n_k \rVert},

with :math:`k_s` ``sidestep_gain`` (dimensionless; 0 is the thesis's law): the push
:math:`-v_k'` turns from the retreat towards the side, by :math:`\arctan k_s` at full
activation. Only the directions change, before the law's step (the compiled step reads them
as it reads every input): distances, springs and :math:`\sigma` are the thesis's, and
avoidance keeps its priority along the turned pushes.

**Limit.** The estimate needs the obstacle tracked for a few :math:`1/\omega`; an obstacle
that appears within that of contact is fled from as before. The sidestep knows no walls: the
side it steps to may be blocked by something the springs then push back from.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from springskin.control.types import TickInput

__all__ = ["JUMP", "SIDE_BAND", "SidestepTracker"]

#: A point this far [m] from its observer's estimate restarts the observer.
JUMP = 0.4
#: Nearer than this [m] to the obstacle's line a sensor keeps its previous side.
SIDE_BAND = 0.05


class SidestepTracker:
    r"""Per-sensor obstacle-point observers and the directions they turn.

    Args:
        gain: :math:`k_s` (dimensionless), > 0.
        speed: :math:`v_r` [m/s], the robot's straight retreat speed, > 0.
        bandwidth: :math:`\omega` [rad/s] of the observers, > 0.
        dt: the tick length [s], used when the input's time does not advance.
    """

    def __init__(self, gain: float, speed: float, bandwidth: float, dt: float) -> None:
        self.gain = float(gain)
        self.speed = float(speed)
        self.bandwidth = float(bandwidth)
        self.dt = float(dt)
        self.reset()

    def reset(self) -> None:
        """Forget every sensor's estimate and side."""
        self._p = np.empty((0, 2))  # the estimated obstacle points [m]
        self._u = np.empty((0, 2))  # their velocities [m/s]
        self._side = np.empty(0)
        self._t = -np.inf
        self.activation = np.empty(0)

    @property
    def velocity(self) -> np.ndarray:
        """(N, 2) each sensor's obstacle-point velocity estimate [m/s] (a copy; NaN: none)."""
        return self._u.copy()

    def apply(self, inp: TickInput) -> TickInput:
        """This tick's input with the directions turned (the caller's arrays unchanged)."""
        N = inp.distance.shape[0]
        if self._p.shape[0] != N:
            self._p = np.full((N, 2), np.nan)
            self._u = np.zeros((N, 2))
            self._side = np.ones(N)
        dt = float(inp.t) - self._t
        if not dt > 0.0 or not np.isfinite(dt):
            dt = self.dt
        self._t = float(inp.t)
        v = np.asarray(inp.direction, float)
        s = np.asarray(inp.sensor_pos, float)
        d = np.asarray(inp.distance, float)
        ok = inp.valid & inp.enabled & np.isfinite(d) & np.isfinite(v).all(axis=1)
        with np.errstate(invalid="ignore"):
            p = s[:, :2] + d[:, None] * v[:, :2]
            r = p - self._p
            restart = ~ok | ~(np.hypot(r[:, 0], r[:, 1]) <= JUMP)
        w = self.bandwidth
        r = np.where(restart[:, None], 0.0, r)
        self._u = np.where(restart[:, None], 0.0, self._u + w * w * r * dt)
        self._p = np.where(restart[:, None], np.where(ok[:, None], p, np.nan), self._p)
        self._p = self._p + np.where(restart[:, None], 0.0, (self._u + 2.0 * w * r) * dt)
        u = self._u
        c = -(u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1])
        c = np.where(ok, c, 0.0)
        half = 0.5 * self.speed
        a = np.clip((c - half) / half, 0.0, 1.0)
        self.activation = a
        on = a > 0.0
        if not on.any():
            return inp
        speed = np.hypot(u[:, 0], u[:, 1])
        e = u / np.where(speed > 0.0, speed, 1.0)[:, None]
        left = np.stack([-e[:, 1], e[:, 0]], axis=1)  # z x e
        g = s.mean(axis=0)[:2]  # the robot's middle
        off = g[None, :] - self._p
        lateral = (off * left).sum(axis=1)  # its offset from each sensor's line, to the left
        side = np.where(np.abs(lateral) >= SIDE_BAND, np.sign(lateral), self._side)
        self._side = np.where(on, side, self._side)
        push = -v.copy()
        k = self.gain * a[on] * self._side[on]
        push[on, 0] += k * left[on, 0]
        push[on, 1] += k * left[on, 1]
        push[on] /= np.linalg.norm(push[on], axis=1)[:, None]
        return replace(inp, direction=-push)

    def __repr__(self) -> str:
        return (
            f"SidestepTracker(gain={self.gain!r}, speed={self.speed!r}, "
            f"bandwidth={self.bandwidth!r})"
        )
