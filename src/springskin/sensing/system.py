r"""The sensor system the simulator reads every tick: ideal or time-of-flight, with time.

One interface for every sensor model: :func:`make_sensor_system` builds it from a scenario's
``[sensor_model]`` section, and ``read(data, positions, normals, t)`` returns a
:class:`SensorReading` (distance, direction, valid, age) for the controller.

- ``kind = "ideal"``: :class:`IdealSensors`, today's :class:`~.proximity.ProximitySensors`
  unchanged (the exact nearest point in a cone, every tick), with age 0.
- a time-of-flight kind (:data:`~.tof.TOF_KINDS`): :class:`ToFSensors`. Sensor k ranges in
  frames :math:`j = 0, 1, \dots` starting at times :math:`t_{kj}` on its own clock, from a
  phase :math:`\phi_k` drawn uniformly in one period from the seed; its frames reach the
  controller after the bus has read them (:mod:`.schedule`: the table of delivered frames,
  their sample times and delays). At the first tick at or after :math:`t_{kj}` a delivered
  frame samples the scene: every zone casts its rays (:mod:`._raycast`), its distance is the
  nearest hit (see :mod:`.tof` for failures, bias, noise and the minimum range); the frame's
  reading is the nearest valid zone. It is handed to the controller at the first tick at
  least its delay after it sampled (``latency`` with a free bus). Between frames the
  controller sees the held reading and its *age* (time since its scene was sampled); a
  reading older than the timeout, or none yet, fails (``valid`` False, distance NaN). The
  direction is the held zone's axis in the sensor's *current* pose (a real driver reports a
  zone index; the host maps it with the pose it knows now).
- groups (``[[sensor_model.group]]``): sensors picked by link or name get their own kind and
  overrides; :class:`MixedSensors` reads each part and assembles the result.

Self-hits and the self-mask. Time-of-flight rays hit whatever is in their way, the robot's own
links included, whatever ``self_sensing`` says (that switch belongs to the ideal model). With
``self_mask`` (on by default) a zone is discarded when the robot's own geometry at the current
pose explains its return: its measured distance is at least the distance the zone's rays have
to the robot's own geoms minus ``mask_tol``. This is the pose-dependent mask a real skin
calibrates from its robot model (expected self-distance per zone and pose); here it is
computed from the same rays cast against the robot's geoms alone. The floor is not seen (as in
the ideal model; a real skin masks the ground plane the same way).

The compiled path (:func:`._raycast.tof_tick`, one call per tick) and the reference
(:meth:`ToFSensors._tick_numpy`, MuJoCo's own ``mju_rayGeom`` per ray and geom, and numpy)
give the same readings: same rays, same hash-based random numbers, same schedule.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from springskin._jit import jit_enabled
from springskin.control.frames import sensor_axes, zone_rays
from springskin.control.memory import ZoneFrames
from springskin.errors import SpringskinError
from springskin.sensing.geometry import PRIMITIVE_TYPES
from springskin.sensing.proximity import ProximitySensors
from springskin.sensing.schedule import RollingSchedule, max_delay
from springskin.sensing.tof import SENSOR_KINDS, TOF_KINDS, ToFSpec, tof_spec

__all__ = [
    "IdealSensors",
    "MixedSensors",
    "SensorReading",
    "ToFSensors",
    "make_sensor_system",
    "sensor_frame",
    "zone_cones",
    "zone_geometry",
    "zone_rays",
    "RAY_OFFSET",
]

#: Rays start this far out along the sensor's normal [m] (the surface it sits on is not hit);
#: distances are counted from the sensor point.
RAY_OFFSET = 1e-6
_M64 = (1 << 64) - 1


@dataclass(slots=True)
class SensorReading:
    """One tick of readings of N sensors, as the controller sees them.

    Attributes:
        distance: (N,) [m]; inf where nothing is seen, NaN where the reading failed.
        direction: (N, 3) unit vector towards the obstacle (zeros where none).
        valid: (N,) False where the reading failed (dropout, timeout, no reading yet).
        age: (N,) time since the held reading's scene was sampled [s] (0 for ideal sensors,
            inf before a sensor's first reading).
        geom: (N,) the geom seen (ideal sensors only, as :class:`~.proximity.Readings`;
            None for time-of-flight sensors, which report distances, not geoms).
        point: (N, 3) the exact nearest obstacle point (ideal sensors only; None otherwise).
    """

    distance: np.ndarray
    direction: np.ndarray
    valid: np.ndarray
    age: np.ndarray
    geom: np.ndarray | None = None
    point: np.ndarray | None = None


class IdealSensors:
    """Today's ideal sensors behind the time-aware interface (age 0, every tick).

    Args:
        sensors: the :class:`~.proximity.ProximitySensors` to read.
    """

    kind = "ideal"

    def __init__(self, sensors: ProximitySensors) -> None:
        self.sensors = sensors
        self.n_zones = 0
        self._age = np.zeros(0)

    def __repr__(self) -> str:
        return f"IdealSensors({self.sensors!r})"

    def reset(self) -> None:
        """Restart the noise and dropout generator."""
        self.sensors.reset()

    def read(
        self, data: mujoco.MjData, positions: np.ndarray, normals: np.ndarray, t: float = 0.0
    ) -> SensorReading:
        """Read every sensor (see :meth:`.ProximitySensors.read`); ``t`` is not used."""
        r = self.sensors.read(data, positions, normals)
        n = r.distance.shape[0]
        if self._age.shape[0] != n:
            self._age = np.zeros(n)
            self._age.flags.writeable = False
        return SensorReading(r.distance, r.direction, r.valid, self._age, r.geom, r.point)

    def zone_distances(self) -> np.ndarray | None:
        """Ideal sensors have no zones."""
        return None

    def zone_frames(self) -> ZoneFrames | None:
        """Ideal sensors have no zone frames (the memory has nothing to take)."""
        return None

    def memory_geometry(self) -> None:
        """Ideal sensors have no zones."""
        return None


def zone_geometry(spec: ToFSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Each zone's axis and the half-angles of the cones inscribed in it and around it.

    A zone is a cell of the tangent-plane grid of :func:`zone_rays` (cut by the circle of a
    circular field of view). Its boundary is sampled densely; the inscribed half-angle
    (``clear_angle``) is the smallest angle between the zone's axis and the boundary, the
    circumscribing one (``spread``) the largest.

    Returns:
        (Z, 3) unit zone axes (sensor frame), (Z,) clear_angle [rad], (Z,) spread [rad].
    """
    rows, cols = spec.zones
    half = math.tan(math.radians(spec.fov_deg) / 2.0)
    _, _, axes = zone_rays(spec)
    u = np.linspace(0.0, 1.0, 65)
    clear, spread = np.zeros(rows * cols), np.zeros(rows * cols)
    for i in range(rows):
        for j in range(cols):
            x0, x1 = -half + j * 2 * half / cols, -half + (j + 1) * 2 * half / cols
            y0, y1 = -half + i * 2 * half / rows, -half + (i + 1) * 2 * half / rows
            xs = np.concatenate([x0 + (x1 - x0) * u, np.full(65, x1), x1 - (x1 - x0) * u,
                                 np.full(65, x0)])  # fmt: skip
            ys = np.concatenate([np.full(65, y0), y0 + (y1 - y0) * u, np.full(65, y1),
                                 y1 - (y1 - y0) * u])  # fmt: skip
            if spec.circular:
                r = np.hypot(xs, ys)
                scale = np.where(r > half, half / np.maximum(r, 1e-300), 1.0)
                xs, ys = xs * scale, ys * scale
            b = np.column_stack([xs, ys, np.ones_like(xs)])
            b /= np.linalg.norm(b, axis=1, keepdims=True)
            ang = np.arccos(np.clip(b @ axes[i * cols + j], -1.0, 1.0))
            clear[i * cols + j], spread[i * cols + j] = ang.min(), ang.max()
    return axes, clear, spread


def zone_cones(
    positions: np.ndarray, normals: np.ndarray, spec: ToFSpec, length: float
) -> np.ndarray:
    """Line segments that draw every sensor's zones: the zone grid's edges out to ``length``.

    For each sensor the rays along the corners of every zone (the grid lines of the field of
    view, or for a cone its rim at 16 points) from the sensor point to ``length`` [m], and the
    grid (or rim) at that distance.

    Args:
        positions: (N, 3) sensor positions [m].
        normals: (N, 3) outward normals.
        spec: the sensor model.
        length: how far the cones are drawn [m].

    Returns:
        (S, 2, 3) segments [m].
    """
    rows, cols = spec.zones
    half = math.tan(math.radians(spec.fov_deg) / 2.0)
    if spec.circular:
        a = np.linspace(0.0, 2 * math.pi, 17)
        rim = np.column_stack([half * np.cos(a), half * np.sin(a), np.ones_like(a)])
        corners = rim[:-1:4]
        loops = [rim]
    else:
        xs = np.linspace(-half, half, cols + 1)
        ys = np.linspace(-half, half, rows + 1)
        corners = np.array([(x, y, 1.0) for x in xs for y in ys])
        loops = [np.array([(x, y, 1.0) for y in ys]) for x in xs]
        loops += [np.array([(x, y, 1.0) for x in xs]) for y in ys]
    segs = []
    for p, n in zip(np.asarray(positions, float), np.asarray(normals, float), strict=True):
        basis = sensor_frame(n)
        far = corners / np.linalg.norm(corners, axis=1, keepdims=True) * length
        for c in far @ basis:
            segs.append((p, p + c))
        for loop in loops:
            pts = p + (loop / np.linalg.norm(loop, axis=1, keepdims=True) * length) @ basis
            segs.extend(zip(pts[:-1], pts[1:], strict=True))
    return np.array(segs, float).reshape(-1, 2, 3)


def _hash_uniform(seed: int, sensor: int, frame: int, slot: int) -> float:
    """:func:`._raycast.hash_uniform` in Python integers (the reference)."""
    prime, m = 0x100000001B3, _M64
    key = (seed * prime) & m
    key = ((key ^ sensor) * prime) & m
    key = ((key ^ frame) * prime) & m
    key = ((key ^ slot) + 0x9E3779B97F4A7C15) & m
    z = ((key ^ (key >> 30)) * 0xBF58476D1CE4E5B9) & m
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & m
    z ^= z >> 31
    return float((z >> 11) + 1) * (1.0 / 9007199254740992.0)


def sensor_frame(n: np.ndarray) -> np.ndarray:
    """(3, 3) rows x, y, z of a sensor frame (:func:`springskin.control.frames.sensor_axes`)."""
    v = [float(c) for c in n]
    return np.array(sensor_axes(v[0], v[1], v[2])).reshape(3, 3)


class ToFSensors:
    """N time-of-flight sensors of one model, simulated by ray casting.

    Args:
        model: the compiled MuJoCo model.
        seen_geoms: (G,) ids of the geoms the rays can hit (primitives only).
        own_geoms: ids among them that belong to the robot carrying the sensors (for the
            self-mask and to tell self-hits apart).
        spec: the sensor model.
        n_sensors: N.
        reach: the longest distance the rays go [m] (at most ``spec.range``; the skin's
            range, when shorter, saves work).
        seed: seed of the phase offsets, the clocks, noise and dropout.
        jit: the compiled kernel; False: the reference; None: when
            :func:`springskin._jit.jit_enabled`.

    Raises:
        SpringskinError: a geom that is no primitive, or bad sizes.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        seen_geoms: np.ndarray,
        own_geoms: Sequence[int],
        spec: ToFSpec,
        n_sensors: int,
        *,
        reach: float | None = None,
        seed: int = 0,
        jit: bool | None = None,
    ) -> None:
        ids = np.asarray(seen_geoms, np.int64)
        for g in ids:
            if int(model.geom_type[g]) not in PRIMITIVE_TYPES:
                name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(g))
                raise SpringskinError(
                    f"sensor_model.kind = {spec.kind!r}: geom {int(g)} ({name!r}) is a "
                    f"{mujoco.mjtGeom(int(model.geom_type[g])).name}; time-of-flight rays are "
                    "cast against primitives only (plane, sphere, capsule, ellipsoid, "
                    "cylinder, box)"
                )
        if n_sensors < 0:
            raise SpringskinError(f"n_sensors: expected >= 0, got {n_sensors}")
        self.model = model
        self.spec = spec
        self.kind = spec.kind
        self.n = int(n_sensors)
        self.seed = int(seed)
        self.reach = float(spec.range if reach is None else min(reach, spec.range))
        self.jit = jit_enabled() if jit is None else bool(jit)
        own = set(int(g) for g in own_geoms)
        self.ids = ids
        self.kinds = model.geom_type[ids].astype(np.int64)
        self.sizes = np.ascontiguousarray(model.geom_size[ids], float)
        self.rbound = np.ascontiguousarray(model.geom_rbound[ids], float)
        self.is_self = np.array([int(g) in own for g in ids], np.bool_)
        self.rays, self.ray_zone, self.axes = zone_rays(spec)
        self.n_zones = spec.n_zones
        # frames pending at once: a delivered frame's delay over the shortest frame period
        shortest = spec.period_s * (1.0 - spec.clock_drift) / (1.0 + spec.clock_spread)
        self.ring = int(math.floor(max_delay(spec) / shortest)) + 2
        self._fpar = np.array(
            [
                spec.period_s,
                spec.latency_s,
                spec.timeout,
                self.reach,
                spec.min_range,
                spec.noise,
                spec.noise_rel,
                spec.dropout,
                spec.mask_tol,
                RAY_OFFSET,
                spec.bias,
                spec.bias_slope,
            ]
        )
        self._ipar = np.array([self.seed, int(spec.self_mask), self.ring], np.int64)
        # the compiled tick's constants, one record (its state is built by reset)
        self._consts = (
            self.ids, self.kinds, self.sizes, self.rbound, self.is_self, self.rays,
            self.ray_zone, self.axes, self._fpar, self._ipar,
        )  # fmt: skip
        self.reset()
        # The backend, chosen once: the compiled tick or the numpy reference.
        self._tick = self._tick_kernel if self.jit else self._tick_numpy
        if self.jit:
            from springskin.sensing import _raycast

            self._kern = _raycast

    def __repr__(self) -> str:
        s = self.spec
        return (
            f"ToFSensors(kind={s.kind!r}, n={self.n}, zones={s.zones}, "
            f"rays_per_zone={s.rays_per_zone}, rate_hz={s.rate_hz:g}, "
            f"latency_s={s.latency_s:.4g}, timeout_s={s.timeout:.4g}, reach={self.reach:g}, "
            f"noise={s.noise:g}+{s.noise_rel:g}d, bias={s.bias:g}+{s.bias_slope:g}d, "
            f"dropout={s.dropout:g}, clock_spread={s.clock_spread:g}, "
            f"clock_drift={s.clock_drift:g}, bus_size={s.bus_size}, read_s={s.read_s:g}, "
            f"self_mask={s.self_mask}, geoms={self.ids.size}, jit={self.jit})"
        )

    def reset(self) -> None:
        """Restart the schedule: no frame cast, no reading held (the phases stay)."""
        n, q, z = self.n, self.ring, self.n_zones
        self.rolling = RollingSchedule(self.spec, n, self.seed)
        self.schedule = self.rolling.table
        self.phase = self.schedule.phase
        self.next_entry = np.zeros(n, np.int64)
        self.last_cast = np.full(n, -1, np.int64)
        self.slot_frame = np.full((n, q), -1, np.int64)
        self.slot_t = np.zeros((n, q))
        self.slot_delay = np.zeros((n, q))
        self.slot_dist = np.zeros((n, q))
        self.slot_zone = np.full((n, q), -1, np.int64)
        self.slot_valid = np.zeros((n, q), np.bool_)
        self.slot_zones = np.full((n, q, z), np.nan)
        self.held = np.zeros((n, 3))
        self.held[:, 0] = -np.inf
        self.held_frame = np.full(n, -1, np.int64)
        self.held_zone = np.full(n, -1, np.int64)
        self.held_zones = np.full((n, z), np.nan)
        self.slot_free = np.full((n, q, z), np.inf)
        self.held_free = np.full((n, z), np.inf)
        self._work = np.empty((2, z))
        self._cand = np.empty(self.ids.size, np.int64)  # the cone's geoms (cast_zones)
        self._pack()
        self.casts = 0

    def _pack(self) -> None:
        """The compiled tick's state record (again after the schedule rolled on)."""
        sc = self.schedule
        self._state = (
            sc.start, sc.delay, sc.frame, sc.count, sc.base, self.next_entry, self.last_cast,
            self.slot_frame, self.slot_t, self.slot_delay, self.slot_dist, self.slot_zone,
            self.slot_valid, self.slot_zones, self.held, self.held_frame, self.held_zone,
            self.held_zones, self._work, self._cand, self.slot_free, self.held_free,
        )  # fmt: skip

    def _extend(self, t: float) -> None:
        """Roll the schedule on to cover ``t``: the entries already started are dropped."""
        self.schedule = self.rolling.extend(t, self.next_entry)
        self._pack()

    def zone_distances(self) -> np.ndarray:
        """(N, Z) zone distances of the held frames [m] (NaN: failed or none yet)."""
        return self.held_zones

    def zone_frames(self) -> ZoneFrames:
        """The held frame of every sensor, as a memory takes it.

        Frame counter, sample time [s], zone distances [m] and, for the zones that read no
        target, how far their rays passed through free space [m] (inf; a zone the self-mask
        discarded: its expected self-distance less ``mask_tol``) (views, not copies).
        """
        return ZoneFrames(self.held_frame, self.held[:, 0], self.held_zones, self.held_free)

    def memory_geometry(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The zone geometry of the N sensors for a memory (see :func:`zone_geometry`).

        With the self-mask a masked zone reads as no target although its rays stopped at the
        robot's own link, so no-target zones clear nothing (``empty_reach`` 0) unless their
        frame says how far they saw free (:meth:`zone_frames`, which does).

        Returns:
            ``(axes, clear_angle, spread, reach, empty_reach)``: (N, Z, 3), (N, Z) [rad],
            (N, Z) [rad], (N,) [m], (N,) [m].
        """
        axes, clear, spread = zone_geometry(self.spec)
        n = self.n
        return (
            np.repeat(axes[None], n, axis=0),
            np.repeat(clear[None], n, axis=0),
            np.repeat(spread[None], n, axis=0),
            np.full(n, self.reach),
            np.full(n, 0.0 if self.spec.self_mask else self.reach),
        )

    def read(
        self, data: mujoco.MjData, positions: np.ndarray, normals: np.ndarray, t: float
    ) -> SensorReading:
        """Advance the sensors to time ``t`` and return what the controller sees.

        Args:
            data: the simulation state (geom poses current for ``t``).
            positions: (N, 3) sensor positions [m].
            normals: (N, 3) outward normals (non-zero).
            t: time [s], not decreasing between calls (after :meth:`reset`).

        Raises:
            SpringskinError: wrong shapes.
        """
        positions = np.ascontiguousarray(positions, dtype=float)
        normals = np.ascontiguousarray(normals, dtype=float)
        if positions.shape != (self.n, 3) or normals.shape != (self.n, 3):
            raise SpringskinError(
                f"positions, normals: expected shapes ({self.n}, 3), got {positions.shape} "
                f"and {normals.shape}"
            )
        n = self.n
        if t + 1e-9 * self.spec.period_s > self.schedule.horizon:  # the tick's tolerance
            self._extend(t)
        out = SensorReading(np.empty(n), np.empty((n, 3)), np.empty(n, np.bool_), np.empty(n))
        self._tick(float(t), data, positions, normals, out)
        return out

    def _tick_kernel(
        self,
        t: float,
        data: mujoco.MjData,
        positions: np.ndarray,
        normals: np.ndarray,
        out: SensorReading,
    ) -> None:
        """:meth:`read` with the compiled tick (checked arguments)."""
        self.casts += self._kern.tof_tick(
            t,
            positions,
            normals,
            data.geom_xpos,
            data.geom_xmat,
            self._consts,
            self._state,
            (out.distance, out.direction, out.valid, out.age),
        )

    # -- the reference ------------------------------------------------------------------------
    def _cast_numpy(
        self, data: mujoco.MjData, p: np.ndarray, n: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Zone distances to other geoms and to the robot itself, with ``mju_rayGeom``."""
        basis = sensor_frame(n)
        origin = p + RAY_OFFSET * basis[2]
        dirs = self.rays @ basis
        limit = self.reach - RAY_OFFSET
        other = np.full(self.n_zones, np.inf)
        own = np.full(self.n_zones, np.inf)
        for r, u in enumerate(dirs):
            best = {False: limit, True: limit}
            for g, row in enumerate(self.ids):
                x = mujoco.mju_rayGeom(
                    data.geom_xpos[row],
                    data.geom_xmat[row],
                    self.sizes[g],
                    origin,
                    u,
                    int(self.kinds[g]),
                )
                s = bool(self.is_self[g])
                if 0 <= x < best[s]:
                    best[s] = x
            z = self.ray_zone[r]
            if best[False] < limit:
                other[z] = min(other[z], best[False] + RAY_OFFSET)
            if best[True] < limit:
                own[z] = min(own[z], best[True] + RAY_OFFSET)
        return other, own

    def _zones_numpy(
        self, other: np.ndarray, own: np.ndarray, k: int, frame: int
    ) -> tuple[np.ndarray, float, int, bool, np.ndarray]:
        """Zone distances of a frame, its reading and the zones' free distances.

        As :func:`._raycast.zone_reading`.
        """
        s = self.spec
        d = np.minimum(other, own)
        free = np.full(self.n_zones, np.inf)
        if s.self_mask:
            masked = own - s.mask_tol <= d
            free = np.where(masked, np.maximum(own - s.mask_tol, 0.0), free)
            d = np.where(masked, np.inf, d)
        zones = np.full(self.n_zones, np.nan)
        best, best_z, any_valid = np.inf, -1, False
        for z in range(self.n_zones):
            u_drop = _hash_uniform(self.seed, k, frame, 3 * z)
            dz = float(d[z])
            if dz < s.min_range or u_drop <= s.dropout:
                continue
            any_valid = True
            if dz < np.inf:
                u1 = _hash_uniform(self.seed, k, frame, 3 * z + 1)
                u2 = _hash_uniform(self.seed, k, frame, 3 * z + 2)
                g = math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
                bias = s.bias + s.bias_slope * dz
                dz = min(max(dz + bias + (s.noise + s.noise_rel * dz) * g, 0.0), self.reach)
            zones[z] = dz
            if dz < best or best_z < 0:
                best, best_z = dz, z
        if not any_valid:
            return zones, np.nan, -1, False, free
        if best == np.inf:
            return zones, np.inf, -1, True, free
        return zones, best, best_z, True, free

    def _tick_numpy(
        self,
        t: float,
        data: mujoco.MjData,
        positions: np.ndarray,
        normals: np.ndarray,
        out: SensorReading,
    ) -> None:
        """:meth:`read` in numpy and MuJoCo calls (the reference of the compiled tick).

        Per sensor: the delivered frame that started last (the schedule's entry whose start has
        come, the newest if several; entry e is column ``e - base`` of the rolling table) is
        cast if it was not yet, into slot ``entry % ring``, sampled at this tick's time; every
        cast entry whose delay has passed since it was sampled becomes, in order, the held
        reading; the held reading is reported with its age and fails past the timeout.
        """
        s = self.spec
        timeout = s.timeout
        sc = self.schedule
        tol = 1e-9 * s.period_s
        for k in range(self.n):
            e, last, b = int(self.next_entry[k]), -1, int(sc.base[k])
            while e - b < sc.count[k] and sc.start[k, e - b] <= t + tol:
                last, e = e, e + 1
            self.next_entry[k] = e
            if last < 0:
                continue
            f = int(sc.frame[k, last - b])
            other, own = self._cast_numpy(data, positions[k], normals[k])
            zones, d, z, ok, free = self._zones_numpy(other, own, int(k), f)
            slot = last % self.ring
            self.slot_frame[k, slot] = last
            self.slot_t[k, slot] = t
            self.slot_delay[k, slot] = sc.delay[k, last - b]
            self.slot_dist[k, slot] = d
            self.slot_zone[k, slot] = z
            self.slot_valid[k, slot] = ok
            self.slot_zones[k, slot] = zones
            self.slot_free[k, slot] = free
            self.last_cast[k] = last
            self.casts += 1
        for k in np.flatnonzero(self.last_cast > self.held_frame):
            first = max(int(self.held_frame[k]) + 1, int(self.last_cast[k]) - self.ring + 1)
            for f in range(first, int(self.last_cast[k]) + 1):
                slot = f % self.ring
                if self.slot_frame[k, slot] != f:
                    continue  # never cast (the tick skipped it)
                if self.slot_t[k, slot] + self.slot_delay[k, slot] > t + 1e-12:
                    break
                self.held[k] = (
                    self.slot_t[k, slot],
                    self.slot_dist[k, slot],
                    float(self.slot_valid[k, slot]),
                )
                self.held_zone[k] = self.slot_zone[k, slot]
                self.held_zones[k] = self.slot_zones[k, slot]
                self.held_free[k] = self.slot_free[k, slot]
                self.held_frame[k] = f
        age = t - self.held[:, 0]
        ok = (self.held[:, 2] > 0.5) & (age <= timeout)
        out.age[:] = age
        out.valid[:] = ok
        out.distance[:] = np.where(ok, self.held[:, 1], np.nan)
        out.direction[:] = 0.0
        for k in np.flatnonzero(ok & (self.held_zone >= 0)):
            out.direction[k] = self.axes[self.held_zone[k]] @ sensor_frame(normals[k])


class MixedSensors:
    """Sensor groups of different models read as one system.

    Args:
        parts: (indices, system) pairs covering the N sensors exactly once.
        n_sensors: N.
    """

    kind = "mixed"

    def __init__(self, parts: list[tuple[np.ndarray, Any]], n_sensors: int) -> None:
        self.parts = parts
        self.n = n_sensors
        self.n_zones = max((getattr(s, "n_zones", 0) for _, s in parts), default=0)

    def __repr__(self) -> str:
        inner = ", ".join(f"{len(i)} x {s!r}" for i, s in self.parts)
        return f"MixedSensors({inner})"

    def reset(self) -> None:
        """Reset every part."""
        for _, s in self.parts:
            s.reset()

    def read(
        self, data: mujoco.MjData, positions: np.ndarray, normals: np.ndarray, t: float
    ) -> SensorReading:
        """Read every part and assemble the N readings."""
        n = self.n
        out = SensorReading(np.empty(n), np.zeros((n, 3)), np.empty(n, np.bool_), np.empty(n))
        for idx, s in self.parts:
            r = s.read(data, positions[idx], normals[idx], t)
            out.distance[idx] = r.distance
            out.direction[idx] = r.direction
            out.valid[idx] = r.valid
            out.age[idx] = r.age
        return out

    def zone_distances(self) -> np.ndarray | None:
        """(N, Z) zone distances (NaN padded; NaN rows for ideal sensors)."""
        if self.n_zones == 0:
            return None
        out = np.full((self.n, self.n_zones), np.nan)
        for idx, s in self.parts:
            z = s.zone_distances()
            if z is not None:
                out[idx, : z.shape[1]] = z
        return out

    def zone_frames(self) -> ZoneFrames | None:
        """The held frames of every part (ideal sensors: no frame, NaN zones)."""
        if self.n_zones == 0:
            return None
        n = self.n
        nz = self.n_zones
        out = ZoneFrames(
            np.full(n, -1, np.int64), np.zeros(n), np.full((n, nz), np.nan), np.zeros((n, nz))
        )
        for idx, s in self.parts:
            f = s.zone_frames()
            if f is not None:
                out.frame[idx] = f.frame
                out.sample_t[idx] = f.sample_t
                out.zones[idx, : f.zones.shape[1]] = f.zones
                if f.free is not None:
                    out.free[idx, : f.free.shape[1]] = f.free
        return out

    def memory_geometry(self) -> tuple[np.ndarray, ...] | None:
        """The parts' zone geometry for a memory (ideal parts: no zone, reach 0)."""
        if self.n_zones == 0:
            return None
        n, z = self.n, self.n_zones
        axes, clear = np.zeros((n, z, 3)), np.zeros((n, z))
        axes[:, :, 2] = 1.0
        spread, reach, empty = np.zeros((n, z)), np.zeros(n), np.zeros(n)
        for idx, s in self.parts:
            g = s.memory_geometry()
            if g is not None:
                zk = g[0].shape[1]
                axes[idx, :zk], clear[idx, :zk], spread[idx, :zk] = g[:3]
                reach[idx], empty[idx] = g[3], g[4]
        return axes, clear, spread, reach, empty


_OVERRIDES = (
    "rate_hz",
    "latency_s",
    "noise",
    "noise_rel",
    "dropout",
    "rays_per_zone",
    "timeout_s",
    "clock_spread",
    "clock_drift",
    "bus_size",
    "read_s",
    "bias",
    "bias_rel",
    "bias_dark",
    "target_reflectance",
)


def _spec_of(cfg: Any, explicit: set[str]) -> ToFSpec:
    """The ToF spec of a config object (a scenario's sensor-model section or a group)."""
    over = {k: getattr(cfg, k, None) for k in _OVERRIDES if k in explicit}
    if getattr(cfg, "self_mask", None) is not None:
        over["self_mask"] = cfg.self_mask
    return tof_spec(cfg.kind, **over)


def make_sensor_system(
    model: mujoco.MjModel,
    seen_geoms: np.ndarray,
    exclude: np.ndarray,
    own_geoms: Sequence[int],
    sensor_links: Sequence[str],
    sensor_names: Sequence[str],
    reach: float,
    cfg: Any,
    ideal: Any,
    seed: int,
    *,
    jit: bool | None = None,
) -> IdealSensors | ToFSensors | MixedSensors:
    """Build the sensor system of one robot from its scenario's ``[sensor_model]``.

    Args:
        model: the compiled world model.
        seen_geoms: (G,) geoms the sensors can see.
        exclude: (N, G) the ideal model's exclusion of a sensor's own and adjacent links
            (time-of-flight rays need none: they see what is in their way).
        own_geoms: the robot's own geoms (self-hits, self-mask).
        sensor_links: (N,) the link of each sensor (for groups).
        sensor_names: (N,) sensor names (for groups).
        reach: the skin's longest range [m].
        cfg: the ``[sensor_model]`` section: ``kind``, the overrides, ``group`` (a list of
            sections with ``links`` or ``sensors``), and ``model_fields_set`` (the fields the
            file gives).
        ideal: the :class:`~.proximity.SensorModel` of ideal sensors.
        seed: the robot's seed.
        jit: as in :class:`ToFSensors`.

    Raises:
        SpringskinError: an unknown kind or link or sensor in a group, a sensor in two
            groups, or a bad override.
    """
    n = len(sensor_names)
    kinds = np.array([getattr(cfg, "kind", "ideal")] * n, dtype=object)
    configs: list[Any] = [cfg] * n
    for gi, grp in enumerate(getattr(cfg, "group", None) or []):
        links = set(getattr(grp, "links", None) or [])
        names = set(getattr(grp, "sensors", None) or [])
        unknown = sorted((links - set(sensor_links)) | (names - set(sensor_names)))
        if unknown:
            raise SpringskinError(
                f"sensor_model.group[{gi}]: {unknown[0]!r} is no link or sensor of the skin; "
                f"links: {', '.join(sorted(set(sensor_links)))}"
            )
        for k in range(n):
            if sensor_links[k] in links or sensor_names[k] in names:
                if configs[k] is not cfg:
                    raise SpringskinError(
                        f"sensor_model.group[{gi}]: sensor {sensor_names[k]!r} is already in "
                        "another group"
                    )
                configs[k] = grp
                kinds[k] = grp.kind
    for k in set(kinds):
        if k not in SENSOR_KINDS:
            raise SpringskinError(
                f"sensor_model.kind: unknown sensor model {k!r}; valid: {', '.join(SENSOR_KINDS)}"
            )
    parts: list[tuple[np.ndarray, Any]] = []
    for part_id, c in enumerate(dict.fromkeys(id(c) for c in configs)):
        idx = np.array([k for k in range(n) if id(configs[k]) == c], np.int64)
        conf = configs[int(idx[0])]
        kind = kinds[int(idx[0])]
        if kind == "ideal":
            sys: Any = IdealSensors(
                ProximitySensors(model, seen_geoms, exclude=exclude[idx], sensor_model=ideal)
            )
        else:
            explicit = set(getattr(conf, "model_fields_set", set(_OVERRIDES)))
            # Rays hit the robot's own links whatever ``self_sensing`` says; the self-mask
            # decides whether those returns count.
            seen_tof = np.array(sorted(set(map(int, seen_geoms)) | set(map(int, own_geoms))))
            sys = ToFSensors(
                model,
                seen_tof,
                own_geoms,
                _spec_of(conf, explicit),
                len(idx),
                reach=reach,
                seed=seed * 7919 + part_id,
                jit=jit,
            )
        parts.append((idx, sys))
    if len(parts) == 1:
        return parts[0][1]
    return MixedSensors(parts, n)


def is_tof(kind: str) -> bool:
    """True for a time-of-flight model name."""
    return kind in TOF_KINDS
