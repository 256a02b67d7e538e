r"""Deadlock escape: slide around an obstacle the path runs into (an option of springskin).

The thesis's law is local. When the path behaviour pushes straight into the springs — a
pillar on the planned line, head-on — the null-space projection removes exactly the part
of :math:`\dot q_g` that could make progress, and the robot stops for good. The escape adds
a velocity in the avoidance task's null space that slides around the obstacle:

.. math::

    \dot q_o = J_{o,W}^+ \gamma_o (0 - \sigma) + (I - J_{o,W}^+ J_o)(\dot q_g + \dot q_e),
    \qquad \dot q = \lambda \dot q_o + (1 - \lambda) \dot q_g .

**When.** The opposition of the path velocity to the avoidance direction is the cosine, in
the joint metric :math:`W` of the controller (:math:`W = I` without joint weights),

.. math::

    c = \frac{J_o \dot q_g}{\sqrt{J_o W^{-1} J_o^T}\ \sqrt{\dot q_g^T W \dot q_g}}
      \in [-1, 1] .

:math:`c > 0` means the path motion compresses the springs; the progress left after the
projection is :math:`\sqrt{1 - c^2}` of it, so :math:`c \to 1` is the stall. The escape
acts with the activation :math:`a = \max(c, 0)`, continuous in the state (no switch on
its magnitude), and only while a spring is compressed and :math:`\lambda > 0`.

**Where to.** The avoidance push in task space is :math:`p = -J_g W^{-1} J_o^T` (it points
away from the obstacle); its horizontal tangent is :math:`t = \hat z \times p` (planar task:
:math:`t = (-p_y, p_x)`; position and pose tasks use the position rows, with
:math:`t = \hat x \times p` when :math:`p` is vertical). With :math:`v = \dot x_d + \gamma_g e`
the path task's velocity (position rows),

.. math::

    u = s\, \hat t \left(k_e\, a\, \bar v + \max(-s\, \hat t \cdot v,\ 0)\right), \qquad
    \dot q_e = (I - J_{o,W}^+ J_o)\, J_{g,W}^+ u ,

where :math:`\bar v = \|\dot x_d\|` is the path's planned speed (:math:`\|v\|` when the
reference stands still: holding a goal), so the robot slides round no faster than the
reference moves on and does not orbit an obstacle the reference is still inside;
:math:`k_e` is ``escape_gain`` (dimensionless; 0 is the thesis's law) and
:math:`J_{g,W}^+` the path task's damped, weighted least-squares inverse. The second term
cancels the part of the path velocity that leans against the chosen side, so the robot keeps
sliding along what it sees, at :math:`k_e a \bar v`, until the path stops pushing into the
springs (:math:`a = 0`): without it the two would balance where
:math:`k_e c = \sqrt{1 - c^2}`, short of a wall's end. :math:`J_o \dot
q_e = 0` exactly: the escape never changes :math:`\dot\sigma`, so avoidance keeps top
priority.

**Which side** (:math:`s = \pm 1`, deterministic, latched). At the first tick of an episode
(the first tick with :math:`a > 0` after one with none):
:math:`s = \mathrm{sign}(\hat t \cdot \hat v)` when :math:`|\hat t \cdot \hat v| \ge`
:data:`SIDE_HYSTERESIS` (the side the path already leans to), otherwise the side of the
previous episode (+1 after :meth:`reset`). :math:`s = +1` moves counterclockwise about the
obstacle seen from above (+z): head-on, that is passing it on the right, as ships and
pedestrians keep right. The side is then held until the episode ends (:math:`a = 0`, no
spring compressed, or :math:`\lambda = 0`): it never flips while the robot slides, whatever
the readings do.

**Smooth.** The tangent is low-pass filtered within an episode,
:math:`t_f \leftarrow t_f + \alpha (\hat t - t_f)` with :math:`\alpha = \Delta t /
(\tau_e + \Delta t)`, :math:`\tau_e =` :data:`TANGENT_TAU` (started at :math:`\hat t`), and
:math:`t_f` replaces :math:`\hat t` in :math:`u`: where the springs' pushes disagree from
tick to tick (a concave corner) :math:`|t_f|` shrinks instead of the command switching.

**Limit.** The escape is local too: it slides along what the springs see. It gets round a
convex obstacle and along a wall to a gap, but a U-shaped trap whose opening faces away from
the goal keeps it (the tests show it).
"""

from __future__ import annotations

import math

import numpy as np

from springskin.control.dls import DampedLeastSquares

__all__ = ["SIDE_HYSTERESIS", "TANGENT_TAU", "escape_velocity", "new_escape_state"]

#: Below this :math:`|\hat t \cdot \hat v|` the side is not taken from the path: the previous
#: episode's side is kept.
SIDE_HYSTERESIS = 0.05
#: The time constant :math:`\tau_e` [s] of the escape tangent's filter.
TANGENT_TAU = 0.1


def new_escape_state() -> np.ndarray:
    """The escape's state ``[side, latched, t_f]``, as after a reset: side +1, no episode."""
    return np.array([1.0, 0.0, 0.0, 0.0, 0.0])


def escape_velocity(
    J_o: np.ndarray,
    qdot_g: np.ndarray,
    J: np.ndarray,
    v: np.ndarray,
    xdot: np.ndarray,
    scale: np.ndarray,
    dls: DampedLeastSquares,
    gain: float,
    jo_tiny: float,
    alpha: float,
    state: np.ndarray,
) -> np.ndarray | None:
    r"""The escape velocity :math:`\dot q_e` of the module docstring, updating the side latch.

    Call only on ticks with :math:`\lambda > 0` and a compressed spring; otherwise set
    ``state[1] = 0`` (the episode ends).

    Args:
        J_o: (n,) the avoidance Jacobian.
        qdot_g: (n,) the path behaviour's velocity.
        J: (m, n) the path task's Jacobian rows.
        v: (m,) the path task's velocity :math:`\dot x_d + \gamma_g e`.
        xdot: (m,) the planned velocity :math:`\dot x_d` (task rows).
        scale: (n,) :math:`S = W^{-1/2}` (all ones: unweighted).
        dls: the path task's damped least-squares solver.
        gain: ``escape_gain`` :math:`k_e` > 0.
        jo_tiny: below this :math:`J_o W^{-1} J_o^T` the avoidance task is absent.
        alpha: the tangent filter's factor :math:`\Delta t / (\tau_e + \Delta t)`.
        state: ``[side, latched, t_f]`` (see :func:`new_escape_state`), updated in place.

    Returns:
        (n,) :math:`\dot q_e`, or None where the escape is inactive (the episode then ends).
    """
    winv_J_o = scale * scale * J_o
    nw = float(np.dot(J_o, winv_J_o))
    push = float(np.dot(J_o, qdot_g))
    gw = math.sqrt(float(np.dot(qdot_g / scale, qdot_g / scale)))
    if not (nw >= jo_tiny and push > 0.0 and gw > 0.0):
        state[1] = 0.0
        return None
    c = push / (math.sqrt(nw) * gw)
    k = 2 if J.shape[0] == 2 else 3
    p = -(J[:k] @ winv_J_o)
    t = np.zeros(k)
    t[0], t[1] = -p[1], p[0]
    if k == 3 and math.hypot(p[0], p[1]) <= 1e-9 * math.sqrt(float(np.dot(p, p))):
        t[0], t[1], t[2] = 0.0, -p[2], p[1]  # x cross p: p is vertical
    tn = math.sqrt(float(np.dot(t, t)))
    vk = v[:k]
    vn = math.sqrt(float(np.dot(vk, vk)))
    xk = xdot[:k]
    speed = math.sqrt(float(np.dot(xk, xk)))
    if not speed > 0.0:
        speed = vn
    if not (tn > 0.0 and vn > 0.0 and math.isfinite(tn + vn + c + speed)):
        state[1] = 0.0
        return None
    t /= tn
    tf = state[2 : 2 + k]
    if state[1] == 0.0:
        tv = float(np.dot(t, vk)) / vn
        if tv >= SIDE_HYSTERESIS:
            state[0] = 1.0
        elif tv <= -SIDE_HYSTERESIS:
            state[0] = -1.0
        state[1] = 1.0
        tf[:] = t
    else:
        tf += alpha * (t - tf)
    side = state[0]
    lean = side * float(np.dot(tf, vk))
    u = np.zeros(J.shape[0])
    u[:k] = tf * (side * (gain * c * speed + max(-lean, 0.0)))
    qdot_e = scale * dls.solve(J * scale, u)
    qdot_e -= winv_J_o * (float(np.dot(J_o, qdot_e)) / nw)
    return qdot_e
