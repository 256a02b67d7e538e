"""The health checks of one tick as one compiled loop (see :mod:`springskin.control.health`).

The same steps, in the same order, as :meth:`SkinHealth._filter_numpy
<springskin.control.health.SkinHealth._filter_numpy>`: stale stamps, the stuck check, the
ghost filter, then the failure times, the blind side and the counts. Nothing is allocated.
"""

from __future__ import annotations

import math

import numpy as np

from springskin._jit import njit

__all__ = ["tick"]

_TIME_TOL = 1e-9  # as springskin.control.health.TIME_TOL


@njit
def tick(
    t: float,
    q: np.ndarray,
    distance: np.ndarray,
    direction: np.ndarray,
    valid: np.ndarray,
    age: np.ndarray,
    jac: np.ndarray,
    fpar: np.ndarray,
    ipar: np.ndarray,
    F: np.ndarray,
    B: np.ndarray,
    q_prev: np.ndarray,
    counts: np.ndarray,
) -> None:
    """One tick of the checks, in place (arguments as the arrays of ``SkinHealth``).

    ``fpar``: max_age_s, stuck_tol_m, stuck_motion_m, ghost_jump_m, blind_after_s,
    ghost_agree_m, ghost_hold_s, ghost_frames;
    ``ipar``: stuck check on, ghost filter on, a previous q known, ages given; out: a
    sensor blind, a frame withheld. ``F`` (11, N)
    float rows: d, ref, moved, last, pending, st, failed_since, range, (zero ages), agreed
    frames, hold start; ``B`` (7, N) bool rows: ok, withhold, stuck, held, blind, empty
    (in), suspect (in).
    """
    d, ref, moved, last, pending, st, failed_since, rng = (
        F[0],
        F[1],
        F[2],
        F[3],
        F[4],
        F[5],
        F[6],
        F[7],
    )
    ok, withhold, stuck, held, blind = B[0], B[1], B[2], B[3], B[4]
    empty, suspect = B[5], B[6]
    agreed, held_t = F[9], F[10]
    max_age, tol, motion, jump, blind_after = fpar[0], fpar[1], fpar[2], fpar[3], fpar[4]
    agree, hold_s, n_agree = fpar[5], fpar[6], fpar[7]
    n_s = distance.shape[0]
    nq = q.shape[0]
    has_prev = ipar[2] != 0
    has_age = ipar[3] != 0
    ipar[4] = 0
    ipar[5] = 0
    for k in range(n_s):
        dk = distance[k]
        okk = valid[k] and not math.isnan(dk) and not empty[k]
        new = True
        if has_age:
            if okk and abs(age[k]) > max_age:
                okk = False
                counts[4, k] += 1
            s = t - age[k]
            new = not (abs(s - st[k]) <= _TIME_TOL)  # NaN: the first
            if new:
                st[k] = s
        if ipar[0] != 0:  # stuck
            fin = okk and not math.isinf(dk)
            if has_prev:
                acc = 0.0
                for i in range(3):
                    row = 0.0
                    for j in range(nq):
                        row += jac[k, i, j] * (q[j] - q_prev[j])
                    acc += direction[k, i] * row
                moved[k] -= acc
            changed = new and not (abs(dk - ref[k]) <= tol)
            if changed or not fin:
                ref[k] = dk if fin else np.nan
                moved[k] = 0.0
            if new or not fin:
                stuck[k] = fin and abs(moved[k]) > motion
            if stuck[k]:
                okk = False
        out = dk
        if ipar[1] != 0:  # ghosts
            cur = min(dk, rng[k]) if okk else np.nan
            if held[k] and new and not cur < pending[k] - jump:  # nearer still: a ghost on it
                if cur <= pending[k] + agree:
                    agreed[k] += 1.0
                    if agreed[k] >= n_agree or t - held_t[k] >= hold_s - _TIME_TOL:
                        held[k] = False
                        last[k] = cur
                    else:
                        pending[k] = cur
                else:
                    held[k] = False
            if new and okk and not held[k] and cur < last[k] - jump:
                held[k] = True
                pending[k] = cur
                agreed[k] = 1.0
                held_t[k] = t
                counts[2, k] += 1
            if held[k]:
                out = np.inf if last[k] >= rng[k] else last[k]
            elif new and okk:
                last[k] = cur
            if new and not okk:
                last[k] = rng[k]
        d[k] = out if okk else np.nan
        ok[k] = okk
        if okk:
            failed_since[k] = np.inf
        elif math.isinf(failed_since[k]):
            failed_since[k] = t
        blind[k] = (not okk) and t - failed_since[k] >= blind_after
        withhold[k] = (not okk) or held[k] or suspect[k]
        if blind[k]:
            ipar[4] = 1
        if withhold[k]:
            ipar[5] = 1
        if not okk:
            counts[0, k] += 1
        if stuck[k]:
            counts[1, k] += 1
        if blind[k]:
            counts[3, k] += 1
        if empty[k]:
            counts[5, k] += 1
    for j in range(nq):
        q_prev[j] = q[j]
    ipar[2] = 1
