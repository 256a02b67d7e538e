r"""``springskin tune ROBOT --skin S``: springs and gain that can stop an approach from the range.

The rule, for one sensor facing an obstacle that approaches at :math:`v_o` [m/s] along its
normal. The spring is compressed by :math:`u = r_k - d_k`; at :math:`\lambda = 1` the NSB law
makes :math:`\dot\sigma = -\gamma_o \sigma` with :math:`\sigma = u^2/2`, so the sensor recedes
at :math:`\gamma_o u / 2` and, against the approach,

.. math::

    \dot d = \tfrac12 \gamma_o u - v_o, \qquad u^* = \frac{2 v_o}{\gamma_o}

is where it stops: the approach ends at the clearance :math:`d^* = r_k - 2 v_o / \gamma_o`.

1. *Seen in time.* A reading is :math:`\tau = 1/f_{rate} + t_{lat}` old at worst; the spring
   must not be compressed before the obstacle is seen at the range :math:`f_s`:
   :math:`r_k = f_s - v_o \tau`.
2. *Stopped short.* :math:`d^* \ge d_{min}` (the stated clearance) needs
   :math:`\gamma_o \ge \gamma_{lo} = 2 v_o / (r_k - d_{min})`.
3. *Within the speed limits.* At the deepest compression :math:`r_k - d_{min}` the command
   :math:`\tfrac12 \gamma_o (r_k - d_{min})` must not exceed what the sensor's point can do,
   :math:`v_k = \sum_j |n_k^T J_{s_k, j}|\, \dot q_{max, j}` (its normal speed with every joint
   at its limit, at the reference pose), or the safety envelope clips the law:
   :math:`\gamma_o \le 2 v_{max} / (r_k - d_{min})` with :math:`v_{max}` the median of
   :math:`v_k` over the sensors; sensors with :math:`v_k < v_o` cannot outrun the obstacle
   and are listed.
4. *Stable with the delay.* :math:`\dot u = -\tfrac12 \gamma_o u(t - \tau)` is stable for
   :math:`\tfrac12 \gamma_o \tau < \pi / 2`; with a factor 2 of margin,
   :math:`\gamma_o \le \pi / (2\tau)`.

:math:`\gamma_o = \min(2 \gamma_{lo}, \gamma_{hi})` (twice what the clearance needs, within the
upper bounds), infeasible when :math:`\gamma_{lo} > \gamma_{hi}`. The threshold sits half way
between where the approach stops and the rest length, :math:`f_k = (d^* + r_k)/2`, so that
:math:`\lambda` is past 1/2 before the spring has to hold the obstacle, and
:math:`f_k \le r_k \le f_s`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from rich.console import Console

from springskin.errors import InvalidParameter
from springskin.robot.coupled import kinematics_for
from springskin.robot.resolve import RobotFileWarning, resolve_robot
from springskin.robot.skin_source import resolve_skin

__all__ = ["Tuning", "tune", "tune_command"]


@dataclass(frozen=True)
class Tuning:
    """The springs and the gain :func:`tune` picked, and why.

    Attributes:
        gamma_o: the avoidance gain [1/s].
        rest_length: r_k [m].
        threshold: f_k [m].
        range: f_s [m].
        gamma_lo: the least gain that stops the approach at the clearance [1/s].
        gamma_hi: the largest the speed limits and the delay allow [1/s].
        v_max: the median sensor normal speed the joints can give [m/s].
        tau: the worst reading age [s].
        stop_at: the clearance d* where the approach stops with gamma_o [m].
        slow: sensors whose point cannot move away at the obstacle's speed.
        feasible: whether gamma_lo <= gamma_hi.
    """

    gamma_o: float
    rest_length: float
    threshold: float
    range: float
    gamma_lo: float
    gamma_hi: float
    v_max: float
    tau: float
    stop_at: float
    slow: tuple[str, ...]
    feasible: bool


def tune(
    robot: str,
    skin: str = "auto:24",
    *,
    obstacle_speed: float = 0.3,
    sensor_range: float = 0.5,
    rate_hz: float = 50.0,
    latency_s: float = 0.0,
    clearance: float = 0.05,
) -> Tuning:
    """Pick gamma_o, r_k and f_k by the rule of this module.

    Args:
        robot: a shipped name or an MJCF/URDF file.
        skin: the skin (its sensors' Jacobians give the achievable speeds).
        obstacle_speed: v_o, the approach speed to stop [m/s].
        sensor_range: f_s, the sensors' range [m].
        rate_hz: the sensors' frame rate [Hz].
        latency_s: their latency [s].
        clearance: d_min, the clearance the approach must stop at [m].

    Raises:
        InvalidParameter: a value that is not positive, or a range that leaves no room for the
            spring (f_s - v_o tau <= d_min).
    """
    for name, v in (
        ("obstacle_speed", obstacle_speed),
        ("sensor_range", sensor_range),
        ("rate_hz", rate_hz),
        ("clearance", clearance),
    ):
        if not (np.isfinite(v) and v > 0):
            raise InvalidParameter(name, f"a positive number, got {v!r}")
    if not (np.isfinite(latency_s) and latency_s >= 0):
        raise InvalidParameter("latency_s", f"a number >= 0, got {latency_s!r}")
    tau = 1.0 / rate_hz + latency_s
    r = sensor_range - obstacle_speed * tau
    if r <= clearance:
        raise InvalidParameter(
            "sensor_range",
            f"more than the clearance {clearance:g} m plus what the obstacle travels unseen "
            f"({obstacle_speed:g} m/s x {tau:g} s); got {sensor_range:g} m",
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RobotFileWarning)
        rm = resolve_robot(robot)
    sk = resolve_skin(skin, rm.model, rm.info.link_names)
    kin = kinematics_for(rm)
    q = np.clip(np.zeros(rm.n), rm.info.q_min, rm.info.q_max)
    sp = kin.sensor_points(q, sk)
    v = np.abs(np.einsum("ki,kij->kj", sp.normal, sp.jac)) @ np.asarray(rm.qdot_max, float)
    v_max = float(np.median(v))
    slow = tuple(nm for nm, vk in zip(sk.names, v, strict=True) if vk < obstacle_speed)
    span = r - clearance
    gamma_lo = 2.0 * obstacle_speed / span
    gamma_hi = min(2.0 * v_max / span, math.pi / (2.0 * tau))
    gamma = min(2.0 * gamma_lo, gamma_hi)
    stop_at = r - 2.0 * obstacle_speed / gamma
    return Tuning(
        gamma_o=gamma,
        rest_length=r,
        threshold=0.5 * (max(stop_at, clearance) + r),
        range=sensor_range,
        gamma_lo=gamma_lo,
        gamma_hi=gamma_hi,
        v_max=v_max,
        tau=tau,
        stop_at=stop_at,
        slow=slow,
        feasible=gamma_lo <= gamma_hi,
    )


def tune_command(console: Console, robot: str, skin: str, **kw: float) -> Tuning:
    """Print :func:`tune`'s choice, its rule's numbers and the scenario lines to paste."""
    t = tune(robot, skin, **kw)
    v_o, d_min = kw.get("obstacle_speed", 0.3), kw.get("clearance", 0.05)
    lines = [
        f"seen in time:    r_k = f_s - v_o tau = {t.range:g} - {v_o:g} x {t.tau:.3g}"
        f" = {t.rest_length:.3f} m",
        f"stopped short:   gamma_o >= 2 v_o / (r_k - d_min) = {t.gamma_lo:.3g} 1/s",
        f"speed limits:    gamma_o <= 2 v_max / (r_k - d_min) = "
        f"{2 * t.v_max / (t.rest_length - d_min):.3g} 1/s"
        f" (median sensor speed {t.v_max:.3g} m/s)",
        f"delay:           gamma_o <= pi / (2 tau) = {math.pi / (2 * t.tau):.3g} 1/s",
        f"chosen:          gamma_o = {t.gamma_o:.3g} 1/s; the approach stops at "
        f"d* = {t.stop_at:.3f} m; f_k = {t.threshold:.3f} m",
    ]
    for line in lines:
        console.print(line, highlight=False)
    if not t.feasible:
        console.print(
            f"infeasible: stopping {v_o:g} m/s at {d_min:g} m needs gamma_o >= {t.gamma_lo:.3g} "
            f"but the limits allow {t.gamma_hi:.3g}; slower obstacles, a longer range or a "
            "faster sensor",
            highlight=False,
        )
    if t.slow:
        console.print(
            f"{len(t.slow)} sensors cannot move away at {v_o:g} m/s: "
            + ", ".join(t.slow[:8])
            + (" ..." if len(t.slow) > 8 else ""),
            highlight=False,
        )
    console.print(
        f"skin_params = {{ rest_length = {t.rest_length:.3f}, threshold = {t.threshold:.3f}, "
        f"range = {t.range:g} }}\nparams = {{ gamma_o = {t.gamma_o:.3g} }}",
        highlight=False,
    )
    return t
