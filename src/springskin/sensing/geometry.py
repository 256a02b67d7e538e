r"""Exact, vectorized distances from points to MuJoCo primitive shapes.

The shapes follow MuJoCo's geom conventions (``geom_type``, ``geom_size``, and the world pose
``geom_xpos``/``geom_xmat``), but this module needs numpy alone:

========== ===================== ==========================================================
type       ``size``              shape in the geom frame
========== ===================== ==========================================================
plane      unused                the half-space :math:`z \le 0`, infinite, normal :math:`+z`
sphere     ``[r, -, -]``         ball of radius :math:`r` about the origin
capsule    ``[r, h, -]``         points within :math:`r` of the segment :math:`z \in [-h, h]`
ellipsoid  ``[a, b, c]``         :math:`(x/a)^2 + (y/b)^2 + (z/c)^2 \le 1`
cylinder   ``[r, h, -]``         :math:`x^2 + y^2 \le r^2`, :math:`|z| \le h`
box        ``[a, b, c]``         :math:`|x| \le a`, :math:`|y| \le b`, :math:`|z| \le c`
========== ===================== ==========================================================

For a point :math:`p` and a shape, the query returns

- the signed distance :math:`d`: the distance to the surface, negative inside (minus the
  penetration depth, i.e. minus the distance to the surface), zero on it;
- the nearest surface point :math:`p_o`;
- the unit direction :math:`v`, which always points *into the obstacle*: outside,
  :math:`v = (p_o - p) / d`; inside or on the surface, :math:`v = -n(p_o)`, the outward surface
  normal at :math:`p_o` negated. In both cases :math:`p + d\,v = p_o` and moving the point along
  :math:`-v` moves it out of (or away from) the obstacle.

Where the nearest point is not unique (a sphere's centre, a box's medial planes, the axis of a
cylinder or capsule) a deterministic choice is made and :math:`v` stays a finite unit vector:
ties go to the first axis in the order x, y, z and to the positive side; radial ties go to the
geom's local :math:`+x`; an ellipsoid's centre goes to its smallest semi-axis.

Sphere, capsule, box, plane and cylinder are computed together in one pass: each of them is an
axis-aligned (possibly unbounded) core box in the geom frame, optionally rounded by a radius,
with a radial clamp for the cylinder. Ellipsoids need a root search (a safeguarded Newton
iteration, a few dozen array operations per iteration) and are only computed when present.

This numpy code is the reference. :mod:`._kernels` holds the same computation as one compiled
loop over points and shapes (numba), which :class:`PrimitiveDistance` uses when ``jit`` is on;
the two agree to rounding (the kernel stops each ellipsoid's root search on its own rather than
when all have converged, and sums in a different order than BLAS, both far below 1e-12 m).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from springskin._jit import jit_enabled
from springskin.errors import SpringskinError
from springskin.sensing.shapes import (
    BOX,
    CAPSULE,
    CYLINDER,
    ELL_MAX_ITER,
    ELL_SNAP,
    ELL_TOL,
    ELLIPSOID,
    ON_SURFACE,
    PLANE,
    SPHERE,
)

__all__ = [
    "BOX",
    "CAPSULE",
    "CYLINDER",
    "ELLIPSOID",
    "PLANE",
    "PRIMITIVE_TYPES",
    "SPHERE",
    "Nearest",
    "PrimitiveDistance",
    "point_distances",
]

# MuJoCo's mjtGeom values and the numerical constants shared with the compiled kernels live in
# springskin.sensing.shapes, which both import (the kernels do not import this module).
PRIMITIVE_TYPES: frozenset[int] = frozenset({PLANE, SPHERE, CAPSULE, ELLIPSOID, CYLINDER, BOX})
_TYPE_NAMES = {
    PLANE: "plane",
    SPHERE: "sphere",
    CAPSULE: "capsule",
    ELLIPSOID: "ellipsoid",
    CYLINDER: "cylinder",
    BOX: "box",
}
_ELL_SNAP, _ELL_TOL, _ELL_MAX_ITER, _ON_SURFACE = ELL_SNAP, ELL_TOL, ELL_MAX_ITER, ON_SURFACE
# From this many points on, the transform into the geom frames uses homogeneous coordinates.
_HOMOGENEOUS_FROM = 64
# Right-multiplied with squared coordinates: the sum over the axes, or over x and y, repeated.
_ONES33 = np.ones((3, 3))
_XY_SUM = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 0.0]])


class Nearest(NamedTuple):
    """The answer of a point-to-shape query for P points and G shapes.

    Attributes:
        distance: (P, G) signed distance [m], negative inside.
        point: (P, G, 3) nearest surface point in the world frame [m].
        direction: (P, G, 3) unit vector from the point into the obstacle, with
            ``point = p + distance * direction``.
    """

    distance: np.ndarray
    point: np.ndarray
    direction: np.ndarray


class _Buffers:
    """Work arrays and per-shape parameters for one number of points, in (G, P, ...) layout."""

    def __init__(self, shapes: PrimitiveDistance, n_points: int) -> None:
        g, p = shapes.n_geoms, n_points

        def full(a: np.ndarray) -> np.ndarray:
            return np.ascontiguousarray(np.broadcast_to(a[:, None, :], (g, p, 3)))

        self.n_points = p
        self.lo = full(shapes._lo)
        self.hi = full(shapes._hi)
        self.radius = full(np.repeat(shapes._radius[:, None], 3, axis=1))
        self.rel = np.empty((g, p, 3))
        self.local = np.empty((g, p, 3))
        self.near = np.empty((g, p, 3))  # nearest point of the core, local frame
        self.diff = np.empty((g, p, 3))
        self.sq = np.empty((g, p, 3))
        self.dist3 = np.empty((g, p, 3))  # |near - x|, repeated over the last axis
        self.signed3 = np.empty((g, p, 3))
        self.signed = np.empty((g, p))
        self.inward = np.empty((g, p, 3))  # direction into the obstacle, local frame
        self.direction = np.empty((g, p, 3))  # the same, world frame
        self.point = np.empty((g, p, 3))
        self.rot_t = np.empty((g, 3, 3))
        self.homogeneous: np.ndarray | None = None
        if p > _HOMOGENEOUS_FROM:
            self.homogeneous = np.ones((p, 4))
            self.transform = np.empty((g, 4, 3))
        if shapes._has_cyl:
            inv = np.where(np.isfinite(shapes._cyl_radius), 1.0 / shapes._cyl_radius, 0.0)
            self.inv_cyl_radius = full(np.column_stack([inv, inv, np.zeros(g)]))
            self.rho = np.empty((g, p, 3))


class PrimitiveDistance:
    """Signed distances from points to a fixed set of primitive shapes.

    Types and sizes are fixed at construction (all per-type parameters are precomputed); the
    poses are given at each call, so the shapes may move.

    Two implementations compute the same numbers (to rounding): the numpy code of this module,
    the readable reference, and a compiled kernel (:mod:`._kernels`, numba) that is much faster
    for small and large queries alike. With the numpy code, calls reuse internal buffers: the
    arrays returned by :meth:`__call__` are views that the next call overwrites (copy them to
    keep them), sized for the last number of points seen. The kernel returns fresh arrays.

    Args:
        types: (G,) MuJoCo geom types, each one of :data:`PRIMITIVE_TYPES`.
        sizes: (G, 3) MuJoCo geom sizes [m] (see the module docstring).
        jit: use the compiled kernel; None: when :func:`springskin._jit.jit_enabled`.

    Raises:
        SpringskinError: on a shape mismatch, an unsupported type or an invalid size.
    """

    def __init__(self, types: np.ndarray, sizes: np.ndarray, *, jit: bool | None = None) -> None:
        types = np.asarray(types)
        sizes = np.asarray(sizes, dtype=float)
        if types.ndim != 1:
            raise SpringskinError(f"types: expected shape (G,), got {types.shape}")
        n = types.shape[0]
        if sizes.shape != (n, 3):
            raise SpringskinError(f"sizes: expected shape ({n}, 3), got {sizes.shape}")
        if n and not np.issubdtype(types.dtype, np.integer):
            raise SpringskinError(f"types: expected integers, got dtype {types.dtype}")
        bad = [int(t) for t in types if int(t) not in PRIMITIVE_TYPES]
        if bad:
            valid = ", ".join(f"{v} ({k})" for k, v in sorted(_TYPE_NAMES.items()))
            raise SpringskinError(f"unsupported geom type {bad[0]}; valid: {valid}")
        self.types = types.astype(np.int64)
        self.sizes = sizes.copy()
        self.types.flags.writeable = False
        self.sizes.flags.writeable = False
        self.n_geoms = n

        lo = np.zeros((n, 3))
        hi = np.zeros((n, 3))
        radius = np.zeros(n)
        cyl_radius = np.full(n, np.inf)
        for g, (t, s) in enumerate(zip(self.types, self.sizes, strict=True)):
            used = {SPHERE: 1, CAPSULE: 2, CYLINDER: 2, BOX: 3, ELLIPSOID: 3, PLANE: 0}[int(t)]
            if not np.all(np.isfinite(s[:used])) or np.any(s[:used] < 0):
                raise SpringskinError(
                    f"sizes[{g}]: expected finite non-negative {_TYPE_NAMES[int(t)]} size, "
                    f"got {s[:used].tolist()}"
                )
            if t == SPHERE:
                radius[g] = s[0]
            elif t == CAPSULE:
                radius[g] = s[0]
                lo[g, 2], hi[g, 2] = -s[1], s[1]
            elif t == BOX:
                lo[g], hi[g] = -s, s
            elif t == PLANE:
                lo[g] = -np.inf
                hi[g] = (np.inf, np.inf, 0.0)
            elif t == CYLINDER:
                if s[0] <= 0:
                    raise SpringskinError(f"sizes[{g}]: cylinder radius must be > 0, got {s[0]}")
                lo[g] = (-np.inf, -np.inf, -s[1])
                hi[g] = (np.inf, np.inf, s[1])
                cyl_radius[g] = s[0]
            elif t == ELLIPSOID and np.any(s <= 0):
                raise SpringskinError(f"sizes[{g}]: ellipsoid semi-axes must be > 0, got {s}")
            # Ellipsoids keep a point core here; their entries are overwritten afterwards.
        self._lo = lo
        self._hi = hi
        self._radius = radius
        self._cyl_radius = cyl_radius
        self._has_cyl = bool(np.any(self.types == CYLINDER))
        self._ell = np.flatnonzero(self.types == ELLIPSOID)
        if self._ell.size:
            e = self.sizes[self._ell]
            order = np.argsort(-e, axis=1, kind="stable")
            self._ell_order = order  # sorted axis j is original axis order[:, j]
            self._ell_axes = np.take_along_axis(e, order, axis=1)  # descending semi-axes
        self._buf: _Buffers | None = None
        self.jit = jit_enabled() if jit is None else bool(jit)
        # The backend, chosen once: the compiled kernel or the numpy reference.
        self._query = self._query_kernel if self.jit else self._query_numpy
        if self.jit:
            from springskin.sensing import _kernels

            self._kernels = _kernels
            ell = self._ell.size > 0
            self._par, self._ints = _kernels.shape_tables(
                self.types,
                self.sizes,
                self._lo,
                self._hi,
                self._radius,
                self._cyl_radius,
                self._ell_axes if ell else None,
                self._ell_order if ell else None,
            )

    def __repr__(self) -> str:
        counts = {name: int(np.count_nonzero(self.types == t)) for t, name in _TYPE_NAMES.items()}
        shown = ", ".join(f"{k}={v}" for k, v in counts.items() if v)
        return f"PrimitiveDistance(n_geoms={self.n_geoms}, {shown or 'empty'}, jit={self.jit})"

    @property
    def kernel_tables(self) -> tuple[np.ndarray, np.ndarray]:
        """``(par, ints)``: the shapes as the compiled kernels read them (jit only)."""
        return self._par, self._ints

    def _buffers(self, n_points: int) -> _Buffers:
        buf = self._buf
        if buf is None or buf.n_points != n_points:
            buf = self._buf = _Buffers(self, n_points)
        return buf

    def __call__(self, points: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> Nearest:
        """Nearest surface points of every shape for every point.

        Args:
            points: (P, 3) query points in the world frame [m].
            pos: (G, 3) shape origins in the world frame [m] (MuJoCo ``geom_xpos``).
            rot: (G, 3, 3) shape rotations, local to world (MuJoCo ``geom_xmat`` reshaped).

        Returns:
            The :class:`Nearest` answer in (P, G) layout: views of internal buffers with the
            numpy code, fresh arrays with the kernel.

        Raises:
            SpringskinError: on a shape mismatch.
        """
        self._check(points, pos, rot)
        return self._query(points, pos, rot)

    def _query_kernel(self, points: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> Nearest:
        """:meth:`__call__` with the compiled kernel (checked arguments)."""
        f64 = np.float64
        return Nearest(
            *self._kernels.nearest_points(
                np.ascontiguousarray(points, dtype=f64),
                np.ascontiguousarray(pos, dtype=f64),
                np.ascontiguousarray(rot, dtype=f64).reshape(-1, 9),
                self._par,
                self._ints,
            )
        )

    def _query_numpy(self, points: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> Nearest:
        """:meth:`__call__` with the numpy reference (checked arguments)."""
        b = self._compute(points, pos, rot)
        point = np.multiply(b.signed3, b.direction, out=b.point)
        np.add(point, points, out=point)
        return Nearest(b.signed.T, point.transpose(1, 0, 2), b.direction.transpose(1, 0, 2))

    def _check(self, points: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> None:
        g = self.n_geoms
        if points.ndim != 2 or points.shape[1] != 3:
            raise SpringskinError(f"points: expected shape (P, 3), got {points.shape}")
        if pos.shape != (g, 3) or rot.shape != (g, 3, 3):
            raise SpringskinError(
                f"pos, rot: expected shapes ({g}, 3) and ({g}, 3, 3), got {pos.shape} and "
                f"{rot.shape}"
            )

    def _compute(self, points: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> _Buffers:
        """Run the query without checks.

        Returns:
            The buffers, holding the (G, P) signed distances ``signed``, the same repeated over
            a last axis of 3 ``signed3`` and the (G, P, 3) world directions ``direction``.
        """
        b = self._buf
        if b is None or b.n_points != points.shape[0]:
            b = self._buffers(points.shape[0])
        if b.signed.size == 0:
            return b
        x = b.local
        if b.homogeneous is None:
            np.subtract(points, pos[:, None, :], out=b.rel)
            np.matmul(b.rel, rot, out=x)
        else:
            # Many points: [p 1] @ [R; -pos^T R] avoids a slow broadcast subtraction.
            h, t = b.homogeneous, b.transform
            np.copyto(h[:, :3], points)
            np.copyto(t[:, :3], rot)
            np.matmul(pos[:, None, :], rot, out=t[:, 3:4])
            np.negative(t[:, 3], out=t[:, 3])
            np.matmul(h, t, out=x)

        # Clamp to the core box; for cylinders also clamp radially to the disc:
        # (x, y) / max(1, rho / r), with 1/r = 0 for the other shapes and the z slot.
        near = np.maximum(x, b.lo, out=b.near)
        np.minimum(near, b.hi, out=near)
        if self._has_cyl:
            rho = b.rho
            np.multiply(x, x, out=rho)
            np.matmul(rho, _XY_SUM, out=b.sq)
            np.sqrt(b.sq, out=rho)
            np.multiply(rho, b.inv_cyl_radius, out=rho)
            np.maximum(rho, 1.0, out=rho)
            np.divide(near, rho, out=near)
        diff = np.subtract(near, x, out=b.diff)
        np.multiply(diff, diff, out=b.sq)
        dist3 = np.matmul(b.sq, _ONES33, out=b.dist3)
        np.sqrt(dist3, out=dist3)
        inward = b.inward
        signed3 = np.subtract(dist3, b.radius, out=b.signed3)
        if dist3.min() > _ON_SURFACE:
            # Every point is outside every core: v = (near - x) / |near - x|.
            np.divide(diff, dist3, out=inward)
        else:
            outside = dist3 > _ON_SURFACE
            np.divide(diff, dist3, out=inward, where=outside)
            self._inside_core(np.nonzero(~outside[..., 0]), x, inward, signed3)
        if self._ell.size:
            self._ellipsoids(x, inward, signed3)
        # World frame: R v, i.e. v @ R^T for row vectors.
        np.copyto(b.rot_t, rot.transpose(0, 2, 1))
        np.matmul(inward, b.rot_t, out=b.direction)
        np.copyto(b.signed, signed3[..., 0])
        return b

    def _inside_core(
        self,
        idx: tuple[np.ndarray, np.ndarray],
        x: np.ndarray,
        inward: np.ndarray,
        signed3: np.ndarray,
    ) -> None:
        """Points inside (or on) a core leave through the nearest face (the rare path)."""
        gi = idx[0]
        xi = x[idx]  # (K, 3)
        lo = self._lo[gi]
        hi = self._hi[gi]
        cyl = self.types[gi] == CYLINDER
        # A cylinder's radial coordinate is treated as a first axis bounded by [-r, r].
        rho = np.hypot(xi[:, 0], xi[:, 1])
        coords = xi.copy()
        coords[cyl, 0] = rho[cyl]
        coords[cyl, 1] = 0.0
        r_cyl = self._cyl_radius[gi[cyl]]
        lo[cyl, 0], hi[cyl, 0] = -r_cyl, r_cyl
        up = hi - coords
        down = coords - lo
        depth = np.minimum(up, down)
        k = np.argmin(depth, axis=1)
        rows = np.arange(k.size)
        n = np.zeros_like(xi)
        n[rows, k] = np.where(up[rows, k] <= down[rows, k], 1.0, -1.0)
        if np.any(cyl):
            # Back from (rho, 0, z) to (x, y, z); on the axis the radial direction is +x.
            on_axis = rho[cyl] == 0.0
            safe = np.where(on_axis, 1.0, rho[cyl])
            c = np.where(on_axis, 1.0, xi[cyl, 0] / safe)
            s = np.where(on_axis, 0.0, xi[cyl, 1] / safe)
            a = n[cyl, 0]
            n[cyl, 0] = a * c
            n[cyl, 1] = a * s
        inward[idx] = -n
        signed3[idx] = (-depth[rows, k] - self._radius[gi])[:, None]

    def _ellipsoids(self, x: np.ndarray, inward: np.ndarray, signed3: np.ndarray) -> None:
        """Overwrite the ellipsoids' entries with their exact nearest points."""
        ell = self._ell
        xl = x[ell]  # (E, P, 3)
        order = np.broadcast_to(self._ell_order[:, None, :], xl.shape)
        e = np.broadcast_to(self._ell_axes[:, None, :], xl.shape)
        y = np.abs(np.take_along_axis(xl, order, axis=2))
        qs = _ellipsoid_first_octant(y.reshape(-1, 3), e.reshape(-1, 3)).reshape(xl.shape)
        q = np.empty_like(qs)
        np.put_along_axis(q, order, qs, axis=2)
        q = np.where(xl < 0, -q, q)
        axes = self.sizes[ell][:, None, :]
        n = q / (axes * axes)
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        depth = np.linalg.norm(xl - q, axis=-1)
        inside = np.sum((xl / axes) ** 2, axis=-1) < 1.0
        inward[ell] = -n
        signed3[ell] = np.where(inside, -depth, depth)[..., None]


def _ellipsoid_first_octant(y: np.ndarray, e: np.ndarray) -> np.ndarray:
    r"""Nearest points on ellipsoids for points in the first octant.

    Args:
        y: (K, 3) non-negative point coordinates, axes sorted as ``e``.
        e: (K, 3) semi-axes in descending order [m].

    Returns:
        (K, 3) non-negative nearest surface points.

    The nearest point is :math:`x_i = e_i^2 y_i / (t + e_i^2)` for the largest root :math:`t` of
    :math:`\sum_i (e_i y_i / (t + e_i^2))^2 = 1`. With :math:`s = t + e_m^2` (:math:`e_m` the
    smallest semi-axis whose coordinate is non-zero) the root is searched by Newton's method on
    :math:`\phi(s) = h(s)^{-1/2} - 1`, which is concave and increasing, so iterates from the left
    stay left of the root; a geometric bisection of the bracket guarantees progress. A point with
    a zero coordinate on the smallest axis may instead have its nearest point off that plane
    (inside, near the centre); that case has a closed form.
    """
    e2 = e * e
    y = np.where(y < _ELL_SNAP * e[:, :1], 0.0, y)
    nonzero = y > 0
    q = np.zeros_like(y)

    # Closed form off the plane y_2 = 0 (inside only).
    den = e2[:, :2] - e2[:, 2:3]
    ok_den = den > 0
    xde = np.where(nonzero[:, :2], e[:, :2] * y[:, :2] / np.where(ok_den, den, 1.0), 0.0)
    valid = ~np.any(nonzero[:, :2] & ~ok_den, axis=1)
    discr = 1.0 - np.sum(xde * xde, axis=1)
    closed = ~nonzero[:, 2] & valid & (discr > 0)
    if np.any(closed):
        q[closed, :2] = e[closed, :2] * xde[closed]
        q[closed, 2] = e[closed, 2] * np.sqrt(discr[closed])

    gen = np.flatnonzero(~closed)
    if gen.size == 0:
        return q
    yg, eg, e2g = y[gen], e[gen], e2[gen]
    nz = nonzero[gen]
    m = np.where(nz[:, 2], 2, np.where(nz[:, 1], 1, 0))
    rows = np.arange(gen.size)
    em, ym, em2 = eg[rows, m], yg[rows, m], e2g[rows, m]
    off = np.maximum(e2g - em2[:, None], 0.0)  # s_i = s + off_i >= s for the non-zero axes
    a2 = (eg * yg) ** 2

    def phi_and_step(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        si = s[:, None] + off
        terms = a2 / (si * si)
        h = np.sum(terms, axis=1)
        dh = np.sum(terms / si, axis=1)  # -h'(s) / 2
        phi = 1.0 / np.sqrt(h) - 1.0
        # phi' = h^{-3/2} * dh  ->  Newton: s - phi / phi'
        return phi, s - phi * h * np.sqrt(h) / dh

    s = em * ym  # phi(s) <= 0 (the m-th term alone reaches 1)
    sb = eg[:, 0] * np.linalg.norm(yg, axis=1)  # phi(sb) >= 0
    _, newton = phi_and_step(s)
    for _ in range(_ELL_MAX_ITER):
        if np.all(newton - s <= _ELL_TOL * s) or np.all(sb - s <= _ELL_TOL * sb):
            break
        geo = np.sqrt(s * sb)
        c = np.where(newton >= geo, newton, geo)
        phi_c, newton_c = phi_and_step(c)
        left = phi_c <= 0
        s = np.where(left, c, s)
        sb = np.where(left, sb, c)
        newton = np.where(left, newton_c, newton)
    root = np.minimum(np.maximum(newton, s), sb)
    q[gen] = e2g * yg / (root[:, None] + off)
    return q


def point_distances(
    points: np.ndarray,
    types: np.ndarray,
    sizes: np.ndarray,
    pos: np.ndarray,
    rot: np.ndarray,
    *,
    jit: bool | None = None,
) -> Nearest:
    """Signed distances, nearest points and directions from points to primitive shapes.

    A one-shot convenience around :class:`PrimitiveDistance`; the result owns its arrays.

    Args:
        points: (P, 3) query points in the world frame [m].
        types: (G,) MuJoCo geom types (plane, sphere, capsule, ellipsoid, cylinder, box).
        sizes: (G, 3) MuJoCo geom sizes [m].
        pos: (G, 3) shape origins in the world frame [m].
        rot: (G, 3, 3) shape rotations, local to world.
        jit: use the compiled kernel; None: when :func:`springskin._jit.jit_enabled`.

    Returns:
        The :class:`Nearest` answer in (P, G) layout.

    Raises:
        SpringskinError: on a shape mismatch, an unsupported type or an invalid size.
    """
    query = PrimitiveDistance(types, sizes, jit=jit)
    res = query(
        np.asarray(points, dtype=float),
        np.asarray(pos, dtype=float),
        np.asarray(rot, dtype=float),
    )
    if query.jit:
        return res
    return Nearest(res.distance.copy(), res.point.copy(), res.direction.copy())
