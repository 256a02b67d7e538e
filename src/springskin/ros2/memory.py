r"""The skin's memory in the node: every decoded zone frame fed once to a :class:`SkinMemory`.

The simulator hands its memory the newest frame of every sensor at each control tick
(:meth:`springskin.sensing.system.ToFSensors.zone_frames`: a frame counter, the sample time,
the zone distances along the model's zone axes). :class:`NodeMemory` does the same with what
the node decodes from the drivers' messages (:class:`springskin.ros2.zones.ZoneFrame`):

* each accepted frame is queued once (:meth:`NodeMemory.push`) and taken at the next tick
  (:meth:`NodeMemory.rounds`); two frames of one sensor between two ticks are both taken, the
  older first, each with its own sample time;
* its sample time is its header stamp, on the controller's clock (the node's time minus the
  path's start, :math:`t - t_0`); the memory keeps the sensor poses of its ticks (one per
  tick, from the joint state the tick used) and places the frame's returns with the pose
  interpolated at that sample time, as in the simulator;
* the zone directions are the message's: a zone image on the model's grid gives the model's
  zone axes (the same array: nothing to do); another layout (a ``CameraInfo``) or a point cloud
  gives each zone or point its own direction, written into the memory's axis of the model zone
  nearest to it (so the clearing cone stays that zone's), a point the nearer one when two fall
  in one zone;
* a ``sensor_msgs/Range`` input has no zones: the memory takes nothing from it (reach 0), as
  the simulator's memory takes nothing from an ideal sensor.

Self-returns. The simulator's time-of-flight model masks the returns the robot's own geometry
explains (``self_mask``): they arrive as zones that see nothing, although their rays stopped at
a link. ``ros2-sim`` publishes those zones the same way (65535 mm). A zone that sees nothing
therefore clears nothing from the memory (``empty_reach`` 0, as the simulator's memory has it
with the self-mask); a finite return clears up to its distance. The node does not mask on its
own: a driver that reports the robot's own links as returns gets them remembered (and the
robot's springs push it away from itself); mask them in the driver (the VL53L5CX/L7CX's
per-zone calibration against the robot at rest, or a model-based mask), or keep the memory off
(``[robot.memory] enabled = false``) for such sensors.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from springskin.control.memory import SkinMemory, ZoneFrames
from springskin.ros2.config import SensorInput
from springskin.ros2.zones import ZoneFrame
from springskin.sensing.system import zone_geometry
from springskin.sensing.tof import tof_spec
from springskin.sim.scenario import MemorySpec

__all__ = ["NodeMemory", "memory_wanted"]

#: Frames kept per sensor between two ticks (more: the oldest are dropped).
PENDING = 8


def memory_wanted(spec: MemorySpec, inputs: list[SensorInput]) -> bool:
    """Whether the node runs the memory: ``enabled`` when given, else with any zone input."""
    if spec.enabled is not None:
        return bool(spec.enabled)
    return any(i.kind != "range" for i in inputs)


@dataclass(slots=True)
class _Round:
    """One batch of frames, at most one per sensor, and the zone axes they bring."""

    frames: ZoneFrames
    axes: list[tuple[int, np.ndarray]]


class NodeMemory:
    """The node's queue of zone frames and the :class:`SkinMemory` they feed.

    Args:
        inputs: each sensor's input (its kind and time-of-flight model).
        skin_range: (N,) the skin's ranges [m]: returns beyond are not remembered.
        spec: the ``[robot.memory]`` section (the memory's parameters).
        jit: the compiled kernel; None: when :func:`springskin._jit.jit_enabled`.

    Raises:
        InvalidParameter: bad memory parameters.
    """

    def __init__(
        self,
        inputs: list[SensorInput],
        skin_range: np.ndarray,
        spec: MemorySpec,
        *,
        jit: bool | None = None,
    ) -> None:
        from springskin.sim.assembly import memory_params

        n = len(inputs)
        geo: list[tuple[np.ndarray, np.ndarray, np.ndarray, float] | None] = []
        for inp in inputs:
            if inp.kind == "range":
                geo.append(None)
                continue
            tof = tof_spec(inp.model, zones=inp.zones, fov_deg=inp.fov_deg)
            axes, clear, spread = zone_geometry(tof)
            axes.setflags(write=False)
            geo.append((axes, clear, spread, inp.max_range_or()))
        z = max((g[0].shape[0] for g in geo if g is not None), default=1)
        axes = np.zeros((n, z, 3))
        axes[:, :, 2] = 1.0
        clear, spread, reach = np.zeros((n, z)), np.zeros((n, z)), np.zeros(n)
        #: each sensor's model zone axes (Z_k, 3), None for a range
        self.model_axes: list[np.ndarray | None] = []
        for k, g in enumerate(geo):
            if g is None:
                self.model_axes.append(None)
                continue
            zk = g[0].shape[0]
            axes[k, :zk], clear[k, :zk], spread[k, :zk] = g[0], g[1], g[2]
            reach[k] = min(g[3], float(skin_range[k]))
            self.model_axes.append(g[0])
        params, self.springs = memory_params(spec)
        # no-target zones clear nothing: they may be self-masked returns (module docstring)
        self.memory = SkinMemory(
            axes, clear, spread, reach, params, empty_reach=np.zeros(n), jit=jit
        )
        self.n, self.n_zones = n, z
        self.count = np.zeros(n, np.int64)  # frames queued per sensor
        self.pending: list[deque[tuple[int, ZoneFrame]]] = [deque(maxlen=PENDING) for _ in range(n)]
        self._same: list[np.ndarray | None] = [None] * n  # a direction array equal to the model's
        self._patched = np.zeros(n, bool)  # sensors whose memory axes are not the model's
        self.dropped = 0  # frames dropped from a full queue
        self.taken = 0  # frames handed to the memory

    def __repr__(self) -> str:
        return f"NodeMemory({self.memory!r})"

    def push(self, k: int, frame: ZoneFrame) -> None:
        """Queue sensor k's newly accepted frame for the next tick (nothing for a range)."""
        if self.model_axes[k] is None:
            return
        q = self.pending[k]
        if len(q) == q.maxlen:
            self.dropped += 1
        self.count[k] += 1
        q.append((int(self.count[k]), frame))

    def zones_of(self, k: int, frame: ZoneFrame) -> tuple[np.ndarray, np.ndarray | None]:
        """A frame's (Z,) distances on the model's zones and the axes it brings (None: same).

        A frame on the model's grid (its directions the model's axes) is taken as it is; any
        other (a ``CameraInfo`` layout, a point cloud) puts each zone with a direction at the
        model zone nearest to it, with its own direction; zones without one stay failed
        (``NaN``: they clear nothing).
        """
        model = self.model_axes[k]
        zk = model.shape[0]
        out = np.full(self.n_zones, np.nan)
        dirs = frame.direction
        if dirs is self._same[k] or (dirs.shape == model.shape and np.array_equal(dirs, model)):
            self._same[k] = dirs  # the layout's array: the next frame's is the same object
            out[:zk] = frame.distance
            if not self._patched[k]:
                return out, None
            self._patched[k] = False
            axes = self.memory.axes[k].copy()
            axes[:zk] = model
            return out, axes
        self._patched[k] = True
        axes = self.memory.axes[k].copy()
        norm = np.linalg.norm(dirs, axis=1)
        has = np.flatnonzero(norm > 0.5)
        u = dirs[has] / norm[has, None]
        zone = np.argmax(u @ model.T, axis=1)
        d = np.where(frame.valid[has], frame.distance[has], np.nan)
        # the nearest return of a zone written last (a failed one first, then far to near)
        order = np.lexsort((-np.nan_to_num(d, nan=0.0, posinf=1e9), ~np.isnan(d)))
        out[zone[order]] = d[order]
        axes[zone[order]] = u[order]
        return out, axes

    def rounds(self, t0: float) -> list[_Round]:
        """The queued frames as batches for the memory, the oldest first; empties the queue.

        Args:
            t0: the controller clock's origin on the node's clock [s] (sample times are the
                stamps minus it).
        """
        depth = max((len(q) for q in self.pending), default=0)
        out: list[_Round] = []
        for r in range(depth):
            frame = np.full(self.n, -1, np.int64)  # -1: no frame of this sensor in the batch
            sample_t = np.zeros(self.n)
            zones = np.full((self.n, self.n_zones), np.nan)
            axes: list[tuple[int, np.ndarray]] = []
            for k, q in enumerate(self.pending):
                lag = depth - len(q)  # the newest frames of every sensor in the last batch
                if r < lag:
                    continue
                counter, f = q[r - lag]
                frame[k], sample_t[k] = counter, f.stamp - t0
                zones[k], ax = self.zones_of(k, f)
                if ax is not None:
                    axes.append((k, ax))
                self.taken += 1
            out.append(_Round(ZoneFrames(frame, sample_t, zones), axes))
        for q in self.pending:
            q.clear()
        return out

    def apply(self, rnd: _Round) -> ZoneFrames:
        """Write a batch's zone axes into the memory; its frames, for the next update."""
        for k, ax in rnd.axes:
            self.memory.axes[k] = ax
        return rnd.frames

    def reset(self) -> None:
        """Forget the memory and the queue."""
        self.memory.reset()
        for q in self.pending:
            q.clear()
