"""Small self-contained kinematic models and tick builders for the controller tests."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from springskin._jit import jit_enabled
from springskin.control import Limits, TickInput, spring_task
from springskin.control.tasks import SpringState


def make_tick(
    *,
    q: np.ndarray,
    sensor_jac: np.ndarray,
    distance: np.ndarray,
    direction: np.ndarray,
    x: np.ndarray,
    jac_g: np.ndarray,
    x_d: np.ndarray,
    rest_length: float | np.ndarray = 0.5,
    threshold: float | np.ndarray = 0.3,
    xdot_d: np.ndarray | None = None,
    R: np.ndarray | None = None,
    R_d: np.ndarray | None = None,
    valid: np.ndarray | None = None,
    enabled: np.ndarray | None = None,
    sensor_pos: np.ndarray | None = None,
) -> TickInput:
    """A TickInput with defaults for everything a test does not care about."""
    N = distance.shape[0]
    return TickInput(
        q=np.asarray(q, dtype=float),
        sensor_pos=np.zeros((N, 3)) if sensor_pos is None else sensor_pos,
        sensor_jac=sensor_jac,
        distance=distance,
        direction=direction,
        valid=np.ones(N, dtype=bool) if valid is None else valid,
        rest_length=np.broadcast_to(np.asarray(rest_length, dtype=float), (N,)).copy(),
        threshold=np.broadcast_to(np.asarray(threshold, dtype=float), (N,)).copy(),
        enabled=np.ones(N, dtype=bool) if enabled is None else enabled,
        x=np.asarray(x, dtype=float),
        R=np.eye(3) if R is None else R,
        jac_g=jac_g,
        x_d=np.asarray(x_d, dtype=float),
        R_d=np.eye(3) if R_d is None else R_d,
        xdot_d=np.zeros(6) if xdot_d is None else xdot_d,
    )


def base_tick(obstacles, x_d, *, q=(0.0, 0.0, 0.0), xdot_d=(0.0, 0.0)):
    """A planar base (x, y, yaw) at q with one omnidirectional sensor per obstacle point."""
    q = np.asarray(q, dtype=float)
    pts = np.atleast_2d(np.asarray(obstacles, dtype=float))
    N = pts.shape[0]
    delta = pts - np.array([q[0], q[1], 0.0])
    d = np.linalg.norm(delta, axis=1)
    jac = np.zeros((N, 3, 3))
    jac[:, 0, 0] = jac[:, 1, 1] = 1.0
    jac_g = np.zeros((6, 3))
    jac_g[0, 0] = jac_g[1, 1] = 1.0
    twist = np.zeros(6)
    twist[:2] = xdot_d
    return make_tick(
        q=q,
        sensor_jac=jac,
        distance=d,
        direction=delta / d[:, None],
        x=np.array([q[0], q[1], 0.0]),
        jac_g=jac_g,
        x_d=np.array([*x_d, 0.0]),
        rest_length=0.9,
        threshold=0.4,
        xdot_d=twist,
    )


def on_backend(combination):
    """A task combination function as the backend of the ``backend`` fixture evaluates it.

    With the kernels on: the compiled formula of :mod:`springskin.control._kernels`, picked by
    the function's ``code`` and ``param`` (as the NSB step runs it); else the class itself.
    """
    if not jit_enabled():
        return combination
    from springskin.control import _kernels

    code, param = combination.code, combination.param
    return lambda margin: _kernels.combination(code, param, margin)


def springs_on_backend(d, r, v, J, *, dense=True):
    """The springs of readings d (N,), rest lengths r, directions v and Jacobians J.

    With the kernels on: :func:`springskin.control._kernels.sensed_springs` on valid, enabled
    readings (``dropped`` lists the sensors it marked failed); else
    :func:`springskin.control.spring_task` (``dense`` picks its evaluation).
    """
    d = np.asarray(d, float)
    r = np.asarray(r, float)
    if not jit_enabled():
        return spring_task(d, r, v, J, dense=dense)
    from springskin.control import _kernels

    N, n = d.shape[0], J.shape[2]
    fbuf, bbuf = np.empty(2 * N + n), np.empty(2 * N, bool)
    ones = np.ones(N, bool)
    sigma, norm2, _, _, _, count = _kernels.sensed_springs(
        (d, np.ascontiguousarray(v, float), ones, ones, np.zeros(N), r, J), fbuf, bbuf
    )
    failed = np.flatnonzero(bbuf[N:])
    return SpringState(
        sigma,
        fbuf[N : 2 * N],
        fbuf[2 * N :],
        bbuf[:N],
        count,
        norm2,
        failed if failed.size else None,
    )


@dataclass
class LinearRobot:
    """Random linear kinematics: sensor k at a_k + B_k q, controlled point at c + G q.

    Obstacle k is a fixed point ``p_o[k]`` seen by sensor k only, so d_k and v_k follow from
    the geometry exactly.
    """

    a: np.ndarray  # (N, 3)
    B: np.ndarray  # (N, 3, n)
    p_o: np.ndarray  # (N, 3)
    c: np.ndarray  # (3,)
    G: np.ndarray  # (6, n)

    @classmethod
    def random(cls, rng: np.random.Generator, N: int, n: int, spread: float = 0.6) -> LinearRobot:
        a = rng.normal(size=(N, 3)) * spread
        B = rng.normal(size=(N, 3, n)) * 0.5
        offset = rng.normal(size=(N, 3))
        offset /= np.linalg.norm(offset, axis=1, keepdims=True)
        p_o = a + offset * rng.uniform(0.05, 1.0, size=(N, 1))
        G = np.vstack([rng.normal(size=(3, n)), rng.normal(size=(3, n)) * 0.3])
        return cls(a, B, p_o, rng.normal(size=3), G)

    @property
    def n(self) -> int:
        return self.B.shape[2]

    def sensors(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p = self.a + self.B @ q
        delta = self.p_o - p
        d = np.linalg.norm(delta, axis=1)
        return p, d, delta / d[:, None]

    def sigma(self, q: np.ndarray, r: np.ndarray) -> float:
        _, d, _ = self.sensors(q)
        pen = np.minimum(d - r, 0.0)
        return float(0.5 * pen @ pen)

    def tick(self, q: np.ndarray, x_d: np.ndarray, **kw: object) -> TickInput:
        p, d, v = self.sensors(q)
        return make_tick(
            q=q,
            sensor_jac=self.B.copy(),
            distance=d,
            direction=v,
            x=self.c + self.G[:3] @ q,
            jac_g=self.G.copy(),
            x_d=x_d,
            sensor_pos=p,
            **kw,
        )


def wide_limits(n: int, vmax: float = 1e6) -> Limits:
    return Limits.unbounded(np.full(n, vmax))


def fd_jacobian(f, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central finite differences of f: R^n -> R^m (or R), one column per coordinate."""
    cols = []
    for i in range(q.shape[0]):
        dq = np.zeros_like(q)
        dq[i] = h
        cols.append((np.asarray(f(q + dq)) - np.asarray(f(q - dq))) / (2 * h))
    return np.stack(cols, axis=-1)


def planar_chain(q: np.ndarray, lengths: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """Points at fraction s along each link of a planar revolute chain, and their Jacobians.

    Returns (P, J): P (n, 3) the points (z = 0), J (n, 3, n) the analytic Jacobians.
    """
    n = q.shape[0]
    theta = np.cumsum(q)
    joints = np.zeros((n + 1, 3))
    for i in range(n):
        joints[i + 1] = joints[i] + lengths[i] * np.array([np.cos(theta[i]), np.sin(theta[i]), 0])
    P = joints[:-1] + s * (joints[1:] - joints[:-1])
    J = np.zeros((n, 3, n))
    z = np.array([0.0, 0.0, 1.0])
    for k in range(n):
        for m in range(k + 1):
            J[k, :, m] = np.cross(z, P[k] - joints[m])
    return P, J
