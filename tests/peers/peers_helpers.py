"""Synthetic inputs for the peer controller tests (no simulator)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from springskin.control import Limits, TickInput
from springskin.peers import QPDamperController

TASK_ROWS = {"position": slice(0, 3), "pose": slice(0, 6), "planar": slice(0, 2)}


def tick(
    *,
    q: np.ndarray,
    sensor_jac: np.ndarray,
    distance: np.ndarray,
    direction: np.ndarray,
    jac_g: np.ndarray,
    x: np.ndarray | None = None,
    x_d: np.ndarray | None = None,
    xdot_d: np.ndarray | None = None,
    rest_length: float | np.ndarray = 0.5,
    threshold: float | np.ndarray = 0.2,
    valid: np.ndarray | None = None,
    enabled: np.ndarray | None = None,
    R: np.ndarray | None = None,
    R_d: np.ndarray | None = None,
) -> TickInput:
    N = distance.shape[0]
    return TickInput(
        q=np.asarray(q, dtype=float),
        sensor_pos=np.zeros((N, 3)),
        sensor_jac=sensor_jac,
        distance=distance,
        direction=direction,
        valid=np.ones(N, dtype=bool) if valid is None else valid,
        rest_length=np.broadcast_to(np.asarray(rest_length, dtype=float), (N,)).copy(),
        threshold=np.broadcast_to(np.asarray(threshold, dtype=float), (N,)).copy(),
        enabled=np.ones(N, dtype=bool) if enabled is None else enabled,
        x=np.zeros(3) if x is None else np.asarray(x, dtype=float),
        R=np.eye(3) if R is None else R,
        jac_g=jac_g,
        x_d=np.zeros(3) if x_d is None else np.asarray(x_d, dtype=float),
        R_d=np.eye(3) if R_d is None else R_d,
        xdot_d=np.zeros(6) if xdot_d is None else xdot_d,
    )


def unit_rows(rng: np.random.Generator, N: int) -> np.ndarray:
    v = rng.normal(size=(N, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def random_tick(
    rng: np.random.Generator,
    N: int,
    n: int,
    *,
    near: float = 0.5,
    rest: float = 0.5,
    threshold: float = 0.2,
    q: np.ndarray | None = None,
) -> TickInput:
    """Random readings; a fraction ``near`` of the sensors within their rest length."""
    distance = rng.uniform(rest, 3 * rest, N)
    close = rng.random(N) < near
    distance[close] = rng.uniform(0.0, rest, int(close.sum()))
    distance[rng.random(N) < 0.2] = np.inf
    return tick(
        q=rng.uniform(-1, 1, n) if q is None else q,
        sensor_jac=rng.normal(size=(N, 3, n)) * 0.4,
        distance=distance,
        direction=unit_rows(rng, N),
        jac_g=rng.normal(size=(6, n)) * 0.5,
        x=rng.normal(size=3) * 0.3,
        x_d=rng.normal(size=3) * 0.3,
        xdot_d=rng.normal(size=6) * 0.1,
        rest_length=rest,
        threshold=threshold,
    )


def wide(n: int, vmax: float = 1e6) -> Limits:
    return Limits.unbounded(np.full(n, vmax))


def qp(n: int, limits: Limits | None = None, dt: float = 0.01, **kw) -> QPDamperController:
    return QPDamperController(n, wide(n) if limits is None else limits, dt, **kw)


def damped_clik(inp: TickInput, task: str, gamma_g: float, mu: float) -> np.ndarray:
    """J^T (J J^T + mu I)^-1 (xdot_d + gamma_g e), by numpy."""
    from springskin.control import make_path_task

    e, J, xdot = make_path_task(task).evaluate(inp)
    v = xdot + gamma_g * e
    return J.T @ np.linalg.solve(J @ J.T + mu * np.eye(J.shape[0]), v)


@dataclass
class PointScene:
    """Linear kinematics (sensor k at a_k + B_k q) around fixed obstacle points."""

    a: np.ndarray
    B: np.ndarray
    obstacles: np.ndarray
    G: np.ndarray

    def readings(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        delta = self.obstacles - (self.a + self.B @ q)
        d = np.linalg.norm(delta, axis=1)
        return d, delta / d[:, None]

    def tick(self, q: np.ndarray, x_d: np.ndarray, **kw) -> TickInput:
        d, v = self.readings(q)
        return tick(
            q=q,
            sensor_jac=self.B.copy(),
            distance=d,
            direction=v,
            jac_g=self.G.copy(),
            x=self.G[:3] @ q,
            x_d=x_d,
            **kw,
        )
