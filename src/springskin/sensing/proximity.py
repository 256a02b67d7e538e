r"""Simulated proximity sensors: distance and direction to the nearest visible obstacle point.

Each sensor k sits at :math:`p_{sk}` with an outward normal :math:`n_k` and reports

.. math::

    d_k = \lVert p_{ok} - p_{sk} \rVert, \qquad v_k = (p_{ok} - p_{sk}) / d_k,

where :math:`p_{ok}` is the nearest point of the nearest obstacle it sees. What a sensor sees is
decided per geom, in this order:

1. the exact nearest surface point of every seen geom is computed (:mod:`.geometry` for
   primitives; ``mujoco.mj_geomDistance`` against a probe sphere for meshes, height fields and
   SDFs);
2. a geom excluded for that sensor (its own link, adjacent links) is dropped;
3. a geom whose nearest point lies outside the sensor's field of view, the cone of full angle
   ``fov_deg`` around :math:`n_k`, is dropped (only the nearest point is tested: a geom whose
   nearest point is outside the cone is not seen even if other parts of it are inside);
   a sensor inside or touching a geom always sees it;
4. the nearest remaining geom is seen if it is within ``range``; otherwise the sensor sees
   nothing and reads :math:`d_k = \infty`.

A sensor inside an obstacle reads 0 and its direction points into the obstacle (moving the
sensor along :math:`-v_k` gets it out). Gaussian noise is added to the distance only (never to
the direction or the nearest point) and the result clipped to ``[0, range]``; what is seen is
decided on the true distance. Noise and dropout come from the sensor's own random generator
(``numpy.random.Generator`` seeded by ``SensorModel.seed``), which draws a fixed number of
values per tick, so the readings are reproducible for a given seed.

Poses are read from ``data.geom_xpos`` and ``data.geom_xmat`` at every call, so moving
obstacles and the robot's own links are always current; nothing is cached between ticks.

Steps 1 to 4 and the noise and dropout run either as the numpy code of this module and of
:mod:`.geometry` (the readable reference) or as compiled kernels (:mod:`._kernels`, numba), one
loop over sensors and primitives that reads the poses in place; both give the same readings
(to rounding) and draw the same random numbers. ``ProximitySensors(..., jit=...)`` chooses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from springskin._jit import jit_enabled
from springskin.errors import SpringskinError
from springskin.sensing.geometry import PRIMITIVE_TYPES, PrimitiveDistance

__all__ = [
    "DEFAULT_SENSOR_MODEL",
    "FALLBACK_TYPES",
    "PROBE_NAME",
    "PROBE_RADIUS",
    "Readings",
    "ProximitySensors",
    "SensorModel",
    "add_probe",
]

_ONES3 = np.ones(3)
_NO_DRAWS = np.empty(0)
_NO_EXCLUSION = np.zeros((0, 0), dtype=bool)
_NO_EXCLUSION.flags.writeable = False  # as the exclusion masks, so one compiled signature

PROBE_NAME = "springskin_probe"
"""Name of the probe geom that non-primitive obstacles need (see :func:`add_probe`)."""
PROBE_RADIUS = 1e-6
"""Radius of the probe sphere [m]; it is added back to MuJoCo's distance."""
FALLBACK_TYPES: frozenset[int] = frozenset(
    {
        int(mujoco.mjtGeom.mjGEOM_MESH),
        int(mujoco.mjtGeom.mjGEOM_HFIELD),
        int(mujoco.mjtGeom.mjGEOM_SDF),
    }
)
"""Geom types measured with ``mujoco.mj_geomDistance`` (the slow path)."""


@dataclass(frozen=True)
class SensorModel:
    """The physics of one kind of proximity sensor.

    Attributes:
        range: sensing range :math:`f_s` [m]; an obstacle farther than this is not seen.
        fov_deg: full cone angle around the sensor's outward normal [deg], in (0, 360]:
            180 is a hemisphere, 360 sees in every direction.
        noise_std: standard deviation of Gaussian noise added to the distance [m]. The noisy
            distance is clipped to ``[0, range]``; whether an obstacle is seen is decided on
            the true distance.
        dropout: probability per sensor and tick of a failed reading (distance NaN,
            ``valid`` False), in [0, 1].
        seed: seed of the generator that draws noise and dropout.

    Raises:
        SpringskinError: on a parameter outside its domain.
    """

    range: float = 1.0
    fov_deg: float = 180.0
    noise_std: float = 0.0
    dropout: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.range) and self.range > 0):
            raise SpringskinError(f"range: expected a finite value > 0 [m], got {self.range}")
        if not (0 < self.fov_deg <= 360):
            raise SpringskinError(f"fov_deg: expected a value in (0, 360], got {self.fov_deg}")
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0):
            raise SpringskinError(
                f"noise_std: expected a finite value >= 0 [m], got {self.noise_std}"
            )
        if not (0 <= self.dropout <= 1):
            raise SpringskinError(f"dropout: expected a value in [0, 1], got {self.dropout}")


DEFAULT_SENSOR_MODEL = SensorModel()
"""The default sensor: 1 m range, a hemisphere, no noise, no dropout."""


@dataclass(slots=True)
class Readings:
    """One tick of readings of N sensors.

    Attributes:
        distance: (N,) distance :math:`d_k` [m]: ``inf`` where nothing is seen within range,
            NaN where the reading failed, 0 (before noise) for a sensor inside an obstacle.
        direction: (N, 3) unit vector from the sensor to the nearest obstacle point; zeros
            where nothing is seen or the reading failed.
        point: (N, 3) the exact nearest obstacle point [m] (without noise); the sensor
            position where nothing is seen or the reading failed.
        valid: (N,) False only for failed (dropout) readings; "nothing seen" is valid.
        geom: (N,) MuJoCo geom id seen, -1 if none.
    """

    distance: np.ndarray
    direction: np.ndarray
    point: np.ndarray
    valid: np.ndarray
    geom: np.ndarray

    @property
    def seen(self) -> np.ndarray:
        """(N,) bool: a valid reading of an obstacle within range."""
        return self.geom >= 0


def add_probe(spec: mujoco.MjSpec) -> None:
    """Add the probe geom that distances to meshes, height fields and SDFs need.

    The probe is a tiny sphere of radius :data:`PROBE_RADIUS` on the world body that collides
    with nothing and is invisible; :class:`ProximitySensors` moves it in a private copy of the
    data only. Call it before compiling a model whose seen geoms include such types.

    Args:
        spec: the model specification to extend.
    """
    spec.worldbody.add_geom(
        name=PROBE_NAME,
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[PROBE_RADIUS, 0.0, 0.0],
        contype=0,
        conaffinity=0,
        group=5,
        rgba=[0.0, 0.0, 0.0, 0.0],
        mass=0.0,
    )


class ProximitySensors:
    """Distance and direction from N sensor points to the nearest of a set of geoms.

    Args:
        model: the compiled MuJoCo model holding the obstacles.
        seen_geoms: (G,) ids of the geoms the sensors can see (obstacles, and the robot's own
            links for self-collision avoidance). Primitives (plane, sphere, capsule,
            ellipsoid, cylinder, box) are computed exactly in one vectorized pass; meshes
            (their convex hull, as MuJoCo collides them), height fields and SDFs go through
            ``mujoco.mj_geomDistance`` one sensor at a time (a slow path, with MuJoCo's own
            accuracy) and need the model to contain the probe geom of :func:`add_probe`.
        exclude: (N, G) bool, True where geom ``seen_geoms[g]`` is invisible to sensor k
            (its own link, adjacent links); fixes the number of sensors N. None: nothing is
            excluded and N is free.
        sensor_model: the sensor physics.
        jit: compute the primitives, the field of view, the exclusion, the range, noise and
            dropout with the compiled kernels of :mod:`._kernels`; False: with the numpy
            reference; None: when :func:`springskin._jit.jit_enabled`. The readings and the
            random numbers drawn are the same either way (to rounding).

    Raises:
        SpringskinError: on a shape mismatch, an unknown or duplicated geom id, or a geom type
            that cannot be measured.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        seen_geoms: np.ndarray,
        exclude: np.ndarray | None = None,
        sensor_model: SensorModel = DEFAULT_SENSOR_MODEL,
        *,
        jit: bool | None = None,
    ) -> None:
        if not isinstance(sensor_model, SensorModel):
            raise SpringskinError(
                f"sensor_model: expected a SensorModel, got {type(sensor_model).__name__}"
            )
        ids = np.asarray(seen_geoms)
        if ids.ndim != 1 or (ids.size and not np.issubdtype(ids.dtype, np.integer)):
            raise SpringskinError(
                f"seen_geoms: expected a 1-D array of geom ids, got shape {ids.shape} and "
                f"dtype {ids.dtype}"
            )
        ids = ids.astype(np.intp)
        out_of_range = (ids < 0) | (ids >= model.ngeom)
        if np.any(out_of_range):
            raise SpringskinError(
                f"seen_geoms: ids must be in [0, {model.ngeom}), got {ids[out_of_range].tolist()}"
            )
        if np.unique(ids).size != ids.size:
            raise SpringskinError("seen_geoms: ids must be unique")
        n_geoms = ids.size
        if exclude is not None:
            exclude = np.asarray(exclude)
            if exclude.dtype != np.bool_ or exclude.ndim != 2 or exclude.shape[1] != n_geoms:
                raise SpringskinError(
                    f"exclude: expected a bool array of shape (N, {n_geoms}), got shape "
                    f"{exclude.shape} and dtype {exclude.dtype}"
                )
        self.model = model
        self.sensor_model = sensor_model
        self.seen_geoms = ids.copy()
        self.seen_geoms.flags.writeable = False
        self.n_sensors: int | None = None if exclude is None else int(exclude.shape[0])
        self.exclude = None if exclude is None else exclude.copy()
        if self.exclude is not None:
            self.exclude.flags.writeable = False

        types = model.geom_type[ids].astype(int)
        prim = np.array([t in PRIMITIVE_TYPES for t in types], dtype=bool)
        fallback = np.array([t in FALLBACK_TYPES for t in types], dtype=bool)
        bad = ~(prim | fallback)
        if np.any(bad):
            g = int(ids[bad][0])
            raise SpringskinError(
                f"seen_geoms: geom {g} ({_geom_label(model, g)}) has type "
                f"{mujoco.mjtGeom(int(model.geom_type[g])).name}, which cannot be measured; "
                "expected a primitive, mesh, height field or SDF"
            )
        probe = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, PROBE_NAME)
        if probe >= 0 and probe in ids:
            raise SpringskinError(
                f"seen_geoms: the probe geom {probe} ({PROBE_NAME!r}) is no obstacle"
            )
        self._prim_cols = np.flatnonzero(prim)
        self._prim_ids = ids[prim]
        self.jit = jit_enabled() if jit is None else bool(jit)
        self._prim = PrimitiveDistance(types[prim], model.geom_size[self._prim_ids], jit=self.jit)
        self._fb_cols = np.flatnonzero(fallback)
        self._fb_ids = ids[fallback]
        self._probe = -1
        self._probe_data: mujoco.MjData | None = None
        if self._fb_ids.size:
            self._probe = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, PROBE_NAME)
            if self._probe < 0:
                g = int(self._fb_ids[0])
                raise SpringskinError(
                    f"seen_geoms: geom {g} ({_geom_label(model, g)}) is a "
                    f"{mujoco.mjtGeom(int(model.geom_type[g])).name}; measuring it needs a "
                    f"probe geom named {PROBE_NAME!r} (add it with "
                    "springskin.sensing.add_probe(spec) before compiling)"
                )
            self._probe_data = mujoco.MjData(model)
            self._fromto = np.zeros(6)

        # Exclusion as an additive mask: 0 visible, inf excluded, in (G, N) layout.
        self._excl_prim: np.ndarray | None = None
        if self.exclude is not None:
            mask = self.exclude[:, self._prim_cols].T
            self._excl_prim = np.where(mask, np.inf, 0.0)
        self._cone = sensor_model.fov_deg < 360.0
        # Exactly 0 for a hemisphere (cos(pi/2) is not), so no normal lengths are needed.
        fov = sensor_model.fov_deg
        self._cos_half = 0.0 if fov == 180.0 else math.cos(math.radians(fov) / 2.0)
        self._ids_ext = np.append(self._prim_ids, -1)
        self._unseen_ext = np.zeros(self._prim_ids.size + 1)
        self._unseen_ext[-1] = np.inf
        self._rng = np.random.default_rng(sensor_model.seed)
        # A contiguous block of ids is read as a view of the data, without copying.
        self._prim_slice: slice | None = None
        pi = self._prim_ids
        if pi.size and np.array_equal(pi, np.arange(pi[0], pi[0] + pi.size)):
            self._prim_slice = slice(int(pi[0]), int(pi[0]) + pi.size)
        self._pos = np.empty((self._prim_ids.size, 3))
        self._rot = np.empty((self._prim_ids.size, 9))
        self._work_n = -1
        # The backend, chosen once: the compiled kernels or the numpy reference.
        self._read = self._read_kernel if self.jit else self._read_numpy
        self._size = self._size_kernel if self.jit else self._work
        if self.jit:
            from springskin.sensing import _kernels

            self._kernels = _kernels
            # Without meshes, noise or dropout, one kernel call does the whole reading.
            self._one_call = not (
                self._fb_ids.size or sensor_model.noise_std > 0.0 or sensor_model.dropout > 0.0
            )
            # The field of view test as the kernel's code.
            self._cone_code = (
                _kernels.CONE_NONE
                if not self._cone
                else (
                    _kernels.CONE_HEMISPHERE if self._cos_half == 0.0 else _kernels.CONE_HALF_ANGLE
                )
            )
            self._excl_kernel = _NO_EXCLUSION
            if self.exclude is not None:
                self._excl_kernel = np.ascontiguousarray(self.exclude[:, self._prim_cols])
                self._excl_kernel.flags.writeable = False
            # The kernels' constants, packed once.
            self._tables = _kernels.sensing_tables(
                self._prim_ids,
                *self._prim.kernel_tables,
                self._excl_kernel,
                self._cone_code,
                self._cos_half,
                sensor_model.range,
                sensor_model.noise_std,
                sensor_model.dropout,
            )

    def __repr__(self) -> str:
        s = self.sensor_model
        return (
            f"ProximitySensors(n_geoms={self.seen_geoms.size}, "
            f"n_fallback={self._fb_ids.size}, n_sensors={self.n_sensors}, range={s.range}, "
            f"fov_deg={s.fov_deg}, noise_std={s.noise_std}, dropout={s.dropout}, "
            f"seed={s.seed}, jit={self.jit})"
        )

    def reset(self, seed: int | None = None) -> None:
        """Restart the noise and dropout generator (from ``sensor_model.seed`` by default).

        Args:
            seed: a different seed, or None for the sensor model's.
        """
        self._rng = np.random.default_rng(self.sensor_model.seed if seed is None else seed)

    def _size_kernel(self, n: int) -> None:
        """Size for n sensors (the kernels allocate what they need)."""
        self._work_n = n

    def _work(self, n: int) -> None:
        """Size the numpy reference's work buffers for n sensors."""
        g = self._prim_ids.size
        self._cosines = np.empty((g, n))
        self._tmp = np.empty((g, n, 3))
        self._hidden = np.empty((g, n), dtype=bool)
        self._touch = np.empty((g, n), dtype=bool)
        # One extra row, a sentinel "geom" at exactly the range with a zero direction: the
        # minimum over the rows then also decides "nothing seen" (ties go to the real geoms).
        self._masked_ext = np.empty((g + 1, n))
        self._masked_ext[g] = self.sensor_model.range
        self._dir_ext = np.zeros((g + 1, n, 3))
        self._cols = np.arange(n)
        self._flat = np.empty(n, dtype=np.intp)
        self._all_valid = np.ones(n, dtype=bool)
        self._work_n = n

    def read(self, data: mujoco.MjData, positions: np.ndarray, normals: np.ndarray) -> Readings:
        """Read all sensors once.

        The geoms' poses are taken from ``data.geom_xpos`` and ``data.geom_xmat``, so call
        ``mujoco.mj_kinematics`` (or ``mj_forward``) first.

        Args:
            data: the simulation state.
            positions: (N, 3) sensor positions in the world frame [m].
            normals: (N, 3) outward sensor normals in the world frame (any non-zero length).

        Returns:
            The :class:`Readings` (fresh arrays).

        Raises:
            SpringskinError: on a shape mismatch, a non-finite position or a zero normal.
        """
        positions = np.asarray(positions, dtype=float)
        normals = np.asarray(normals, dtype=float)
        n = positions.shape[0]
        if positions.shape != (n, 3) or normals.shape != (n, 3):
            raise SpringskinError(
                f"positions, normals: expected shapes (N, 3), got {positions.shape} and "
                f"{normals.shape}"
            )
        if n != self._work_n:
            if self.n_sensors is not None and n != self.n_sensors:
                raise SpringskinError(
                    f"positions: expected {self.n_sensors} sensors (the exclude mask), got {n}"
                )
            self._size(n)
        return self._read(data, positions, normals)

    def _read_kernel(
        self, data: mujoco.MjData, positions: np.ndarray, normals: np.ndarray
    ) -> Readings:
        """:meth:`read` with the compiled kernels (checked arguments)."""
        kern = self._kernels
        if not positions.flags.c_contiguous:
            positions = np.ascontiguousarray(positions)
        if not normals.flags.c_contiguous:
            normals = np.ascontiguousarray(normals)
        if self._one_call:
            n = positions.shape[0]
            out = (np.empty(n), np.empty((2, n, 3)), np.empty(n, np.bool_), np.empty(n, np.int64))
            d = data
            status = kern.read(positions, normals, d.geom_xpos, d.geom_xmat, self._tables, out)
            if status:
                self._raise(status, data, positions)
            distance, vectors, valid, geom = out
            return Readings(distance, vectors[0], vectors[1], valid, geom)
        # Nothing is drawn before the checks, as in the numpy reference.
        status, dist, dirs, geom = kern.sense(
            positions, normals, data.geom_xpos, data.geom_xmat, self._tables
        )
        if status:
            self._raise(status, data, positions)
        if self._fb_ids.size:
            thresh: float | np.ndarray | None = None
            if self._cone_code == kern.CONE_HEMISPHERE:
                thresh = 0.0
            elif self._cone_code == kern.CONE_HALF_ANGLE:
                thresh = self._cos_half * np.sqrt(np.einsum("ij,ij->i", normals, normals))
            unseen = np.where(geom < 0, np.inf, 0.0)
            self._fallback(data, positions, normals, thresh, dist, dirs, geom, unseen)
        # The same draws, in the same order, as the numpy reference.
        sm = self.sensor_model
        rng = self._rng
        noise = rng.standard_normal(positions.shape[0]) if sm.noise_std > 0.0 else _NO_DRAWS
        uniform = rng.random(positions.shape[0]) if sm.dropout > 0.0 else _NO_DRAWS
        distance, point, valid = kern.finish(
            positions, (dist, dirs, geom), noise, uniform, self._tables[4]
        )
        return Readings(distance, dirs, point, valid, geom)

    def _raise(self, status: int, data: mujoco.MjData, positions: np.ndarray) -> None:
        """Raise the error of a kernel's status code."""
        kern = self._kernels
        if status == kern.BAD_NORMALS:
            raise SpringskinError("normals: expected non-zero, finite sensor normals")
        if status == kern.BAD_DATA:
            raise SpringskinError(
                f"data: expected geom poses of the sensors' model ({self.model.ngeom} geoms), "
                f"got geom_xpos {data.geom_xpos.shape} and geom_xmat {data.geom_xmat.shape}"
            )
        _check_finite(positions)
        raise SpringskinError(f"unexpected sensing kernel status {status}")

    def _read_numpy(
        self, data: mujoco.MjData, positions: np.ndarray, normals: np.ndarray
    ) -> Readings:
        """:meth:`read` with the numpy reference (checked arguments)."""
        n = positions.shape[0]
        sm = self.sensor_model
        thresh: float | np.ndarray | None = None
        if self._cone:
            if self._cos_half == 0.0:  # a hemisphere: only the sign of v . n matters
                thresh = 0.0
            else:
                norms = np.sqrt(np.einsum("ij,ij->i", normals, normals))
                if not norms.min(initial=np.inf) > 1e-12:
                    raise SpringskinError("normals: expected non-zero, finite sensor normals")
                thresh = self._cos_half * norms

        ids = self._prim_ids
        g = ids.size
        masked_ext = self._masked_ext
        if g:
            if self._prim_slice is not None:
                pos = data.geom_xpos[self._prim_slice]
                rot = data.geom_xmat[self._prim_slice].reshape(-1, 3, 3)
            else:
                pos = np.take(data.geom_xpos, ids, axis=0, out=self._pos)
                rot = np.take(data.geom_xmat, ids, axis=0, out=self._rot).reshape(-1, 3, 3)
            res = self._prim._compute(positions, pos, rot)
            signed, direction = res.signed, res.direction
            masked = masked_ext[:g]
            excl = self._excl_prim
            if excl is None:
                np.copyto(masked, signed)
            else:
                np.add(signed, excl, out=masked)
            if thresh is not None:
                np.multiply(direction, normals, out=self._tmp)
                cosines = np.matmul(self._tmp, _ONES3, out=self._cosines)
                hidden = np.less(cosines, thresh, out=self._hidden)
                hidden &= np.greater(signed, 0.0, out=self._touch)
                np.copyto(masked, np.inf, where=hidden)
            dir_ext = self._dir_ext
            np.copyto(dir_ext[:g], direction)
        else:
            dir_ext = self._dir_ext
            _check_finite(positions)
        best = masked_ext.argmin(axis=0)
        flat = np.multiply(best, n, out=self._flat)
        flat += self._cols
        dist = masked_ext.reshape(-1).take(flat)  # the range where nothing is seen
        dirs = dir_ext.reshape(-1, 3).take(flat, axis=0)  # zeros where nothing is seen
        geom = self._ids_ext.take(best)  # -1 where nothing is seen
        unseen = self._unseen_ext.take(best)  # inf where nothing is seen, else 0
        if not math.isfinite(dist @ dist):  # |dist| <= range or a penetration depth
            _check_finite(positions)

        if self._fb_ids.size:
            _check_finite(positions)
            self._fallback(data, positions, normals, thresh, dist, dirs, geom, unseen)

        # Random draws have a fixed size per tick, so the stream does not depend on the scene.
        rng = self._rng
        point = dirs * dist[:, None]
        point += positions
        distance = np.maximum(dist, 0.0)
        if sm.noise_std > 0.0:
            noise = rng.standard_normal(n)
            noise *= sm.noise_std
            distance += noise
            np.maximum(distance, 0.0, out=distance)
            np.minimum(distance, sm.range, out=distance)
        distance += unseen
        if sm.dropout > 0.0:
            failed = rng.random(n) < sm.dropout
            valid = ~failed
            if failed.any():
                distance[failed] = np.nan
                dirs[failed] = 0.0
                point[failed] = positions[failed]
                geom[failed] = -1
        else:
            valid = self._all_valid.copy()
        return Readings(distance, dirs, point, valid, geom)

    def _fallback(
        self,
        data: mujoco.MjData,
        positions: np.ndarray,
        normals: np.ndarray,
        thresh: float | np.ndarray | None,
        dist: np.ndarray,
        dirs: np.ndarray,
        geom: np.ndarray,
        unseen: np.ndarray,
    ) -> None:
        """Meshes, height fields, SDFs: one ``mj_geomDistance`` per sensor and geom."""
        m, pd, probe, fromto = self.model, self._probe_data, self._probe, self._fromto
        if pd is None:  # only built when there are fallback geoms
            return
        pd.geom_xpos[self._fb_ids] = data.geom_xpos[self._fb_ids]
        pd.geom_xmat[self._fb_ids] = data.geom_xmat[self._fb_ids]
        pd.geom_xmat[probe] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
        distmax = self.sensor_model.range + 2.0 * PROBE_RADIUS
        for k in range(positions.shape[0]):
            p = positions[k]
            pd.geom_xpos[probe] = p
            for col, g in zip(self._fb_cols, self._fb_ids, strict=True):
                if self.exclude is not None and self.exclude[k, col]:
                    continue
                raw = mujoco.mj_geomDistance(m, pd, int(g), probe, distmax, fromto)
                if raw >= distmax:
                    continue
                d = raw + PROBE_RADIUS
                if not d < dist[k]:
                    continue
                w = fromto[:3] - p
                length = float(np.linalg.norm(w))
                if length > 1e-12:
                    v = w / length if d > 0 else -w / length
                else:
                    c = data.geom_xpos[g] - p
                    c_len = float(np.linalg.norm(c))
                    v = c / c_len if c_len > 1e-12 else np.array([0.0, 0.0, -1.0])
                limit = thresh if thresh is None or np.ndim(thresh) == 0 else thresh[k]
                if limit is not None and d > 0 and float(v @ normals[k]) < limit:
                    continue
                dist[k] = d
                dirs[k] = v
                geom[k] = g
                unseen[k] = 0.0


def _check_finite(positions: np.ndarray) -> None:
    if not np.isfinite(positions).all():
        raise SpringskinError("positions: expected finite sensor positions")


def _geom_label(model: mujoco.MjModel, g: int) -> str:
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g)
    return repr(name) if name else "unnamed"
