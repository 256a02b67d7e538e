r"""The safety envelope, applied to every command last: finite, within position and speed limits.

Three rules, in this order:

1. **Non-finite**: if the command (or the joint position) has a NaN or infinite entry, the
   output is all zeros and the reason reads ``"zeroed: <reason>"``.
2. **Position limits**: no joint may pass its limit within the next tick of length
   :math:`t_s`. Each joint's velocity is clamped to

   .. math::

       \dot q_i \in \left[\min\left(\frac{q_{min,i} - q_i}{t_s}, 0\right),\;
                      \max\left(\frac{q_{max,i} - q_i}{t_s}, 0\right)\right]

   The interval always holds 0, so a joint already outside its range may stay or move back
   toward it, never further out. Reported as ``"position"``.
3. **Speed limits**: if some :math:`|\dot q_i| > \dot q_{max,i}`, the whole vector is scaled
   by :math:`(1 - 2^{-47}) \min_i \dot q_{max,i} / |\dot q_i|` (the tiny shrink keeps
   rounding from leaving an entry above its limit), which keeps its direction. Scaling by a
   factor in (0, 1] keeps every entry inside its (0-containing) position interval, so rule 2
   still holds. Reported as ``"velocity"``.

Both 2 and 3 together read ``"velocity+position"``.

For up to :data:`SCALAR_MAX_N` joints the rules run on Python floats (:func:`limit`, fewer
interpreter round trips than array operations on such short vectors; the compiled NSB kernel
runs the same function on arrays); above, on arrays. All give the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import MutableSequence, Sequence

import numpy as np

from springskin.control import validate as _validate
from springskin.control.types import InvalidParameter, Limits

__all__ = [
    "POSITION",
    "REASONS",
    "SCALAR_MAX_N",
    "VELOCITY",
    "VELOCITY_POSITION",
    "WITHIN",
    "ZEROED_COMMAND",
    "ZEROED_POSITION",
    "SafetyEnvelope",
    "limit",
]

#: Up to this many joints the envelope works on Python floats.
SCALAR_MAX_N = 16

# The speed scaling factor is shrunk by 64 ulp so that rounding never leaves an entry above
# its limit (an error analysis of |v_i| * (1/ratio) gives at most 5 ulp).
_SHRINK = 1.0 - 2.0**-47


#: The return codes of :func:`limit` (and of the compiled NSB step), each the index of its
#: reason in :data:`REASONS`: within the limits, clamped to a position limit, scaled to the
#: speed limits, both (``POSITION + VELOCITY``), zeroed for a non-finite command, zeroed for a
#: non-finite joint position.
WITHIN = 0
POSITION = 1
VELOCITY = 2
VELOCITY_POSITION = POSITION + VELOCITY
ZEROED_COMMAND = 4
ZEROED_POSITION = 5

#: The reasons :func:`limit` reports, by its return code.
REASONS = (
    None,
    "position",
    "velocity",
    "velocity+position",
    "zeroed: non-finite command",
    "zeroed: non-finite joint position",
)


def limit(
    qdot: Sequence[float],
    q: Sequence[float],
    lo_dt: Sequence[float],
    hi_dt: Sequence[float],
    inv_vmax: Sequence[float],
    inv_dt: float,
    out: MutableSequence[float],
) -> int:
    """The three rules on sequences of floats (lists here, arrays in the compiled kernel).

    Args:
        qdot: (n,) the raw command.
        q: (n,) the joint positions.
        lo_dt: (n,) the lower position limits divided by t_s.
        hi_dt: (n,) the upper position limits divided by t_s.
        inv_vmax: (n,) one over the speed limits.
        inv_dt: one over t_s.
        out: (n,) receives the limited command (zeros when zeroed).

    Returns:
        The code of the reason (:data:`WITHIN` ... :data:`ZEROED_POSITION`), its index in
        :data:`REASONS`.
    """
    n = len(out)
    sq = 0.0
    sp = 0.0
    for j in range(n):
        sq += qdot[j]
        sp += q[j]
    if not math.isfinite(sq):
        for j in range(n):
            out[j] = 0.0
        return ZEROED_COMMAND
    if not math.isfinite(sp):
        for j in range(n):
            out[j] = 0.0
        return ZEROED_POSITION
    clamped = False
    ratio = 0.0
    for j in range(n):
        v = qdot[j]
        lo = lo_dt[j] - q[j] * inv_dt
        if lo > 0.0:
            lo = 0.0
        hi = hi_dt[j] - q[j] * inv_dt
        if hi < 0.0:
            hi = 0.0
        if v < lo:
            v = lo
            clamped = True
        elif v > hi:
            v = hi
            clamped = True
        r = (v if v >= 0.0 else -v) * inv_vmax[j]
        if r > ratio:
            ratio = r
        out[j] = v
    code = POSITION if clamped else WITHIN
    if ratio > 1.0:
        f = _SHRINK / ratio
        for j in range(n):
            out[j] *= f
        code += VELOCITY
    return code


class SafetyEnvelope:
    """Apply the limits of one robot at one tick length.

    Args:
        limits: the joint limits.
        dt: the tick length :math:`t_s` [s], > 0.

    Raises:
        InvalidParameter: ``limits`` is not a :class:`Limits` or ``dt`` is not > 0.
    """

    __slots__ = (
        "limits",
        "dt",
        "_bounds",
        "_inv_dt",
        "_inv_vmax",
        "_vmax",
        "_ones",
        "_n",
        "_rows",
        "_scalar",
    )

    def __init__(self, limits: Limits, dt: float) -> None:
        if not isinstance(limits, Limits):
            raise InvalidParameter("limits", f"a Limits, got {type(limits).__name__}")
        self.limits = limits
        self.dt = _validate.positive("dt", dt)
        self._n = limits.n
        self._inv_dt = 1.0 / self.dt
        self._bounds = np.stack([limits.q_min, limits.q_max]) * self._inv_dt
        self._vmax = limits.qdot_max
        self._inv_vmax = 1.0 / limits.qdot_max
        self._ones = np.ones(self._n)
        self._rows = (
            self._bounds[0].tolist(),
            self._bounds[1].tolist(),
            self._inv_vmax.tolist(),
        )
        self._scalar = self._n <= SCALAR_MAX_N

    @property
    def bounds_per_tick(self) -> tuple[np.ndarray, np.ndarray]:
        """``(q_min / t_s, q_max / t_s)``, the position limits as rates (read-only views)."""
        lo, hi = self._bounds[0], self._bounds[1]
        lo.flags.writeable = hi.flags.writeable = False
        return lo, hi

    @property
    def inv_dt(self) -> float:
        """:math:`1 / t_s` [1/s]."""
        return self._inv_dt

    @property
    def inv_vmax(self) -> np.ndarray:
        r"""(n,) :math:`1 / \dot q_{max}`."""
        return self._inv_vmax

    def apply(self, qdot: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, str | None]:
        """Limit one command.

        Args:
            qdot: (n,) the raw command [m/s or rad/s]; not modified.
            q: (n,) the current joint positions [m or rad].

        Returns:
            ``(qdot_safe, limited)``: a new (n,) array and None, ``"position"``,
            ``"velocity"``, ``"velocity+position"`` or ``"zeroed: <reason>"``.
        """
        if self._scalar:
            return self._apply_scalar(qdot, q)
        return self._apply_array(qdot, q)

    def _apply_array(self, qdot: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, str | None]:
        ones = self._ones
        if not math.isfinite(np.dot(qdot, ones)):
            return np.zeros(self._n), "zeroed: non-finite command"
        if not math.isfinite(np.dot(q, ones)):
            return np.zeros(self._n), "zeroed: non-finite joint position"
        b = self._bounds - q * self._inv_dt
        out = np.maximum(qdot, np.minimum(b[0], 0.0))
        np.minimum(out, np.maximum(b[1], 0.0), out=out)
        limited = "position" if np.count_nonzero(out != qdot) else None
        ratio = float(np.maximum.reduce(np.abs(out) * self._inv_vmax))
        if ratio > 1.0:
            out *= _SHRINK / ratio
            limited = "velocity" if limited is None else "velocity+position"
        return out, limited

    def _apply_scalar(self, qdot: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, str | None]:
        out = [0.0] * self._n
        lo_dt, hi_dt, inv_vmax = self._rows
        code = limit(qdot.tolist(), q.tolist(), lo_dt, hi_dt, inv_vmax, self._inv_dt, out)
        return np.array(out), REASONS[code]

    def __repr__(self) -> str:
        return f"SafetyEnvelope(dt={self.dt!r}, limits={self.limits!r})"
