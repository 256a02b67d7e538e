r"""The two tasks: the spring (avoidance) task and the path task.

Each task gives its error and its Jacobian; it knows nothing of how the controller combines
them.

Avoidance (seed notes, chapter 3). Sensor k carries a virtual spring of rest length
:math:`r_k`; it is compressed when the obstacle comes closer than :math:`r_k`:

.. math::

    \epsilon_k = \tfrac12 (d_k - r_k)^2 \ \text{if } d_k \le r_k \text{ else } 0, \qquad
    \sigma = \sum_k \epsilon_k, \qquad
    J_o = \frac{\partial \sigma}{\partial q} = \sum_k -(d_k - r_k)\, v_k^T J_{s_k}

(:math:`\partial d_k / \partial q = -v_k^T J_{s_k}` since :math:`v_k` points from the
sensor to the obstacle). The desired value is :math:`\sigma_d = 0`.

Path. The controlled point follows :math:`x_d(t)`; a controller turns the task's error e,
Jacobian J and desired velocity :math:`\dot x_d` into joint velocities (the NSB controller
by closed-loop inverse kinematics, :math:`J^+ (\dot x_d + \gamma_g e)`). Three variants
(:data:`PATH_TASK_NAMES`):

- ``position`` (3-D): :math:`e = x_d - x`, Jacobian rows 0:3 of :math:`J_g`.
- ``pose`` (6-D): position error as above and the orientation error
  :math:`e_o = \tfrac12 \sum_i R_{:,i} \times R_{d,:,i}` (Luh, Walker and Paul; equal to the
  vee of the skew part of :math:`R_d R^T`, i.e. :math:`\sin\theta\, u` for the rotation
  :math:`(\theta, u)` from the current to the desired orientation, world frame); all six
  rows of :math:`J_g`, desired twist ``xdot_d``.
- ``planar`` (2-D): :math:`e = (x_d - x)_{0:2}`, rows 0:2 (the base centre of a mobile base).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np

from springskin.control.combination import combination_margin
from springskin.control.readings import ReadingClassifier, nonfinite_rows
from springskin.control.types import TickInput
from springskin.errors import InvalidName

__all__ = [
    "DENSE_MAX_N",
    "PATH_TASK_NAMES",
    "PathTask",
    "PlanarTask",
    "PoseTask",
    "PositionTask",
    "Sensed",
    "SpringState",
    "compression",
    "make_path_task",
    "orientation_error",
    "rotation_error",
    "rotation_error_vee",
    "row_dot3",
    "spring_energy",
    "spring_row",
    "spring_task",
]


_Num = float | np.ndarray

#: Up to this many sensors the dense evaluation of :func:`spring_task` is always used.
DENSE_MAX_N = 256


def compression(rest_length: _Num, distance: _Num) -> _Num:
    r"""The compression :math:`u_k = r_k - d_k` [m]; the spring acts where :math:`u_k \ge 0`.

    Plain arithmetic on floats or arrays: the numpy reference calls it on arrays, the compiled
    NSB step compiles it for one sensor.
    """
    return rest_length - distance


def spring_energy(uu: _Num) -> _Num:
    r"""The pseudo-energy :math:`\tfrac12 u^2` of a squared compression :math:`u^2` [m²].

    Linear in its argument, so it gives both :math:`\epsilon_k` (of :math:`u_k^2`) and
    :math:`\sigma = \sum_k \epsilon_k` (of :math:`\sum_k u_k^2`).
    """
    return 0.5 * uu


def spring_row(u: _Num, v0: _Num, v1: _Num, v2: _Num, J0: _Num, J1: _Num, J2: _Num) -> _Num:
    r"""A compressed spring's term of :math:`J_o`: :math:`u_k v_k^T J_{s_k}`.

    :math:`(u_k v_{k,x}) J_{s_k,x} + (u_k v_{k,y}) J_{s_k,y} + (u_k v_{k,z}) J_{s_k,z}` with
    :math:`J_{s_k,i}` the rows of the sensor Jacobian. Plain arithmetic on floats or arrays
    alike: the numpy reference calls it on all sensors and joints at once (:func:`spring_task`,
    then sums over the sensors), the compiled step compiles it for one sensor and one joint.

    Args:
        u: the compression :math:`u_k` [m] (:func:`compression`).
        v0: :math:`v_{k,x}`, the direction towards the obstacle.
        v1: :math:`v_{k,y}`.
        v2: :math:`v_{k,z}`.
        J0: :math:`J_{s_k,x}`, row x of the sensor Jacobian (one joint's entry or all).
        J1: row y.
        J2: row z.
    """
    return (u * v0) * J0 + (u * v1) * J1 + (u * v2) * J2


def _spring_sum(u: np.ndarray, direction: np.ndarray, sensor_jac: np.ndarray) -> np.ndarray:
    r""":math:`J_o = \sum_k u_k v_k^T J_{s_k}` over the given sensors (:func:`spring_row`)."""
    rows = spring_row(
        u[:, None],
        direction[:, 0:1],
        direction[:, 1:2],
        direction[:, 2:3],
        sensor_jac[:, 0],
        sensor_jac[:, 1],
        sensor_jac[:, 2],
    )
    return np.add.reduce(rows, axis=0)  # sensor by sensor, in order, as the kernel adds them


class SpringState(NamedTuple):
    r"""The avoidance task's value at one tick.

    Attributes:
        sigma: :math:`\sigma` [m²]; 0 when no spring is compressed.
        energy: (N,) the pseudo-energies :math:`\epsilon_k` [m²].
        J_o: (n,) :math:`J_o`; all zeros when no spring is compressed.
        active: (N,) bool, the compressed springs.
        count: the number of compressed springs (``active.sum()``).
        norm2: :math:`\|J_o\|^2`.
        dropped: indices of compressed sensors whose Jacobian made :math:`J_o` non-finite and
            which were left out (treat them as failed readings), or None.
    """

    sigma: float
    energy: np.ndarray
    J_o: np.ndarray
    active: np.ndarray
    count: int
    norm2: float
    dropped: np.ndarray | None

    @property
    def inactive(self) -> bool:
        """True when no spring is compressed (the avoidance task asks for nothing)."""
        return self.count == 0


def spring_task(
    d_eff: np.ndarray,
    rest_length: np.ndarray,
    direction: np.ndarray,
    sensor_jac: np.ndarray,
    *,
    dense: bool = False,
) -> SpringState:
    r"""Evaluate the pseudo-energy :math:`\sigma` and its Jacobian :math:`J_o`.

    Two equivalent evaluations. The *indexed* one gathers the compressed springs first, so
    its cost grows with their number and the readings of the other sensors are never read.
    The *dense* one weighs all N sensors at once (the weights of uncompressed springs are
    0), which is fewer array operations; it needs finite directions everywhere and falls
    back to the indexed one when :math:`J_o` comes out non-finite.

    Args:
        d_eff: (N,) effective distances [m] (inf for ignored sensors; see
            :func:`~springskin.control.readings.classify_readings`).
        rest_length: (N,) rest lengths :math:`r_k` [m].
        direction: (N, 3) unit vectors :math:`v_k`.
        sensor_jac: (N, 3, n) sensor Jacobians.
        dense: allow the dense evaluation (only when every direction is finite). It is used
            when N <= :data:`DENSE_MAX_N` or at least a quarter of the springs are compressed.

    Returns:
        The :class:`SpringState`.
    """
    rd = compression(rest_length, d_eff)  # -(d_k - r_k); -inf where nothing counts
    active = rd >= 0.0
    k = np.count_nonzero(active)
    N = d_eff.shape[0]
    if k == 0:
        return SpringState(0.0, np.zeros(N), np.zeros(sensor_jac.shape[2]), active, 0, 0.0, None)
    if dense and (N <= DENSE_MAX_N or 4 * k >= N):
        u = np.maximum(rd, 0.0)
        with np.errstate(invalid="ignore", over="ignore"):
            J_o = _spring_sum(u, direction, sensor_jac)
        norm2 = float(np.dot(J_o, J_o))
        uu = float(np.dot(u, u))
        if math.isfinite(norm2 + uu):
            u *= u
            return SpringState(spring_energy(uu), spring_energy(u), J_o, active, k, norm2, None)
    return _spring_indexed(rd, active, direction, sensor_jac)


def _spring_indexed(
    rd: np.ndarray, active: np.ndarray, direction: np.ndarray, sensor_jac: np.ndarray
) -> SpringState:
    index = np.flatnonzero(active)
    w = rd[index]
    dir_c = direction[index]
    jac_c = sensor_jac[index]
    with np.errstate(invalid="ignore", over="ignore"):
        J_o = _spring_sum(w, dir_c, jac_c)
    dropped = None
    norm2 = float(np.dot(J_o, J_o))
    if not math.isfinite(norm2):
        bad = nonfinite_rows(dir_c * w[:, None], jac_c)
        dropped = index[bad]
        keep = ~bad
        active = active.copy()
        active[dropped] = False
        index, w, dir_c, jac_c = index[keep], w[keep], dir_c[keep], jac_c[keep]
        J_o = _spring_sum(w, dir_c, jac_c) if index.size else np.zeros(sensor_jac.shape[2])
        norm2 = float(np.dot(J_o, J_o))
    energy = np.zeros(rd.shape[0])
    energy[index] = spring_energy(w * w)
    sigma = spring_energy(float(np.dot(w, w)))
    return SpringState(sigma, energy, J_o, active, index.size, norm2, dropped)


def orientation_error(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    r"""Orientation error :math:`e_o = \tfrac12 \sum_i R_{:,i} \times R_{d,:,i}` (world frame).

    Zero at :math:`R = R_d`; equals :math:`\sin\theta\, u` where :math:`(\theta, u)` is the
    axis-angle of :math:`R_d R^T`, so the angular velocity :math:`\gamma e_o` turns R toward
    :math:`R_d` for every error below :math:`\pi`.

    Args:
        R: (3, 3) current orientation.
        R_d: (3, 3) desired orientation.

    Returns:
        (3,) the error [rad-like, dimensionless] (:func:`rotation_error` as an array).
    """
    return np.array(rotation_error(np.asarray(R).tolist(), np.asarray(R_d).tolist()))


def row_dot3(a: Sequence[float], b: Sequence[float]) -> float:
    """The dot product of two 3-vectors (rows of a rotation), in plain float arithmetic."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def rotation_error(R: Sequence, R_d: Sequence) -> tuple[float, float, float]:
    r"""The orientation error of :func:`orientation_error`, from :math:`E = R_d R^T`.

    Plain float arithmetic on the rows of R and :math:`R_d` (nested lists in the numpy step,
    arrays in the compiled NSB step, which compiles this very function):
    :math:`E_{ij} = R_{d,i} \cdot R_j`, then :func:`rotation_error_vee`.

    Args:
        R: the current orientation, indexable as ``R[i][j]``.
        R_d: the desired orientation, the same.

    Returns:
        ``(e_x, e_y, e_z)``.
    """
    a0, a1, a2 = R_d[0], R_d[1], R_d[2]
    b0, b1, b2 = R[0], R[1], R[2]
    E = (
        row_dot3(a0, b0),
        row_dot3(a0, b1),
        row_dot3(a0, b2),
        row_dot3(a1, b0),
        row_dot3(a1, b1),
        row_dot3(a1, b2),
        row_dot3(a2, b0),
        row_dot3(a2, b1),
        row_dot3(a2, b2),
    )
    return rotation_error_vee(E)


def rotation_error_vee(E: Sequence[float]) -> tuple[float, float, float]:
    r"""The vee of the skew part of :math:`E = R_d R^T`: :math:`\tfrac12 (E - E^T)^\vee`.

    Plain arithmetic on the 9 entries of E in row-major order (see :func:`rotation_error`).

    Returns:
        ``(e_x, e_y, e_z)``, the orientation error of :func:`orientation_error`.
    """
    return 0.5 * (E[7] - E[5]), 0.5 * (E[2] - E[6]), 0.5 * (E[3] - E[1])


class PathTask(Protocol):
    """A path task: its error, its Jacobian rows and its desired velocity.

    Attributes:
        name: the task name (one of :data:`PATH_TASK_NAMES` for the built-in ones).
        dim: m, the task dimension.
    """

    name: str
    dim: int

    def evaluate(self, inp: TickInput) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return ``(e, J, xdot)``: error (m,), Jacobian (m, n) and desired velocity (m,)."""
        ...


class PositionTask:
    """3-D position of the controlled point: :math:`e = x_d - x`, :math:`J = J_{g,0:3}`."""

    name = "position"
    dim = 3

    def evaluate(self, inp: TickInput) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :class:`PathTask`."""
        return inp.x_d - inp.x, inp.jac_g[:3], inp.xdot_d[:3]

    def __repr__(self) -> str:
        return "PositionTask()"


class PoseTask:
    """6-D pose: position error and :func:`orientation_error`, all rows of :math:`J_g`."""

    name = "pose"
    dim = 6

    def evaluate(self, inp: TickInput) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :class:`PathTask`."""
        e = np.empty(6)
        np.subtract(inp.x_d, inp.x, out=e[:3])
        e[3:] = rotation_error(inp.R.tolist(), inp.R_d.tolist())
        return e, inp.jac_g, inp.xdot_d

    def __repr__(self) -> str:
        return "PoseTask()"


class PlanarTask:
    """Planar position (x, y) of the controlled point, e.g. a mobile base's centre."""

    name = "planar"
    dim = 2

    def evaluate(self, inp: TickInput) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """See :class:`PathTask`."""
        return inp.x_d[:2] - inp.x[:2], inp.jac_g[:2], inp.xdot_d[:2]

    def __repr__(self) -> str:
        return "PlanarTask()"


_PATH_TASKS: dict[str, type[PositionTask] | type[PoseTask] | type[PlanarTask]] = {
    "position": PositionTask,
    "pose": PoseTask,
    "planar": PlanarTask,
}

#: The path task names accepted by :func:`make_path_task` and the controllers.
PATH_TASK_NAMES: tuple[str, ...] = tuple(_PATH_TASKS)


def make_path_task(name: str) -> PathTask:
    """Build a path task by name.

    Raises:
        InvalidName: ``name`` is not in :data:`PATH_TASK_NAMES`.
    """
    try:
        return _PATH_TASKS[name]()
    except (KeyError, TypeError):
        raise InvalidName("path task", str(name), PATH_TASK_NAMES) from None


class Sensed(NamedTuple):
    r"""One tick's readings, classified, and the springs: what every controller starts from.

    Attributes:
        d_eff: (N,) effective distances [m] (inf where ignored).
        failed: (N,) bool, the failed readings of enabled sensors.
        d_min: the smallest effective distance [m].
        margin: the combination margin :math:`\min_k (d_k - f_k)` [m].
        clean: whether every reading was clean (see
            :class:`~springskin.control.readings.ReadingClassifier`).
        spring: the :class:`~springskin.control.tasks.SpringState`.
    """

    d_eff: np.ndarray
    failed: np.ndarray
    d_min: float
    margin: float
    clean: bool
    spring: SpringState


_tuple_new = tuple.__new__  # a Sensed from a tuple at half the cost of Sensed(...), per tick


def sensed_springs(readings: ReadingClassifier, inp: TickInput) -> Sensed:
    """Classify a tick's readings and evaluate the springs, as every controller does first.

    A compressed sensor whose Jacobian turns out non-finite is marked failed and left out
    (of :math:`J_o`, of the smallest distance and of the combination margin).

    Args:
        readings: the controller's classifier (sized for this N).
        inp: the tick's input.

    Returns:
        The :class:`Sensed` ``(d_eff, failed, d_min, margin, clean, spring)``: effective
        distances (inf where ignored), failed flags, the smallest distance, the smallest
        :math:`d_k - f_k` [m], whether every reading was clean, and the :class:`SpringState`.
    """
    d_eff, failed, d_min, margin, clean = readings(
        inp.distance, inp.direction, inp.valid, inp.enabled, inp.threshold
    )
    spring = spring_task(d_eff, inp.rest_length, inp.direction, inp.sensor_jac, dense=clean)
    if spring.dropped is not None:
        failed[spring.dropped] = True
        d_eff = d_eff.copy()
        d_eff[spring.dropped] = np.inf
        d_min = float(np.minimum.reduce(d_eff, initial=np.inf))
        margin = combination_margin(d_eff, inp.threshold)
    return _tuple_new(Sensed, (d_eff, failed, d_min, margin, clean, spring))
