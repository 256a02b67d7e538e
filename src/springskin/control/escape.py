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

from springskin.control.dls import solve_damped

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
    mu2_max: float,
    inv_t2: float,
    gain: float,
    jo_tiny: float,
    alpha: float,
    state: np.ndarray,
) -> tuple[bool, np.ndarray]:
    r"""The escape velocity :math:`\dot q_e` of the module docstring, updating the side latch.

    Call only on ticks with :math:`\lambda > 0` and a compressed spring; otherwise set
    ``state[1] = 0`` (the episode ends). Written as loops over joints and task rows, once: the
    numpy step calls it as it is, the compiled step compiles it
    (:func:`springskin._jit.njit_reference`) with the compiled least-squares solve.

    Args:
        J_o: (n,) the avoidance Jacobian.
        qdot_g: (n,) the path behaviour's velocity.
        J: (m, n) the path task's Jacobian rows.
        v: (m,) the path task's velocity :math:`\dot x_d + \gamma_g e`.
        xdot: the planned velocity :math:`\dot x_d` (task rows first).
        scale: (n,) :math:`S = W^{-1/2}` (all ones: unweighted).
        mu2_max: the path task's largest squared damping (:mod:`~springskin.control.dls`).
        inv_t2: one over its squared singular-value threshold.
        gain: ``escape_gain`` :math:`k_e` > 0.
        jo_tiny: below this :math:`J_o W^{-1} J_o^T` the avoidance task is absent.
        alpha: the tangent filter's factor :math:`\Delta t / (\tau_e + \Delta t)`.
        state: ``[side, latched, t_f]`` (see :func:`new_escape_state`), updated in place.

    Returns:
        ``(ok, qdot_e)``: ``ok`` False (and :math:`\dot q_e = 0`) where the escape is inactive
        (the episode then ends).
    """
    m, n = J.shape
    winv_J_o = np.empty(n)
    nw = 0.0
    push = 0.0
    gw2 = 0.0
    for j in range(n):
        s2 = scale[j] * scale[j]
        winv_J_o[j] = s2 * J_o[j]
        nw += J_o[j] * winv_J_o[j]
        push += J_o[j] * qdot_g[j]
        g = qdot_g[j] / scale[j]
        gw2 += g * g
    gw = math.sqrt(gw2)
    qdot_e = np.zeros(n)
    if not (nw >= jo_tiny and push > 0.0 and gw > 0.0):
        state[1] = 0.0
        return False, qdot_e
    c = push / (math.sqrt(nw) * gw)
    k = 2 if m == 2 else 3
    p = np.zeros(3)
    for i in range(k):
        s = 0.0
        for j in range(n):
            s += J[i, j] * winv_J_o[j]
        p[i] = -s
    t = np.zeros(3)
    t[0] = -p[1]
    t[1] = p[0]
    pn = math.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
    if k == 3 and math.hypot(p[0], p[1]) <= 1e-9 * pn:
        t[0] = 0.0
        t[1] = -p[2]
        t[2] = p[1]
    tn2 = 0.0
    vn2 = 0.0
    tv = 0.0
    for i in range(k):
        tn2 += t[i] * t[i]
        vn2 += v[i] * v[i]
        tv += t[i] * v[i]
    tn = math.sqrt(tn2)
    vn = math.sqrt(vn2)
    speed2 = 0.0
    for i in range(k):
        speed2 += xdot[i] * xdot[i]
    speed = math.sqrt(speed2)
    if not speed > 0.0:
        speed = vn
    if not (tn > 0.0 and vn > 0.0 and math.isfinite(tn + vn + c + speed)):
        state[1] = 0.0
        return False, qdot_e
    for i in range(k):
        t[i] /= tn
    if state[1] == 0.0:
        cos_tv = tv / (tn * vn)
        if cos_tv >= SIDE_HYSTERESIS:
            state[0] = 1.0
        elif cos_tv <= -SIDE_HYSTERESIS:
            state[0] = -1.0
        state[1] = 1.0
        for i in range(k):
            state[2 + i] = t[i]
    else:
        for i in range(k):
            state[2 + i] += alpha * (t[i] - state[2 + i])
    side = state[0]
    lean = 0.0
    for i in range(k):
        lean += state[2 + i] * v[i]
    lean *= side
    u = np.zeros(m)
    f = side * (gain * c * speed + max(-lean, 0.0))
    for i in range(k):
        u[i] = state[2 + i] * f
    Js = np.empty((m, n))
    for i in range(m):
        for j in range(n):
            Js[i, j] = J[i, j] * scale[j]
    y = solve_damped(Js, u, mu2_max, inv_t2)
    dot = 0.0
    for j in range(n):
        qdot_e[j] = scale[j] * y[j]
        dot += J_o[j] * qdot_e[j]
    f = dot / nw
    for j in range(n):
        qdot_e[j] -= winv_J_o[j] * f
    return True, qdot_e
