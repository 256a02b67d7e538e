"""Piecewise-linear trajectories through waypoints: desired paths and obstacle motions."""

from __future__ import annotations

import bisect

import numpy as np

__all__ = ["PolylineTrajectory"]


class PolylineTrajectory:
    """Straight segments through points, each at constant speed, then still (or looping).

    Args:
        points: (P, D) waypoints.
        durations: (P-1,) time of each segment [s]; computed from ``speed`` when None.
        speed: constant speed [m/s] along every segment.
        start_time: time at which the motion leaves ``points[0]`` [s].
        loop: after the last point, return to the first and repeat.
    """

    def __init__(
        self,
        points: np.ndarray,
        *,
        durations: np.ndarray | None = None,
        speed: float | None = None,
        start_time: float = 0.0,
        loop: bool = False,
    ) -> None:
        pts = np.asarray(points, float)
        if pts.ndim != 2 or len(pts) < 1:
            raise ValueError("points must be (P, D) with P >= 1")
        if loop and len(pts) > 1:
            pts = np.vstack([pts, pts[:1]])
        seg = np.diff(pts, axis=0)
        lengths = np.linalg.norm(seg, axis=1)
        if durations is None:
            durs = lengths / speed if speed else np.zeros(len(seg))
        else:
            durs = np.asarray(durations, float)
            if loop:
                # the closing segment runs at the mean speed of the others
                v = lengths[:-1].sum() / max(durs.sum(), 1e-12)
                durs = np.append(durs, lengths[-1] / max(v, 1e-12))
        self.points = pts
        self.durations = np.maximum(durs, 1e-12)
        self.velocities = seg / self.durations[:, None] if len(seg) else np.zeros((0, pts.shape[1]))
        self.t_knots = start_time + np.concatenate([[0.0], np.cumsum(self.durations)])
        self.start_time = start_time
        self.loop = loop and len(seg) > 0
        self.dim = pts.shape[1]
        # per-call lookups on Python lists (cheaper than numpy indexing on these short arrays)
        self._knots = self.t_knots.tolist()
        self._pts = list(self.points)
        self._vel = list(self.velocities)
        self._twists: list[np.ndarray] | None = None

    @property
    def end_time(self) -> float:
        """When the motion reaches its last point (inf when looping) [s]."""
        return np.inf if self.loop else float(self.t_knots[-1])

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity at time t."""
        if len(self.durations) == 0 or t <= self.start_time:
            return self.points[0].copy(), np.zeros(self.dim)
        if self.loop:
            period = self.t_knots[-1] - self.start_time
            t = self.start_time + (t - self.start_time) % period
        elif t >= self.t_knots[-1]:
            return self.points[-1].copy(), np.zeros(self.dim)
        i = bisect.bisect_right(self._knots, t) - 1
        i = min(max(i, 0), len(self.durations) - 1)
        v = self._vel[i]
        return v * (t - self._knots[i]) + self._pts[i], v.copy()

    def pose_and_twist(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Position (D,) and the desired twist (6,): the velocity padded with zeros.

        The same numbers as :meth:`__call__`, shaped as a controller's ``x_d`` and ``xdot_d``
        (D <= 3).
        """
        if self._twists is None:
            if self.dim > 3:
                raise ValueError(f"a twist needs points of at most 3 dimensions, got {self.dim}")
            self._twists = []
            for v in [*self._vel, np.zeros(self.dim)]:
                tw = np.zeros(6)
                tw[: self.dim] = v
                self._twists.append(tw)
        if len(self.durations) == 0 or t <= self.start_time:
            return self.points[0].copy(), self._twists[-1].copy()
        if self.loop:
            period = self.t_knots[-1] - self.start_time
            t = self.start_time + (t - self.start_time) % period
        elif t >= self.t_knots[-1]:
            return self.points[-1].copy(), self._twists[-1].copy()
        i = bisect.bisect_right(self._knots, t) - 1
        i = min(max(i, 0), len(self.durations) - 1)
        return self._vel[i] * (t - self._knots[i]) + self._pts[i], self._twists[i].copy()
