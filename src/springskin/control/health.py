r"""The skin's health: stuck sensors, ghost returns, stale readings, and a blind side.

A reading the law trusts must be one the sensor took now of what is there. Five checks run
before the law sees a tick's readings (:meth:`SkinHealth.check_empty` and
:meth:`SkinHealth.filter`), each answering one fault:

- **Stale or future stamps** (a drifting clock, a stalled bus): a reading whose age is above
  ``max_age_s``, or below ``-max_age_s`` (a stamp ahead of the host's clock), fails (NaN).
- **Stuck** (a sensor repeating one value): for a finite reading :math:`d_k` along the unit
  vector :math:`v_k`, the robot's own motion changes it by

  .. math:: \delta_k = -v_k^\top J_{s_k}(q)\, \Delta q

  per tick (a standing obstacle; :math:`\Delta q` the joint motion since the last tick). While
  the reading stays within ``stuck_tol_m`` of the value it last changed to, the controller sums
  :math:`|\sum \delta_k|`; past ``stuck_motion_m`` the sensor is *stuck*: it fails (NaN) until
  its reading moves again by more than ``stuck_tol_m``. A reading of "nothing seen" (inf) is
  never called stuck: in free space it legitimately stays inf (see the reliability page).
- **Stuck at "nothing seen"** (with a memory, :meth:`SkinHealth.check_empty`): a frame with
  no finite zone contradicts what a sensor's last frame that saw something (any sensor's,
  its own included) returned at most ``empty_confirm_s`` before, when such a return, as a
  ball of its zone's width plus ``empty_speed`` times its age, lies wholly in the frame's
  field of view and nearer than it saw free; ``empty_frames`` such frames in a row and the
  sensor is *empty*: failed until it sees something. A contradicted frame is withheld from
  the memory.
- **Ghosts** (crosstalk, sunlight: a near return that is not there): a reading nearer than
  the last accepted frame's by more than ``ghost_jump_m`` (the previous frame's "nothing
  seen" counts as ``ghost_range_m``) is held back (the law sees the last accepted frame's
  distance) until ``ghost_frames`` frames in a row agree (each no farther than the held one
  plus ``ghost_agree_m``, and not nearer than it by more than ``ghost_jump_m``; an obstacle
  closing in is nearer still), or at the first agreeing frame ``ghost_hold_s`` after the
  jump; a frame that does not agree ends the hold. A ghost of fewer than ``ghost_frames``
  frames never reaches a spring; a real obstacle that appears that suddenly is acted on
  :math:`\min((\text{ghost\_frames} - 1) T, \lceil \text{ghost\_hold\_s} / T \rceil T)`
  later (:math:`T` the frame period: 2 ms for ideal sensors, 33 ms for the VL53L5CX 4x4
  zones, 67 ms for the 8x8). An obstacle entering a cone from its far end, at most its
  closing speed times a frame nearer per frame, passes unchanged.
- **Blind side** (a sensor failed, stuck or dead for ``blind_after_s`` in a row): the command
  may not move that sensor's point along its own normal :math:`n_k`, into the cone it can no
  longer see: with the row :math:`a_k = n_k^\top J_{s_k}`, a command with
  :math:`a_k \dot q > 0` loses that part, :math:`\dot q \leftarrow \dot q - a_k^+ (a_k \dot
  q)` (then the speed and position limits again). The robot may still move sideways and away.

A failed, stuck, empty, contradicted or held sensor's zone frame is withheld from the memory
that tick (its zones NaN: they neither place nor clear points), so a stuck value or a stuck
"nothing" never clears what other sensors saw, and a ghost is not remembered.

:meth:`SkinHealth.report` gives, per sensor, its state now and counts over the run: ticks
failed, ticks stuck, ghost frames held back, ticks blind-guarded, ticks stale, ticks empty.
The filter is a compiled tick beside its numpy reference; :meth:`SkinHealth.check_empty` is
numpy on both backends (it runs on new "nothing seen" frames only, over the sensors' last
returns of the last ``empty_confirm_s``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from springskin._jit import jit_enabled
from springskin.control.memory import SkinMemory, ZoneFrames, sensor_basis
from springskin.errors import InvalidParameter

__all__ = ["HealthParams", "SkinHealth", "SensorHealth"]

#: Two sample times closer than this [s] are one frame's (``t - age`` rounds).
TIME_TOL = 1e-9


@dataclass(frozen=True)
class HealthParams:
    """The health checks' parameters (see the module).

    Attributes:
        max_age_s: a reading older than this fails [s] (inf: ages not checked).
        stuck_tol_m: a reading within this of its last value has not changed [m].
        stuck_motion_m: own motion along the reading that calls an unchanged one stuck [m].
        ghost_jump_m: a reading this much nearer than the last frame's is held a frame [m].
        ghost_agree_m: the next frame confirms it when no farther than it plus this [m].
        ghost_range_m: the farthest "nothing seen" counts as for that comparison [m] (the
            sensor's range when shorter).
        ghost_frames: the frames in a row (the jump's included) that must agree before a
            near jump is taken (2: a single-frame hold).
        ghost_hold_s: the longest a near jump is held [s]: taken at the first agreeing
            frame this long after the jump, however few frames agreed.
        empty_frames: the frames in a row a sensor's "nothing seen" must contradict the
            memory before the sensor fails as stuck at "nothing".
        empty_confirm_s: a remembered point contradicts "nothing seen" only when it was
            seen this recently [s] (before the frame's sample time).
        empty_speed: the assumed bound on obstacle speeds of that check [m/s]: a point seen
            a time e ago may have moved this times e.
        blind_after_s: a sensor failed this long guards its side [s] (inf: no guard).
        stuck: run the stuck check.
        ghosts: run the ghost filter.
        empty: run the check of "nothing seen" against the memory.
    """

    max_age_s: float = 0.25
    stuck_tol_m: float = 0.002
    stuck_motion_m: float = 0.05
    ghost_jump_m: float = 0.25
    ghost_agree_m: float = 0.05
    ghost_range_m: float = 1.0
    blind_after_s: float = 0.1
    ghost_frames: int = 3
    ghost_hold_s: float = 0.05
    empty_frames: int = 3
    empty_confirm_s: float = 0.1
    empty_speed: float = 0.5
    stuck: bool = True
    ghosts: bool = True
    empty: bool = True

    def __post_init__(self) -> None:
        for name in ("max_age_s", "stuck_tol_m", "stuck_motion_m", "ghost_jump_m", "ghost_agree_m",
                     "ghost_range_m", "blind_after_s", "ghost_hold_s",
                     "empty_confirm_s", "empty_speed"):  # fmt: skip
            v = getattr(self, name)
            if not (isinstance(v, int | float) and not isinstance(v, bool)) or not v > 0:
                raise InvalidParameter(f"health.{name}", f"a number > 0, got {v!r}")
            if math.isnan(v):
                raise InvalidParameter(f"health.{name}", "a number > 0, got nan")
        for name, least in (("ghost_frames", 2), ("empty_frames", 1)):
            v = getattr(self, name)
            if not (isinstance(v, int) and not isinstance(v, bool)) or v < least:
                raise InvalidParameter(f"health.{name}", f"an integer >= {least}, got {v!r}")


@dataclass(frozen=True)
class SensorHealth:
    """One sensor's health: its state now and its counts [ticks, frames] over the run."""

    name: str
    state: str
    failed_ticks: int
    stuck_ticks: int
    ghost_frames: int
    blind_ticks: int
    stale_ticks: int = 0
    empty_ticks: int = 0

    @property
    def ok(self) -> bool:
        """True when nothing went wrong with it in the run."""
        return self.state == "ok" and not (
            self.failed_ticks
            or self.stuck_ticks
            or self.ghost_frames
            or self.blind_ticks
            or self.empty_ticks
        )


@dataclass
class SkinHealth:
    """The health checks of N sensors (state kept between ticks; :meth:`reset` clears it).

    Args:
        n: number of sensors.
        params: the checks' parameters.
        names: the sensors' names (for :meth:`report`).
        ranges: (N,) the sensors' ranges [m]: "nothing seen" counts as this for the ghost
            filter; ``ghost_range_m`` for every sensor when None.
        jit: the compiled tick (:mod:`springskin.control._health_kernel`); False: the numpy
            reference; None: when :func:`springskin._jit.jit_enabled`.
    """

    n: int
    params: HealthParams = field(default_factory=HealthParams)
    names: tuple[str, ...] = ()
    ranges: np.ndarray | None = None
    jit: bool | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.params, HealthParams):
            raise InvalidParameter("health", f"a HealthParams, got {type(self.params).__name__}")
        if not self.names:
            self.names = tuple(f"sensor_{k}" for k in range(self.n))
        n = self.n
        rng = np.full(n, self.params.ghost_range_m)
        if self.ranges is not None:
            rng = np.minimum(np.asarray(self.ranges, float), rng)
        # the state in two records (the compiled tick takes them whole), named by views
        F = self._F = np.empty((11, n))
        B = self._B = np.zeros((7, n), bool)
        self.d, self._ref, self._moved, self._last = F[0], F[1], F[2], F[3]
        self._pending, self._st, self._failed_since, self._range = F[4], F[5], F[6], F[7]
        self._no_age, self._agreed, self._held_t = F[8], F[9], F[10]
        self._range[:] = rng
        self._ref[:], self._moved[:], self._last[:] = np.nan, 0.0, rng
        self._pending[:], self._st[:], self._failed_since[:] = np.nan, np.nan, np.inf
        self._no_age[:] = 0.0
        self._agreed[:], self._held_t[:] = 0.0, np.nan
        self.valid, self.withhold, self.stuck, self._held, self.blind = B[:5]
        #: stuck at "nothing seen" (failed until a frame sees something); this frame's
        #: "nothing" contradicts the memory (withheld from it)
        self.empty, self.suspect = B[5], B[6]
        self._zframe = np.full(n, -1, np.int64)  # the last zone frame looked at
        self._empty_n = np.zeros(n, np.int64)  # contradicted frames in a row
        # each sensor's last frame that saw something (check_empty): sample time, returns
        self._lf_t = np.full(n, -np.inf)
        self._lf_pts: np.ndarray | None = None
        self._lf_rad = self._lf_ok = None
        self._q = np.zeros(0)  # the last tick's q (sized at the first)
        self._delta = np.empty(n)
        # failed, stuck, ghost, blind, stale, empty
        self.counts = np.zeros((6, n), np.int64)
        p = self.params
        self._fpar = np.array(
            [
                p.max_age_s,
                p.stuck_tol_m,
                p.stuck_motion_m,
                p.ghost_jump_m,
                p.blind_after_s,
                p.ghost_agree_m,
                p.ghost_hold_s,
                float(p.ghost_frames),
            ]  # fmt: skip
        )
        self._ipar = np.array([int(p.stuck), int(p.ghosts), 0, 0, 0, 0], np.int64)
        if self.jit is None:
            self.jit = jit_enabled()
        self._filter = self._filter_kernel if self.jit else self._filter_numpy
        if self.jit:
            from springskin.control import _health_kernel

            self._kern = _health_kernel.tick

    def __repr__(self) -> str:
        return f"SkinHealth(n={self.n}, {self.params!r})"

    def reset(self) -> None:
        """Forget the state and the counts."""
        self.__post_init__()

    def filter(
        self,
        t: float,
        q: np.ndarray,
        distance: np.ndarray,
        direction: np.ndarray,
        valid: np.ndarray,
        age: np.ndarray | None,
        jac: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """This tick's readings as the law may use them.

        Args:
            t: time [s].
            q: (n,) joint positions [m, rad].
            distance: (N,) [m]; inf nothing seen, NaN failed.
            direction: (N, 3) unit vectors towards the obstacles.
            valid: (N,) bool.
            age: (N,) the readings' ages [s]; None: every reading new this tick (age 0).
            jac: (N, 3, n) the sensor points' Jacobians.

        Returns:
            ``(distance, valid)``: buffers owned by this object (overwritten next tick).
        """
        if self._q.shape != q.shape:
            self._q = np.zeros(q.shape)
            self._ipar[2] = 0
        self._filter(t, q, distance, direction, valid, age, jac)
        return self.d, self.valid

    def _filter_kernel(self, t, q, distance, direction, valid, age, jac) -> None:
        """:meth:`filter` with the compiled tick."""
        ip = self._ipar
        ip[3] = age is not None
        self._kern(
            float(t), q, distance, direction, valid, self._no_age if age is None else age,
            jac, self._fpar, ip, self._F, self._B, self._q, self.counts,
        )  # fmt: skip

    def _filter_numpy(self, t, q, distance, direction, valid, age, jac) -> None:
        """:meth:`filter` in numpy (the reference of the compiled tick)."""
        p = self.params
        d, ok = self.d, self.valid
        np.copyto(d, distance)
        np.logical_and(valid, ~np.isnan(distance), out=ok)
        ok &= ~self.empty  # stuck at "nothing seen" (check_empty)
        cnt = self.counts
        if age is not None:
            stale = np.abs(age) > p.max_age_s
            stale &= ok
            if stale.any():
                ok[stale] = False
                cnt[4] += stale
        # new frames: the sample time moved (every tick without ages)
        if age is None:
            new = np.ones(self.n, bool)
        else:
            with np.errstate(invalid="ignore"):  # no reading yet: age inf
                st = t - age
                new = ~(np.abs(st - self._st) <= TIME_TOL)  # NaN: the first
            self._st[new] = st[new]
        if p.stuck:
            self._stuck_check(q, d, direction, ok, jac, new)
        if p.ghosts:
            self._ghost_filter(t, d, ok, new)
        d[~ok] = np.nan
        self._q[:] = q
        self._ipar[2] = 1
        failed = ~ok
        self._failed_since[ok] = np.inf
        first = failed & np.isinf(self._failed_since)
        self._failed_since[first] = t
        self.blind[:] = failed & (t - self._failed_since >= p.blind_after_s)
        np.logical_or(failed, self._held, out=self.withhold)
        self.withhold |= self.suspect
        cnt[0] += failed
        cnt[5] += self.empty
        cnt[1] += self.stuck
        cnt[3] += self.blind
        self._ipar[4] = self.blind.any()
        self._ipar[5] = self.withhold.any()

    def check_empty(
        self,
        frames: ZoneFrames | None,
        memory: SkinMemory,
        pos: np.ndarray,
        normal: np.ndarray,
        occluders: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> None:
        """Check each new "nothing seen" frame against what was seen (before :meth:`filter`).

        A sensor's new zone frame with no finite zone and some no-target zone (inf)
        *contradicts* what was seen when a return of a sensor's last frame that saw
        something (any sensor's, this one's included), taken at most ``empty_confirm_s``
        before this frame, lies inside the clearing cone of one of this frame's inf zones,
        nearer than what that zone saw free (its reach less the clear margin; for a sensor
        whose self-returns are masked, up to the nearest of the robot's other bodies in the
        zone, see ``occluders``), with a margin: the width of the return's own zone at its
        distance (the surface is somewhere in that zone) plus ``empty_speed`` times its age.
        Both frames are placed with the sensor poses at their sample times (the memory's
        pose ring). A surface there, moving no faster than ``empty_speed``, is still in the
        zone: the zone should have seen it or something in front of it. A contradicted frame
        is withheld from the memory (its "nothing" rays do not clear what was seen);
        ``empty_frames`` contradicted frames in a row and the sensor is *empty* (stuck at
        "nothing seen"): failed until a frame of it sees something.

        Args:
            frames: the newest zone frame of each sensor (None: no zone data this tick).
            memory: the controller's memory (its zone geometry and its pose ring).
            pos: (N, 3) the sensor positions now [m].
            normal: (N, 3) their outward normals now.
            occluders: the robot's own geoms, for sensors whose self-returns are masked
                (a no-target zone may be one whose rays stopped at the robot):
                ``(centre, radius, body, sensor_body)``, (G, 3) [m] and (G,) [m] spheres
                that contain them, (G,) their bodies, (N,) the body each sensor sits on.
                Such a sensor's zone counts as free only up to the nearest sphere of
                another body that meets its cone; None: only up to ``empty_reach``.
        """
        self.suspect[:] = False
        if frames is None or not self.params.empty:
            return
        fresh = (frames.frame >= 0) & (frames.frame != self._zframe)
        if not fresh.any():
            return
        z = frames.zones
        zmask = np.isinf(z)
        seen = np.isfinite(z).any(axis=1)
        blank = fresh & ~seen & zmask.any(axis=1)
        some = fresh & seen
        self._zframe[fresh] = frames.frame[fresh]
        # a frame that sees something: the run of "nothing" ends, and so does "empty"
        self._empty_n[some] = 0
        self.empty[some] = False
        ts = frames.sample_t
        p, mp = self.params, memory.params
        # each sensor's last frame that saw something: its returns as balls in the world,
        # placed with the pose at its sample time, each as wide as its zone at that distance
        if self._lf_pts is None or self._lf_pts.shape[1] != z.shape[1]:
            zn = z.shape[1]
            self._lf_pts = np.zeros((self.n, zn, 3))
            self._lf_rad = np.zeros((self.n, zn))
            self._lf_ok = np.zeros((self.n, zn), bool)
        sin_spread = np.sqrt(np.maximum(1.0 - memory.cos_spread**2, 0.0))
        for j in np.flatnonzero(some):
            sj, nj = self._pose(memory, j, ts[j], pos, normal)
            fin = np.isfinite(z[j]) & (z[j] <= memory.reach[j])
            dz = np.where(fin, z[j], 0.0)
            self._lf_pts[j] = sj + dz[:, None] * (memory.axes[j] @ sensor_basis(nj))
            self._lf_rad[j] = dz * sin_spread[j]
            self._lf_ok[j] = fin
            self._lf_t[j] = ts[j]
        if not blank.any():
            return
        for k in np.flatnonzero(blank):
            hit = False
            el = ts[k] - self._lf_t  # how long before this frame each sensor's was taken
            src = (el >= -TIME_TOL) & (el <= p.empty_confirm_s)
            if src.any():
                ok = self._lf_ok[src]
                P = self._lf_pts[src][ok]
                # how far the surface can be from the point: its zone's width there, and how
                # far an obstacle at empty_speed moved since
                rad = (self._lf_rad[src] + p.empty_speed * np.maximum(el[src], 0.0)[:, None])[ok]
                sk, nk = self._pose(memory, k, ts[k], pos, normal)
                basis = sensor_basis(nk)
                dirs = memory.axes[k] @ basis  # (Z, 3)
                free = self._free_reach(k, memory, sk, dirs, occluders).min()
                rel = (P - sk) @ basis.T  # in the sensor's frame
                dist = np.sqrt(np.einsum("ij,ij->i", rel, rel))
                near = (dist > rad) & (dist + rad < free - mp.clear_margin)
                if near.any():
                    u, sr = rel[near] / dist[near, None], rad[near] / dist[near]
                    hit = self._in_view(k, memory, u, sr, zmask[k])
            if hit:
                self.suspect[k] = True
                self._empty_n[k] += 1
                if self._empty_n[k] >= p.empty_frames:
                    self.empty[k] = True
            else:
                self._empty_n[k] = 0

    @staticmethod
    def _in_view(k, memory, u, sr, inf) -> bool:
        """Some ball lies in sensor k's field of view, in its no-target zones only.

        The field of view: the square pyramid its no-target zones tile (each zone a square
        of half side its clearing angle), half-angle the largest zone axis angle plus its
        clearing angle, along x and y. A ball (unit direction u in the sensor's frame,
        angular radius asin(sr)) is in it when at least that far from each of its four side
        planes, and meets no zone that is not no-target (that zone's circumscribing cone).
        """
        ax = memory.axes[k]
        use = inf  # the zones that read "nothing" span it (the others are NaN)
        clear = np.arccos(memory.cos_clear[k])
        hx = np.max(np.abs(np.arctan2(ax[use, 0], ax[use, 2])) + clear[use])
        hy = np.max(np.abs(np.arctan2(ax[use, 1], ax[use, 2])) + clear[use])
        ch, sh = np.cos([hx, hy]), np.sin([hx, hy])
        # the signed sine of the angle to each side plane (negative inside)
        side = np.stack(
            [
                ch[0] * u[:, 0] - sh[0] * u[:, 2],
                -ch[0] * u[:, 0] - sh[0] * u[:, 2],
                ch[1] * u[:, 1] - sh[1] * u[:, 2],
                -ch[1] * u[:, 1] - sh[1] * u[:, 2],
            ]
        )
        ok = (side <= -sr[None, :]).all(axis=0)
        bad = ~inf
        if bad.any():  # a failed zone: the ball must not meet it
            ang = np.arccos(np.clip(u @ ax[bad].T, -1.0, 1.0))
            ok &= (ang - np.arcsin(sr)[:, None] > np.arccos(memory.cos_spread[k, bad])).all(1)
        return bool(ok.any())

    @staticmethod
    def _pose(memory, k, ts, pos, normal) -> tuple[np.ndarray, np.ndarray]:
        """Sensor k's position and normal at time ts (now when not in the memory's ring)."""
        pose = memory._pose_at(k, ts) if memory._ipar[1] else None
        if pose is None or ts > memory.hist_t[int(memory._ipar[0])] + TIME_TOL:
            return pos[k], normal[k]
        return pose

    @staticmethod
    def _free_reach(k, memory, s, dirs, occluders) -> np.ndarray:
        """(Z,) how far each zone of sensor k that reads "nothing" saw free [m].

        Its reach, or its empty reach when its self-returns are masked; with the robot's
        geoms (``occluders``), a masked sensor's zone sees free up to the nearest sphere of
        another body that meets the zone's circumscribing cone (a sphere's near side along
        the line to its centre: nearer than any point of the geom in the cone).
        """
        reach = float(memory.reach[k])
        if memory.empty_reach[k] >= reach or occluders is None:
            return np.full(dirs.shape[0], float(memory.empty_reach[k]))
        centre, radius, body, sensor_body = occluders
        other = body != sensor_body[k]
        rel = centre[other] - s
        r = radius[other]
        dist = np.sqrt(np.einsum("ij,ij->i", rel, rel))
        inside = dist <= r
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = (rel @ dirs.T) / dist[:, None]
            half = np.arcsin(np.minimum(r / dist, 1.0))  # the sphere's half-angle
            ang = np.arccos(np.clip(cos, -1.0, 1.0)) - half[:, None]
        meets = inside[:, None] | (ang <= np.arccos(memory.cos_spread[k])[None, :])
        near = np.where(meets, np.maximum(dist - r, 0.0)[:, None], np.inf)
        return np.minimum(near.min(axis=0, initial=np.inf), reach)

    @property
    def any_blind(self) -> bool:
        """A sensor guards its side this tick (:meth:`guard` has work)."""
        return bool(self._ipar[4])

    @property
    def any_withheld(self) -> bool:
        """A sensor's frame is kept from the memory this tick."""
        return bool(self._ipar[5])

    def _stuck_check(self, q, d, direction, ok, jac, new) -> None:
        p = self.params
        fin = ok & np.isfinite(d)
        moved = self._moved
        if self._ipar[2]:
            dq = q - self._q
            # delta_k = -v_k . (J_k dq): the change the robot's own motion makes
            np.einsum("ki,kij,j->k", direction, jac, dq, out=self._delta)
            moved -= self._delta
        # decided on new frames only: a held frame does not change between deliveries
        changed = new & ~(np.abs(d - self._ref) <= p.stuck_tol_m)  # NaN ref: changed
        reset = changed | ~fin
        self._ref[reset] = np.where(fin[reset], d[reset], np.nan)
        moved[reset] = 0.0
        decide = new | ~fin
        self.stuck[decide] = (fin & (np.abs(moved) > p.stuck_motion_m))[decide]
        ok[self.stuck] = False

    def _ghost_filter(self, t, d, ok, new) -> None:
        p = self.params
        rng = self._range
        cur = np.where(ok, np.minimum(d, rng), np.nan)
        held, agreed = self._held, self._agreed
        # a held reading is decided on each next frame: as near again -> one more frame
        # agrees; ghost_frames agreeing, or held ghost_hold_s -> accepted; farther -> dropped
        decide = held & new
        if decide.any():
            # a frame nearer than the held one by more than ghost_jump_m is a ghost on it:
            # it neither confirms nor ends the hold
            decide &= ~(cur < self._pending - p.ghost_jump_m)
            conf = decide & (cur <= self._pending + p.ghost_agree_m)
            agreed[conf] += 1.0
            take = conf & (
                (agreed >= p.ghost_frames) | (t - self._held_t >= p.ghost_hold_s - TIME_TOL)
            )
            held[take | (decide & ~conf)] = False
            self._last[take] = cur[take]
            keep = conf & ~take
            self._pending[keep] = cur[keep]
        jump = new & ok & (cur < self._last - p.ghost_jump_m) & ~held
        if jump.any():
            held |= jump
            self._pending[jump] = cur[jump]
            agreed[jump] = 1.0
            self._held_t[jump] = t
            self.counts[2] += jump
        # while held, the law sees the last accepted frame's distance
        if held.any():
            last = self._last[held]
            d[held] = np.where(last >= rng[held], np.inf, last)
        acc = new & ok & ~held
        self._last[acc] = cur[acc]
        fail = new & ~ok
        self._last[fail] = rng[fail]  # after a failure, compare to the range

    def guard(
        self,
        qdot: np.ndarray,
        normal: np.ndarray,
        jac: np.ndarray,
        q: np.ndarray,
        dt: float,
        qdot_max: np.ndarray,
        q_min: np.ndarray,
        q_max: np.ndarray,
    ) -> bool:
        """Take from the command what moves a blind sensor along its normal (in place).

        Returns:
            True when the command changed.
        """
        idx = np.flatnonzero(self.blind)
        if idx.size == 0:
            return False
        changed = False
        for _ in range(2):  # a second pass for rows the first one's later rows undid
            for k in idx:
                a = normal[k] @ jac[k]
                s = float(a @ qdot)
                aa = float(a @ a)
                if s > 1e-12 and aa > 1e-12:
                    qdot -= (s / aa) * a
                    changed = True
        if changed:
            np.clip(qdot, -qdot_max, qdot_max, out=qdot)
            np.clip(qdot, (q_min - q) / dt, (q_max - q) / dt, out=qdot)
        return changed

    def state(self) -> list[str]:
        """Each sensor's state now.

        ``ok``, ``failed``, ``stuck``, ``empty`` (stuck at "nothing seen"), ``ghost-held``,
        ``blind``.
        """
        out = []
        for k in range(self.n):
            if self.stuck[k]:
                s = "stuck"
            elif self.empty[k]:
                s = "empty"
            elif self.blind[k]:
                s = "blind"
            elif self._held[k]:
                s = "ghost-held"
            elif not self.valid[k]:
                s = "failed"
            else:
                s = "ok"
            out.append(s)
        return out

    def report(self) -> list[SensorHealth]:
        """Per sensor: its state now and its counts over the run."""
        c = self.counts
        return [
            SensorHealth(
                self.names[k],
                s,
                int(c[0, k]),
                int(c[1, k]),
                int(c[2, k]),
                int(c[3, k]),
                int(c[4, k]),
                int(c[5, k]),
            )  # fmt: skip
            for k, s in enumerate(self.state())
        ]
