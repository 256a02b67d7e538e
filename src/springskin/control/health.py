r"""The skin's health: stuck sensors, ghost returns, stale readings, and a blind side.

A reading the law trusts must be one the sensor took now of what is there. Four checks run
before the law sees a tick's readings (:meth:`SkinHealth.filter`), each answering one fault:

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
- **Ghosts** (crosstalk, sunlight: a near return that is not there): a reading nearer than
  the previous frame's by more than ``ghost_jump_m`` (the previous frame's "nothing seen"
  counts as ``ghost_range_m``) is held back for that frame (the law sees the previous
  frame's distance) and accepted when the next frame is as near (no farther than it plus
  ``ghost_agree_m``; an obstacle closing in is nearer still). A
  single-frame ghost never reaches a spring; a real obstacle that appears that suddenly is
  acted on one frame later (1 tick for ideal sensors, a measurement period for
  time-of-flight ones). An obstacle entering a cone from its far end, at most its closing
  speed times a frame nearer per frame, passes unchanged.
- **Blind side** (a sensor failed, stuck or dead for ``blind_after_s`` in a row): the command
  may not move that sensor's point along its own normal :math:`n_k`, into the cone it can no
  longer see: with the row :math:`a_k = n_k^\top J_{s_k}`, a command with
  :math:`a_k \dot q > 0` loses that part, :math:`\dot q \leftarrow \dot q - a_k^+ (a_k \dot
  q)` (then the speed and position limits again). The robot may still move sideways and away.

A failed, stuck or held sensor's zone frame is withheld from the memory that tick (its zones
NaN: they neither place nor clear points), so a stuck value never clears what other sensors
saw, and a ghost is not remembered.

:meth:`SkinHealth.report` gives, per sensor, its state now and counts over the run: ticks
failed, ticks stuck, ghost frames held back, ticks blind-guarded. Numpy only; the per-tick
work is a few array operations over the N sensors, on buffers allocated once.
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
        """Check each new "nothing seen" frame against the memory (before :meth:`filter`).

        A sensor's new zone frame with no finite zone and some no-target zone (inf)
        *contradicts* the memory when a point seen at most ``empty_confirm_s`` before the
        frame (a remembered one, or a return of another sensor's frame this tick) lies,
        with its radius plus ``empty_speed`` times its age, inside the clearing cone of one
        of the frame's inf zones and nearer than what that zone saw free (its reach, less
        the clear margin; for a sensor whose self-returns are masked, up to the nearest of
        the robot's other bodies in the zone, see ``occluders``). A surface point there,
        moving no faster than ``empty_speed``, is still in the zone: the zone should have
        seen it or something in front of it. A contradicted frame is withheld from the
        memory (its "nothing" rays do not clear the point); ``empty_frames`` contradicted
        frames in a row and the sensor is *empty* (stuck at "nothing seen"): failed until a
        frame of it sees something.

        Args:
            frames: the newest zone frame of each sensor (None: no zone data this tick).
            memory: the controller's memory (its points and its zone geometry).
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
        if not blank.any():
            return
        ts = frames.sample_t
        p, mp = self.params, memory.params
        # what the others saw: the remembered points, and this tick's returns (a frame
        # taken in the same update as this one, after it, would not be in the memory yet)
        alive = np.flatnonzero(memory.alive)
        P, R, T = [memory.pos[alive]], [memory.radius[alive]], [memory.seen_t[alive]]
        for j in np.flatnonzero(some):
            fin = np.isfinite(z[j]) & (z[j] <= memory.reach[j])
            if fin.any():
                dz = z[j, fin]
                dirs = memory.axes[j, fin] @ sensor_basis(normal[j])
                P.append(pos[j] + dz[:, None] * dirs)
                R.append(dz * memory.sin_spread[j, fin])
                T.append(np.full(dz.size, ts[j]))
        P, R, T = np.concatenate(P), np.concatenate(R), np.concatenate(T)
        for k in np.flatnonzero(blank):
            hit = False
            el = ts[k] - T  # how long ago each was seen, before this frame
            new_pts = (el >= -TIME_TOL) & (el <= p.empty_confirm_s)
            if new_pts.any():
                dirs = memory.axes[k] @ sensor_basis(normal[k])  # (Z, 3)
                free = self._free_reach(k, memory, pos[k], dirs, occluders)  # (Z,)
                rel = P[new_pts] - pos[k]
                # how far its surface can be from the point: its radius, and how far an
                # obstacle at empty_speed moved since
                rad = R[new_pts] + p.empty_speed * np.maximum(el[new_pts], 0.0)
                dist = np.sqrt(np.einsum("ij,ij->i", rel, rel))
                near = (dist > rad) & (dist + rad < free.max() - mp.clear_margin)
                if near.any():
                    rel, dist, rad = rel[near], dist[near], rad[near]
                    cos = (rel @ dirs.T) / dist[:, None]
                    # the point's ball inside the cone: its angle plus its radius's
                    ang = np.arccos(np.clip(cos, -1.0, 1.0))
                    ang += np.arcsin(rad / dist)[:, None]
                    inside = ang <= np.arccos(memory.cos_clear[k])[None, :]
                    inside &= (dist + rad)[:, None] < free[None, :] - mp.clear_margin
                    hit = bool((inside & zmask[k][None, :]).any())
            if hit:
                self.suspect[k] = True
                self._empty_n[k] += 1
                if self._empty_n[k] >= p.empty_frames:
                    self.empty[k] = True
            else:
                self._empty_n[k] = 0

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
