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
        blind_after_s: a sensor failed this long guards its side [s] (inf: no guard).
        stuck: run the stuck check.
        ghosts: run the ghost filter.
    """

    max_age_s: float = 0.25
    stuck_tol_m: float = 0.002
    stuck_motion_m: float = 0.05
    ghost_jump_m: float = 0.25
    ghost_agree_m: float = 0.05
    ghost_range_m: float = 1.0
    blind_after_s: float = 0.1
    stuck: bool = True
    ghosts: bool = True

    def __post_init__(self) -> None:
        for name in ("max_age_s", "stuck_tol_m", "stuck_motion_m", "ghost_jump_m", "ghost_agree_m",
                     "ghost_range_m", "blind_after_s"):  # fmt: skip
            v = getattr(self, name)
            if not (isinstance(v, int | float) and not isinstance(v, bool)) or not v > 0:
                raise InvalidParameter(f"health.{name}", f"a number > 0, got {v!r}")
            if math.isnan(v):
                raise InvalidParameter(f"health.{name}", "a number > 0, got nan")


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

    @property
    def ok(self) -> bool:
        """True when nothing went wrong with it in the run."""
        return self.state == "ok" and not (
            self.failed_ticks or self.stuck_ticks or self.ghost_frames or self.blind_ticks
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
        F = self._F = np.empty((9, n))
        B = self._B = np.zeros((5, n), bool)
        self.d, self._ref, self._moved, self._last = F[0], F[1], F[2], F[3]
        self._pending, self._st, self._failed_since, self._range = F[4], F[5], F[6], F[7]
        self._no_age = F[8]
        self._range[:] = rng
        self._ref[:], self._moved[:], self._last[:] = np.nan, 0.0, rng
        self._pending[:], self._st[:], self._failed_since[:] = np.nan, np.nan, np.inf
        self._no_age[:] = 0.0
        self.valid, self.withhold, self.stuck, self._held, self.blind = B
        self._q = np.zeros(0)  # the last tick's q (sized at the first)
        self._delta = np.empty(n)
        self.counts = np.zeros((5, n), np.int64)  # failed, stuck, ghost, blind, stale
        p = self.params
        self._fpar = np.array(
            [
                p.max_age_s,
                p.stuck_tol_m,
                p.stuck_motion_m,
                p.ghost_jump_m,
                p.blind_after_s,
                p.ghost_agree_m,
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
            self._ghost_filter(d, ok, new)
        d[~ok] = np.nan
        self._q[:] = q
        self._ipar[2] = 1
        failed = ~ok
        self._failed_since[ok] = np.inf
        first = failed & np.isinf(self._failed_since)
        self._failed_since[first] = t
        self.blind[:] = failed & (t - self._failed_since >= p.blind_after_s)
        np.logical_or(failed, self._held, out=self.withhold)
        cnt[0] += failed
        cnt[1] += self.stuck
        cnt[3] += self.blind
        self._ipar[4] = self.blind.any()
        self._ipar[5] = self.withhold.any()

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

    def _ghost_filter(self, d, ok, new) -> None:
        p = self.params
        rng = self._range
        cur = np.where(ok, np.minimum(d, rng), np.nan)
        held = self._held
        # a held reading is decided on the next frame: as near again -> accepted
        decide = held & new
        if decide.any():
            conf = decide & (cur <= self._pending + p.ghost_agree_m)
            held[decide] = False
            self._last[conf] = cur[conf]
        jump = new & ok & (cur < self._last - p.ghost_jump_m) & ~held
        if jump.any():
            held |= jump
            self._pending[jump] = cur[jump]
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
        """Each sensor's state now: ``ok``, ``failed``, ``stuck``, ``ghost-held``, ``blind``."""
        out = []
        for k in range(self.n):
            if self.stuck[k]:
                s = "stuck"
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
            )  # fmt: skip
            for k, s in enumerate(self.state())
        ]
