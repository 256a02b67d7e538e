"""The recorder: a run's per-tick log and replay frames turned into a :class:`Recording`.

During a run each robot appends one tuple per tick to its log (references to that tick's fresh
arrays, nothing copied twice); :func:`assemble` turns the log into one array per signal at the
end. Replay frames (every geom's pose) are kept at :data:`REPLAY_FPS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from springskin.sim.scenario import Scenario
from springskin.sim.world import World

if TYPE_CHECKING:
    from springskin.sim.assembly import RobotRun

__all__ = ["REPLAY_FPS", "Recording", "assemble", "replay_frames"]

#: Replay frames per second recorded for the 3D replay.
REPLAY_FPS = 30.0


def replay_frames(T: int, t_s: float) -> tuple[int, np.ndarray]:
    """``(every, frames)``: a replay frame every ``every`` ticks, at ticks ``frames``."""
    every = max(1, int(round(1.0 / (REPLAY_FPS * t_s))))
    return every, np.arange(0, T, every)


@dataclass
class Recording:
    """Everything a run recorded.

    Attributes:
        scenario: the scenario.
        controller_names: the controller of each robot.
        t: (T,) tick times [s].
        robots: per-robot runs with their signals in ``rec``.
        obstacle_pos: (T, M, 3) positions of the moving obstacles.
        replay: geometry frames for the 3D replay (times, every geom's pose per frame, types,
            sizes, colours and owners).
        wall_time_s: wall-clock time of the loop [s].
        world: the simulated world.
        mode: "dynamic" or "kinematic", as run.
    """

    scenario: Scenario
    controller_names: list[str]
    t: np.ndarray
    robots: list[RobotRun]
    obstacle_pos: np.ndarray
    replay: dict[str, np.ndarray]
    wall_time_s: float
    world: World
    mode: str = "dynamic"

    def arrays(self) -> dict[str, np.ndarray]:
        """All signals as named arrays (``<robot>/<signal>``), for ``trajectory.npz``."""
        out: dict[str, np.ndarray] = {"t": self.t, "obstacle_pos": self.obstacle_pos}
        for r in self.robots:
            for k, v in r.rec.items():
                out[f"{r.name}/{k}"] = v
            out[f"{r.name}/sensor_names"] = np.array(r.skin.names)
            out[f"{r.name}/rest_length"] = np.asarray(r.skin.rest_length)
            out[f"{r.name}/threshold"] = np.asarray(r.skin.threshold)
            out[f"{r.name}/range"] = np.asarray(r.skin.range, float)
        for k, v in self.replay.items():
            out[f"replay/{k}"] = v
        return out

    def save(self, path: Path) -> None:
        """Write ``trajectory.npz``."""
        np.savez_compressed(path, **self.arrays())


def assemble(log: list[tuple], N: int, n: int) -> dict[str, np.ndarray]:
    """Turn the per-tick log of a run into the recorded signals (one array each)."""
    T = len(log)
    if T == 0:
        empty = {"q": (0, n), "qdot_cmd": (0, n), "qdot": (0, n), "x": (0, 3), "x_d": (0, 3)}
        out = {key: np.zeros(shape) for key, shape in empty.items()}
        for key in ("distance", "eps"):
            out[key] = np.zeros((0, N))
        for key in ("active", "failed", "enabled"):
            out[key] = np.zeros((0, N), bool)
        for key in ("sigma", "lam", "d_min", "ctrl_us"):
            out[key] = np.zeros(0)
        out["limited"] = np.zeros(0, bool)
        return out
    q, qdot_cmd, qdot, x, x_d, dist, diags, enabled, elapsed = zip(*log, strict=True)
    distance = np.array(dist, float).reshape(T, N)
    distance[~np.isfinite(distance)] = np.nan
    d_min = np.array([g.d_min for g in diags], float)
    d_min[~np.isfinite(d_min)] = np.nan
    return {
        "q": np.array(q, float),
        "qdot_cmd": np.array(qdot_cmd, float),
        "qdot": np.array(qdot, float),
        "x": np.array(x, float),
        "x_d": np.array(x_d, float),
        "distance": distance,
        "eps": np.array([g.eps for g in diags], float).reshape(T, N),
        "sigma": np.array([g.sigma for g in diags], float),
        "lam": np.array([g.lam for g in diags], float),
        "d_min": d_min,
        "active": np.array([g.active for g in diags], bool).reshape(T, N),
        "failed": np.array([g.failed for g in diags], bool).reshape(T, N),
        "enabled": np.array(enabled, bool).reshape(T, N),
        "limited": np.array([g.limited is not None for g in diags], bool),
        "ctrl_us": np.array(elapsed, float) / 1e3,
    }
