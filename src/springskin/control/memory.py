r"""A short-term memory of what the skin has seen: zone returns kept as points in the world.

Time-of-flight sensors report per zone, a few tens of times a second, some milliseconds late,
and their cones leave blind sectors between them: an obstacle seen at 0.4 m can drop out of
every cone at 0.2 m, its springs relax and the path drives the robot into it. The memory keeps
what was seen where it was seen, so the springs can act on it after the cones have lost it
(:mod:`springskin.whole_body` turns the points into springs on the robot's whole geometry).

Placing. A zone return of frame j of sensor k, distance :math:`d_z` along the zone's axis
:math:`a_z` (in the sensor frame), becomes the world point

.. math::

    p = s_k(t_{kj}) + d_z\, B_k(t_{kj})^\top a_z

with the sensor's position :math:`s_k` and frame :math:`B_k` (rows x, y, z; z the outward
normal, x level: :func:`sensor_basis`) *at the frame's sample time* :math:`t_{kj}`, not at its
arrival: the memory keeps a ring of the last ``history`` sensor poses, one per update, and
interpolates linearly between the two that bracket :math:`t_{kj}` (exact when the sample time
is an update time, as in the simulator). A standing obstacle is placed where it stands, whatever
the latency and however the robot moved meanwhile. A frame older than the ring is dropped.

Forgetting. A point is removed

- when a later ray passes through it: it lies within a zone's *clearing cone* (the cone
  inscribed in the zone, half-angle ``clear_angle``) nearer than that zone's distance minus
  ``clear_margin`` (a no-target zone, ``inf``, clears up to the free distance its frame
  reports, :attr:`ZoneFrames.free`, at most the sensor's reach; when the frame does not say,
  up to ``empty_reach``, the sensor's reach unless its returns are self-masked; a failed
  zone, ``NaN``, clears nothing);
- after ``retention_s`` without being seen again;
- when the memory is full and a new point needs its slot (the oldest goes first).

A new return within ``merge_radius`` of a point refreshes that point (position, time) instead
of adding one, so a standing surface seen frame after frame occupies a bounded set of slots.
Every array is allocated once; an update allocates nothing.

Uncertainty and moving obstacles (conservative by design). A zone reports the nearest surface
anywhere in its cone, not on its axis: the point carries the radius :math:`d_z \sin\beta_z`
(``spread``, the half-angle of the cone circumscribing the zone), the farthest the surface
point can lie from the axis point. An obstacle may move after it was seen: the point's radius
grows with its age at ``obstacle_speed`` (an assumed bound on obstacle speeds [m/s]), up to
``inflate_max``; a moving obstacle leaves behind points that the next rays through them clear,
and those no ray reaches expire after ``retention_s``. The springs see
:math:`d = \lVert p - p_o\rVert - \rho`, the radius :math:`\rho` subtracted.

Approaching obstacles (``speed_max > 0``; off by default). Every ``speed_window_s`` each
sensor's frame is compared with its reference frame, the one taken a window before: a return
that lies in the space the reference saw free (within a reference zone's clearing cone, or
its own zone's circumscribing cone, nearer than that zone's distance) by more than the band
``speed_band + speed_band_rel * d`` came nearer than anything there was, at the closing speed
:math:`c = e / (t_{kj} - t_{ref})` of its depth :math:`e` (at most ``speed_max``). Both frames
are placed with their own sensor poses, so the sensor's own motion is not counted, and a
standing surface, which the reference's rays would have met, gives none. A point so seen
(and every point within ``track_radius`` of it, the same obstacle; and a later return within
``track_radius`` of such a point) grows with its age at :math:`\max(c,` ``approach_speed``
:math:`)`, up to ``approach_max``, instead of ``obstacle_speed``; a refreshed point keeps its
rate. A standing point's rate is 0: its radius is exactly as without the tracking.

Self-returns are not remembered because the sensing system's self-mask already discards the
zones the robot's own geometry explains. They arrive as no-target zones, yet their rays
stopped at the robot's own link: such a zone must not clear what lies behind that link. The
mask knows how far that is (the zone's expected self-distance, from the robot model at the
frame's pose), so the frame says it: :attr:`ZoneFrames.free` is that distance less the mask's
tolerance for a masked zone and ``inf`` for a zone that saw nothing within reach, and a
no-target zone clears up to it. Without it (a driver that reports zones only) a self-masked
sensor has ``empty_reach = 0``
(:meth:`springskin.sensing.system.ToFSensors.memory_geometry`): its no-target zones clear
nothing, its finite returns clear up to their distance. That conservative rule kept a moving
obstacle's trail for the whole retention wherever the rays behind it met nothing (an obstacle
in the air, or one that passed in front of open space): the trail held the robot off its
path after the obstacle had gone (docs/memory.md, "The trail of a moving obstacle").

Two backends with the same numbers: :meth:`SkinMemory._update_numpy` (vectorized over the
points, the reference) and the compiled kernel :func:`springskin.control._memory_kernel.update`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from springskin._jit import jit_enabled
from springskin.control.frames import sensor_axes
from springskin.errors import InvalidParameter

__all__ = ["MemoryParams", "SkinMemory", "ZoneFrames", "sensor_basis"]

#: Two times closer than this [s] are the same time (pose lookup).
TIME_TOL = 1e-9


@dataclass(frozen=True)
class MemoryParams:
    """The memory's parameters.

    Attributes:
        retention_s: a point not seen again for this long is forgotten [s].
        capacity: the most points kept (the oldest is replaced when full).
        merge_radius: a return this close to a point refreshes it [m].
        clear_margin: a ray clears a point only if it reached this much beyond it [m].
        obstacle_speed: assumed bound on obstacle speeds: a point's radius grows by this
            times its age [m/s].
        inflate_max: the largest growth of a point's radius with age [m].
        history: how many sensor poses (one per update) are kept for placing late frames.
        spread: give each point the radius of its zone's cone at its distance (False: 0).
        speed_max: the fastest closing speed a zone's returns are credited with [m/s]; 0
            (the default) switches the tracking of approaching obstacles off: on, it costs
            case 5 its goal (docs/memory.md, "Moving obstacles").
        speed_window_s: the time between the two frames of a sensor whose returns give its
            zones' closing speeds [s] (0.2 s: three frames of the 8x8 zones at 15 Hz).
        speed_band: a return counts as an approach only when it lies this much inside the
            space the earlier frame saw free, plus ``speed_band_rel`` times its distance [m]
            (3 cm + 3 %: about three standard deviations of the difference of two VL53L5CX
            frames, sigma 5 mm + 1 % each, at 0.5 to 1 m).
        speed_band_rel: the band's growth with the return's distance [m/m].
        approach_speed: the slowest a point seen approaching is assumed to move: its radius
            grows with its age at its zone's closing speed, at least this [m/s] (0.3 m/s, the
            walking people of case 2).
        approach_max: the largest growth of an approaching point's radius [m] (0.6 m: case 2's
            person walks unseen for about 2 s at 0.3 m/s).
        track_radius: the points within this of a return seen approaching, and the later
            returns within it of such a return, are taken as the same moving obstacle [m]
            (0.3 m: about a person's width, 0.4 m in case 2).
    """

    retention_s: float = 3.0
    capacity: int = 512
    merge_radius: float = 0.02
    clear_margin: float = 0.02
    obstacle_speed: float = 0.0
    inflate_max: float = 0.1
    history: int = 256
    spread: bool = False
    speed_max: float = 0.0
    speed_window_s: float = 0.2
    speed_band: float = 0.03
    speed_band_rel: float = 0.03
    approach_speed: float = 0.3
    approach_max: float = 0.6
    track_radius: float = 0.3

    def __post_init__(self) -> None:
        for name in (
            "retention_s",
            "merge_radius",
            "clear_margin",
            "obstacle_speed",
            "speed_max",
            "speed_window_s",
            "speed_band",
            "speed_band_rel",
            "approach_speed",
            "approach_max",
            "track_radius",
        ):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise InvalidParameter(f"memory.{name}", f"a finite number >= 0, got {v!r}")
        if not (isinstance(self.inflate_max, int | float) and self.inflate_max >= 0):
            raise InvalidParameter("memory.inflate_max", f"a number >= 0, got {self.inflate_max!r}")
        for name in ("capacity", "history"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 2:
                raise InvalidParameter(f"memory.{name}", f"an integer >= 2, got {v!r}")


@dataclass(slots=True)
class ZoneFrames:
    """The newest delivered frame of each zone sensor, as a driver reports it.

    Attributes:
        frame: (N,) int64 frame counter of each sensor's newest frame (-1: none yet); the
            memory takes a frame once, when its counter changes.
        sample_t: (N,) the time the frame sampled the scene [s] (its arrival minus its
            latency).
        zones: (N, Z) zone distances [m] along the zone axes: ``inf`` nothing seen within
            range, ``NaN`` a failed zone (or a zone the sensor does not have).
        free: (N, Z) for a zone that reads ``inf``, how far its rays are known to have passed
            through free space [m]: ``inf`` for a zone that saw nothing within the sensor's
            reach, the expected self-distance (less the mask's tolerance) for a zone the
            self-mask discarded (its rays stopped at the robot's own link), 0 when nothing is
            known. The memory's no-target zones clear up to it (at most the reach); None
            (a driver that does not say): up to the memory's ``empty_reach``.
    """

    frame: np.ndarray
    sample_t: np.ndarray
    zones: np.ndarray
    free: np.ndarray | None = None


def sensor_basis(normal: np.ndarray) -> np.ndarray:
    """(3, 3) rows x, y, z of a sensor frame: z the unit normal, x level when possible.

    The convention of the simulated sensors (:func:`springskin.sensing.system.sensor_frame`):
    x = up x z with up the world z, or the world x for a normal within 8° of vertical.
    """
    n = [float(v) for v in normal]
    return np.array(sensor_axes(n[0], n[1], n[2])).reshape(3, 3)


class SkinMemory:
    """Remembered zone returns of N zone sensors, as world points.

    Args:
        zone_axes: (N, Z, 3) unit zone axes in each sensor's frame (rows past a sensor's own
            zone count: anything, their zones are NaN).
        clear_angle: (N, Z) half-angle of the cone inscribed in each zone [rad].
        spread: (N, Z) half-angle of the cone circumscribing each zone [rad].
        reach: (N,) how far each sensor sees [m]: returns beyond it are not remembered.
        params: the :class:`MemoryParams`; defaults when None.
        empty_reach: (N,) how far a no-target zone clears [m]; ``reach`` when None.
        jit: the compiled kernel; None: when :func:`springskin._jit.jit_enabled`.

    Raises:
        InvalidParameter: arrays of the wrong shape, or a bad parameter.
    """

    def __init__(
        self,
        zone_axes: np.ndarray,
        clear_angle: np.ndarray,
        spread: np.ndarray,
        reach: np.ndarray,
        params: MemoryParams | None = None,
        *,
        empty_reach: np.ndarray | None = None,
        jit: bool | None = None,
    ) -> None:
        axes = np.ascontiguousarray(zone_axes, dtype=float)
        if axes.ndim != 3 or axes.shape[2] != 3:
            raise InvalidParameter("zone_axes", f"shape (N, Z, 3), got {axes.shape}")
        n, z = axes.shape[:2]
        clear = np.ascontiguousarray(clear_angle, dtype=float)
        spr = np.ascontiguousarray(spread, dtype=float)
        rch = np.ascontiguousarray(reach, dtype=float)
        empty = rch.copy() if empty_reach is None else np.array(empty_reach, dtype=float)
        for name, arr, shape in (
            ("clear_angle", clear, (n, z)),
            ("spread", spr, (n, z)),
            ("reach", rch, (n,)),
            ("empty_reach", empty, (n,)),
        ):
            if arr.shape != shape:
                raise InvalidParameter(name, f"shape {shape}, got {arr.shape}")
        self.params = MemoryParams() if params is None else params
        if not isinstance(self.params, MemoryParams):
            raise InvalidParameter("params", f"a MemoryParams, got {type(params).__name__}")
        self.n, self.n_zones = n, z
        self.axes, self.reach, self.empty_reach = axes, rch, empty
        self.cos_clear = np.cos(clear)
        self.sin_spread = np.sin(spr) if self.params.spread else np.zeros_like(spr)
        self.cos_spread = np.cos(spr)
        p = self.params
        self._fpar = np.array(
            [
                p.retention_s, p.merge_radius, p.clear_margin, p.obstacle_speed, p.inflate_max,
                p.speed_max, p.speed_window_s, p.speed_band, p.speed_band_rel, p.approach_speed,
                p.track_radius,
            ]
        )  # fmt: skip
        c, h = p.capacity, p.history
        self.pos = np.zeros((c, 3))
        self.seen_t = np.zeros(c)
        self.radius = np.zeros(c)  # the spread radius of the return
        self.alive = np.zeros(c, np.bool_)
        #: how fast each point's radius grows with its age [m/s]: its zone's closing speed
        #: (at least ``approach_speed``) when it was seen approaching, else 0
        self.rate = np.zeros(c)
        #: whether a point's own zone saw it approaching (points within ``track_radius`` of
        #: such a point, and the returns near it, approach too: one moving obstacle)
        self.direct = np.zeros(c, np.bool_)
        # each sensor's reference frame for the closing speeds: sample time, pose, zones
        self.ref_t = np.full(n, -np.inf)
        self.ref_pos = np.zeros((n, 3))
        self.ref_nrm = np.zeros((n, 3))
        self.ref_d = np.full((n, z), np.nan)
        #: (N, Z) each zone's closing speed from its sensor's last two reference frames [m/s]
        self.speed = np.zeros((n, z))
        self.hist_t = np.zeros(h)
        self.hist_pos = np.zeros((h, n, 3))
        self.hist_nrm = np.zeros((h, n, 3))
        self._ipar = np.zeros(2, np.int64)  # [head, count] of the pose ring
        self.last_frame = np.full(n, -1, np.int64)
        #: ``[obstacle_speed, inflate_max, approach_max]``: how a point's radius grows with age
        self.grow = np.array([p.obstacle_speed, p.inflate_max, p.approach_max])
        #: (N, Z) how far each no-target zone of the frame being taken clears [m]: its frame's
        #: ``free`` (at most the reach), else ``empty_reach``
        self._free = np.repeat(self.empty_reach[:, None], z, axis=1)
        self.jit = jit_enabled() if jit is None else bool(jit)
        if self.jit:
            from springskin.control import _memory_kernel

            self._kernel = _memory_kernel.update
            self._update = self._update_kernel
        else:
            self._update = self._update_numpy
        self.reset()

    def __repr__(self) -> str:
        p = self.params
        return (
            f"SkinMemory(N={self.n}, Z={self.n_zones}, retention_s={p.retention_s:g}, "
            f"capacity={p.capacity}, merge_radius={p.merge_radius:g}, "
            f"obstacle_speed={p.obstacle_speed:g}, jit={self.jit})"
        )

    def reset(self) -> None:
        """Forget every point, pose and frame."""
        self.alive[:] = False
        self.seen_t[:] = -np.inf
        self.rate[:] = 0.0
        self.direct[:] = False
        self._ipar[:] = (-1, 0)
        self.last_frame[:] = -1
        self.ref_t[:] = -np.inf
        self.ref_d[:] = np.nan
        self.speed[:] = 0.0

    @property
    def count(self) -> int:
        """How many points are remembered."""
        return int(np.count_nonzero(self.alive))

    def update(
        self,
        t: float,
        sensor_pos: np.ndarray,
        sensor_normal: np.ndarray,
        frames: ZoneFrames | None,
    ) -> None:
        """Record the sensor poses at t, take the new frames, forget expired points.

        Args:
            t: time [s], not decreasing between calls.
            sensor_pos: (N, 3) sensor positions at t [m].
            sensor_normal: (N, 3) outward normals at t.
            frames: the newest frame of each sensor (None: no zone data this tick).

        Raises:
            InvalidParameter: arrays of the wrong shape.
        """
        n = self.n
        if sensor_pos.shape != (n, 3) or sensor_normal.shape != (n, 3):
            raise InvalidParameter(
                "sensor_pos, sensor_normal",
                f"shapes ({n}, 3), got {sensor_pos.shape} and {sensor_normal.shape}",
            )
        free = self._free
        if frames is None:
            frame, sample_t, zones = self.last_frame, np.zeros(n), np.zeros((n, self.n_zones))
        else:
            frame, sample_t, zones = frames.frame, frames.sample_t, frames.zones
            if frame.shape != (n,) or sample_t.shape != (n,) or zones.shape != (n, self.n_zones):
                raise InvalidParameter(
                    "frames",
                    f"frame ({n},), sample_t ({n},), zones ({n}, {self.n_zones}); got "
                    f"{frame.shape}, {sample_t.shape}, {zones.shape}",
                )
            if frames.free is None:
                free[:] = self.empty_reach[:, None]
            elif np.shape(frames.free) != (n, self.n_zones):
                raise InvalidParameter(
                    "frames.free", f"shape ({n}, {self.n_zones}), got {np.shape(frames.free)}"
                )
            else:  # a NaN says nothing: clears nothing
                np.minimum(np.nan_to_num(frames.free, nan=0.0), self.reach[:, None], out=free)
        self._update(float(t), sensor_pos, sensor_normal, frame, sample_t, zones)

    def points(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The remembered points and their radii at time t.

        Returns:
            ``(pos, radius)``: (M, 3) [m] and (M,) [m], the spread radius plus the growth
            with age: the larger of ``min(obstacle_speed * age, inflate_max)`` and, for a point
            seen approaching, ``min(rate * age, approach_max)`` (age ``t - seen``).
        """
        idx = np.flatnonzero(self.alive)
        p = self.params
        age = np.maximum(t - self.seen_t[idx], 0.0)
        grow = np.minimum(p.obstacle_speed * age, p.inflate_max)
        grow = np.maximum(grow, np.minimum(self.rate[idx] * age, p.approach_max))
        return self.pos[idx], self.radius[idx] + grow

    # -- the two backends --------------------------------------------------------------------
    def _update_kernel(self, t, pos, nrm, frame, sample_t, zones) -> None:
        self._kernel(
            t,
            np.ascontiguousarray(pos, dtype=float),
            np.ascontiguousarray(nrm, dtype=float),
            np.ascontiguousarray(frame, dtype=np.int64),
            np.ascontiguousarray(sample_t, dtype=float),
            np.ascontiguousarray(zones, dtype=float),
            self.axes,
            self.cos_clear,
            self.cos_spread,
            self.sin_spread,
            self.reach,
            self.empty_reach,
            self._free,
            self._fpar,
            self._ipar,
            self.last_frame,
            self.hist_t,
            self.hist_pos,
            self.hist_nrm,
            self.pos,
            self.seen_t,
            self.radius,
            self.alive,
            self.rate,
            self.direct,
            self.ref_t,
            self.ref_pos,
            self.ref_nrm,
            self.ref_d,
            self.speed,
        )

    def _pose_at(self, k: int, ts: float) -> tuple[np.ndarray, np.ndarray] | None:
        """Sensor k's position and normal at time ts from the pose ring (None: too old)."""
        head, count = int(self._ipar[0]), int(self._ipar[1])
        h = self.hist_t.shape[0]
        newer = -1
        for back in range(count):
            i = (head - back) % h
            ti = self.hist_t[i]
            if ti <= ts + TIME_TOL:
                if newer < 0 or ts - ti <= TIME_TOL:
                    return self.hist_pos[i, k], self.hist_nrm[i, k]
                w = (ts - ti) / (self.hist_t[newer] - ti)
                p = self.hist_pos[i, k] + w * (self.hist_pos[newer, k] - self.hist_pos[i, k])
                nv = self.hist_nrm[i, k] + w * (self.hist_nrm[newer, k] - self.hist_nrm[i, k])
                return p, nv
            newer = i
        return None

    def _closing_speeds(self, k: int, ts: float, s: np.ndarray, nv: np.ndarray, dirs, dz) -> None:
        """Sensor k's zones' closing speeds against its reference frame (numpy reference).

        Once ``speed_window_s`` has passed since the reference frame, each zone's return of
        this frame is compared with the space the reference frame saw free: the reference's
        zones whose clearing cones hold it, each free up to its distance (as when clearing).
        A return that far inside by more than the band came nearer than anything there was:
        the zone's closing speed is that depth over the time between the frames (at most
        ``speed_max``); any other return's is zero. The frame becomes the new reference.
        """
        fp = self._fpar
        smax, window, band0, band1 = fp[5], fp[6], fp[7], fp[8]
        rt = self.ref_t[k]
        el = ts - rt
        if rt > -np.inf and el < window - TIME_TOL:
            return  # the speeds of the last window hold
        speed = self.speed[k]
        speed[:] = 0.0
        if rt > -np.inf and el > 0.0:
            reach = self.reach[k]
            ok = dz <= reach  # finite and within the reach: a point
            rdirs = self.axes[k] @ sensor_basis(self.ref_nrm[k])
            rd = self.ref_d[k]
            upto = np.where(rd < np.inf, np.minimum(rd, reach), self.empty_reach[k])
            upto = np.where(rd == rd, upto, -np.inf)  # a failed zone saw nothing free
            p = s + np.where(ok, dz, 0.0)[:, None] * dirs
            rel = p - self.ref_pos[k]
            dist = np.sqrt(np.einsum("ij,ij->i", rel, rel))
            ok &= dist > 0.0
            cos = (rel @ rdirs.T) / np.where(ok, dist, 1.0)[:, None]
            within = cos >= self.cos_clear[k][None, :]
            # its own zone: anywhere within the cone circumscribing it
            own = np.arange(self.n_zones)
            within[own, own] |= cos[own, own] >= self.cos_spread[k]
            depth = np.where(within, upto[None, :] - dist[:, None], -np.inf)
            e = depth.max(axis=1)
            hit = ok & (e > band0 + band1 * np.where(ok, dz, 0.0))
            speed[hit] = np.minimum(e[hit] / el, smax)
        self.ref_t[k] = ts
        self.ref_pos[k] = s
        self.ref_nrm[k] = nv
        self.ref_d[k] = dz

    def _update_numpy(self, t, pos, nrm, frame, sample_t, zones) -> None:
        """:meth:`update` in numpy, vectorized over the points (the kernel's reference)."""
        retention, merge, margin = self._fpar[0], self._fpar[1], self._fpar[2]
        track, floor, track2 = self._fpar[5] > 0.0, self._fpar[9], self._fpar[10] ** 2
        h = self.hist_t.shape[0]
        head = (int(self._ipar[0]) + 1) % h
        self._ipar[0] = head
        self._ipar[1] = min(int(self._ipar[1]) + 1, h)
        self.hist_t[head] = t
        self.hist_pos[head] = pos
        self.hist_nrm[head] = nrm
        P, alive = self.pos, self.alive
        for k in range(self.n):
            f = int(frame[k])
            if f < 0 or f == self.last_frame[k]:
                continue
            self.last_frame[k] = f
            ts = float(sample_t[k])
            pose = self._pose_at(k, ts)
            if pose is None:
                continue
            s, nv = pose
            dirs = self.axes[k] @ sensor_basis(nv)  # (Z, 3) world zone axes
            dz = zones[k]
            if track:
                self._closing_speeds(k, ts, s, nv, dirs, dz)
            # clear: every point a zone's rays passed through
            rel = P - s
            dist = np.sqrt(np.einsum("ij,ij->i", rel, rel))
            for z in range(self.n_zones):
                d = dz[z]
                if d != d:
                    continue
                upto = (min(d, self.reach[k]) if d < np.inf else self._free[k, z]) - margin
                inside = alive & (dist < upto) & (dist > 0.0)
                if inside.any():
                    cos = (rel[inside] @ dirs[z]) / dist[inside]
                    idx = np.flatnonzero(inside)[cos >= self.cos_clear[k, z]]
                    alive[idx] = False
            # add or refresh
            for z in range(self.n_zones):
                d = dz[z]
                if not (d < np.inf):  # NaN or inf: no point
                    continue
                if d > self.reach[k]:  # beyond the sensor's reach: seen free, not kept
                    continue
                p = s + d * dirs[z]
                gap = np.where(alive, np.sum((P - p) ** 2, axis=1), np.inf)
                i = int(np.argmin(gap))
                within = gap <= track2
                ahead = within & self.direct
                near = float(self.rate[ahead].max()) if ahead.any() else 0.0
                own = float(self.speed[k, z])
                c = own if own > 0.0 else near
                if gap[i] > merge * merge:
                    free = np.flatnonzero(~alive)
                    i = int(free[0]) if free.size else int(np.argmin(self.seen_t))
                    origin = own > 0.0
                else:  # a refreshed point stays approaching
                    c = max(c, float(self.rate[i]))
                    origin = own > 0.0 or bool(self.direct[i])
                if own > 0.0:  # the points around a return seen approaching: one obstacle
                    self.rate[within] = np.maximum(self.rate[within], max(own, floor))
                P[i] = p
                self.seen_t[i] = ts
                self.radius[i] = d * self.sin_spread[k, z]
                self.rate[i] = max(c, floor) if c > 0.0 else 0.0
                self.direct[i] = origin
                alive[i] = True
        alive &= (t - self.seen_t) <= retention
