r"""How far a spring grows, per sensor: the plain formulas of the two growing springs.

Two options grow each spring's rest length and threshold by a per-sensor amount: the
closing-speed observers (:mod:`springskin.control.closing`, where the math is) and the
latency-aware margin (:mod:`springskin.control.latency`). Their per-sensor formulas live here,
each written once, element by element and without branches: the numpy references
(:class:`~springskin.control.closing.ClosingSpeed`,
:func:`~springskin.control.latency.latency_margin`) call them once on the arrays of all
sensors, and the compiled loops (:func:`springskin.control._kernels.closing`,
:func:`springskin.control._latency_kernel.inflate`) compile these very functions
(:func:`springskin._jit.njit_reference`) and call them on each sensor's floats. A choice
between two values is :func:`select` (``np.where`` on arrays), which the kernels replace by
its scalar twin :func:`pick`; the other operations (``np.isfinite``, ``np.minimum``, ``&``)
mean the same on floats in a kernel and on arrays. Where a branch is not taken its value is
still computed on arrays and then dropped, so the references compute under
``np.errstate(invalid="ignore", over="ignore")``. This module imports nothing of springskin,
so that the kernels can depend on it without the modules that choose the kernels.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "approach_rate",
    "closing_speed",
    "margin_seen",
    "observer_step",
    "pick",
    "select",
    "sensor_margin",
]


def select(cond: Any, a: Any, b: Any) -> Any:
    """``a`` where ``cond`` holds, else ``b``, element by element (``np.where``)."""
    return np.where(cond, a, b)


def pick(cond: bool, a: float, b: float) -> float:
    """:func:`select` on floats: what the kernels compile in its place (no array)."""
    return a if cond else b


def approach_rate(
    v0: float, v1: float, v2: float, dp0: float, dp1: float, dp2: float, dt: float
) -> float:
    r"""A sensor's own rate of approach :math:`u_k = v_k^\top \Delta p_{s_k} / \Delta t` [m/s].

    Positive towards what it sees; on floats or on arrays of all sensors, written once for
    both backends.

    Args:
        v0: :math:`v_{k,x}`, the direction it sees (towards the obstacle).
        v1: :math:`v_{k,y}`.
        v2: :math:`v_{k,z}`.
        dp0: :math:`\Delta p_{s_k,x}`, its displacement since the last tick [m].
        dp1: :math:`\Delta p_{s_k,y}` [m].
        dp2: :math:`\Delta p_{s_k,z}` [m].
        dt: :math:`\Delta t` [s], > 0.
    """
    return (v0 * dp0 + v1 * dp1 + v2 * dp2) / dt


def observer_step(
    d_hat: float,
    v_hat: float,
    u1: float,
    u_hat: float,
    d: float,
    ok: bool,
    u: float,
    w: float,
    dt: float,
    jump: float,
) -> tuple[float, float, float, float]:
    r"""One tick of the observers (the module docstring's update), of one sensor or all.

    Written once: the numpy reference calls it on the arrays of all sensors, the compiled
    :func:`springskin.control._kernels.closing` compiles it
    (:func:`springskin._jit.njit_reference`) and calls it per sensor.

    Args:
        d_hat: :math:`\hat d_k` [m] (NaN: no estimate yet).
        v_hat: :math:`\hat v_k` [m/s].
        u1: the sensor's own rate of approach after the first lag [m/s].
        u_hat: :math:`\hat u_k`, after the second lag [m/s].
        d: this tick's reading :math:`d_k` [m].
        ok: the reading is valid and its sensor enabled (a non-finite ``d`` is not tracked
            either).
        u: the sensor's own rate of approach this tick (:func:`approach_rate`; a non-finite
            one counts as 0).
        w: the bandwidth :math:`\omega` [rad/s].
        dt: :math:`\Delta t` [s].
        jump: a reading farther than this from :math:`\hat d_k` restarts the observer [m].

    Returns:
        The new ``(d_hat, v_hat, u1, u_hat)``: restarted at ``(d, 0, 0, 0)`` (``d_hat`` NaN
        for an unusable reading) where the reading is not tracked.
    """
    ok = ok & np.isfinite(d)
    r = d - d_hat
    tracked = ok & (np.abs(r) <= jump)  # False where the estimate is NaN (none yet)
    v = v_hat + (w * w * dt) * r
    u = select(np.isfinite(u), u, 0.0)
    a = w * dt
    u1 = u1 + a * (u - u1)
    return (
        select(tracked, d_hat + (v + 2.0 * w * r) * dt, select(ok, d, math.nan)),
        select(tracked, v, 0.0),
        select(tracked, u1, 0.0),
        select(tracked, u_hat + a * (u1 - u_hat), 0.0),
    )


def closing_speed(v_hat: float, u_hat: float) -> float:
    r"""The closing speed :math:`c_k = \max(-\hat v_k - \min(\hat u_k, 0),\ 0)` [m/s]."""
    return np.maximum(-v_hat - np.minimum(u_hat, 0.0), 0.0)


def margin_seen(valid: bool, age: float, direction_abs_sum: float) -> bool:
    """Whether a reading gets a margin: valid, of finite age, with a direction (not zeros).

    Args:
        valid: False for a failed reading.
        age: its age [s] (inf: no reading yet).
        direction_abs_sum: :math:`|v_{k,x}| + |v_{k,y}| + |v_{k,z}|` (0: no direction).
    """
    return valid & np.isfinite(age) & (direction_abs_sum > 0.0)


def sensor_margin(
    valid: bool,
    age: float,
    direction_abs_sum: float,
    closing: float,
    margin_max: float,
    obstacle_speed: float,
) -> float:
    r"""One sensor's margin :math:`m_k = \min(m_{\max}, (\max(0, c_k) + u_o)\, a_k)` [m].

    Only a reading that is *seen* (:func:`margin_seen`) gets one; every other gets 0. On
    floats or on arrays of all sensors, written once for both backends.

    Args:
        valid: False for a failed reading.
        age: :math:`a_k` [s] (inf: no reading yet).
        direction_abs_sum: :math:`|v_{k,x}| + |v_{k,y}| + |v_{k,z}|` (0: no direction).
        closing: :math:`c_k = v_k^\top J_{s_k} \dot q` [m/s], the sensor's own speed towards
            what it sees (read only when the reading is seen).
        margin_max: :math:`m_{\max}` [m].
        obstacle_speed: :math:`u_o` [m/s].
    """
    m = np.minimum((np.maximum(closing, 0.0) + obstacle_speed) * age, margin_max)
    return select(margin_seen(valid, age, direction_abs_sum), m, 0.0)
