r"""The data a controller reads and writes each tick, its limits, and the controller protocol.

One :class:`TickInput` goes in per control tick, one :class:`Command` (joint velocities plus
:class:`Diagnostics`) comes out. The arrays are plain numpy arrays so that the same controller
drives a simulated robot, a real one, or a benchmark. Notation (seed notes, chapter 3):
n joints, N proximity sensors; sensor k sits at :math:`p_{s_k}(q)` with Jacobian
:math:`J_{s_k} = \partial p_{s_k} / \partial q` and reports the distance :math:`d_k` to the
nearest obstacle point along the unit vector :math:`v_k`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from springskin.errors import InvalidParameter

__all__ = [
    "Command",
    "Controller",
    "Diagnostics",
    "InvalidParameter",
    "Limits",
    "TickInput",
]


@dataclass(slots=True)
class TickInput:
    r"""Everything a controller reads in one tick.

    Controllers do not copy or validate these arrays on every tick (that would cost more than
    the control law); :meth:`check` validates shapes and is run by the controllers whenever
    the number of sensors N changes. Arrays must not be mutated during :meth:`Controller.step`.
    Every field but ``t`` must be a numpy array: a list is refused with an error naming the
    field (converting on every tick would cost more than the control law).

    Attributes:
        q: (n,) joint positions [m or rad].
        sensor_pos: (N, 3) sensor points :math:`p_{s_k}` in the world frame [m].
        sensor_jac: (N, 3, n) sensor Jacobians :math:`J_{s_k} = \partial p_{s_k}/\partial q`.
        distance: (N,) distances :math:`d_k` [m]; ``inf`` means nothing seen within range,
            ``NaN`` a failed reading.
        direction: (N, 3) unit vectors :math:`v_k` from the sensor to the nearest obstacle
            point (ignored where the distance is ``inf``).
        valid: (N,) bool; False where the sensor driver reports a failed reading.
        rest_length: (N,) spring rest lengths :math:`r_k` [m].
        threshold: (N,) supervisor thresholds :math:`f_k` [m].
        enabled: (N,) bool; disabled sensors are ignored entirely (may change per tick).
        x: (3,) controlled-point position [m].
        R: (3, 3) controlled-point orientation (columns: its axes in the world frame).
        jac_g: (6, n) geometric Jacobian of the controlled point, rows [linear; angular].
        x_d: (3,) desired position [m].
        R_d: (3, 3) desired orientation (read by the 6-D ``pose`` task only).
        xdot_d: (6,) desired twist [linear m/s; angular rad/s].
        t: time [s].
    """

    q: np.ndarray
    sensor_pos: np.ndarray
    sensor_jac: np.ndarray
    distance: np.ndarray
    direction: np.ndarray
    valid: np.ndarray
    rest_length: np.ndarray
    threshold: np.ndarray
    enabled: np.ndarray
    x: np.ndarray
    R: np.ndarray
    jac_g: np.ndarray
    x_d: np.ndarray
    R_d: np.ndarray
    xdot_d: np.ndarray
    t: float = 0.0

    def check(self, n: int | None = None) -> int:
        """Validate the array shapes (not the values: NaN and inf readings are legal).

        Args:
            n: the expected number of joints; taken from ``q`` when None.

        Returns:
            The number of sensors N.

        Raises:
            InvalidParameter: an array is missing, not an array, or has the wrong shape. N is
                the count most per-sensor arrays agree on, so a ``distance`` of the wrong
                length is named as such (not the arrays that agree with each other).
        """
        q = _array("TickInput.q", self.q)
        if q.ndim != 1 or (n is not None and q.shape[0] != n):
            want = f"({n},)" if n is not None else "(n,)"
            raise InvalidParameter("TickInput.q", f"shape {want}, got {q.shape}")
        n = q.shape[0]
        # N is the number most per-sensor arrays agree on, so the odd one out is named
        per_sensor = (
            "distance",
            "sensor_pos",
            "sensor_jac",
            "direction",
            "valid",
            "rest_length",
            "threshold",
            "enabled",
        )
        counts: dict[int, int] = {}
        for field in per_sensor:
            arr = _array(f"TickInput.{field}", getattr(self, field))
            if arr.ndim:
                counts[arr.shape[0]] = counts.get(arr.shape[0], 0) + 1
        N = max(counts, key=lambda k: counts[k]) if counts else 0
        shapes = {
            "distance": (N,),
            "sensor_pos": (N, 3),
            "sensor_jac": (N, 3, n),
            "direction": (N, 3),
            "valid": (N,),
            "rest_length": (N,),
            "threshold": (N,),
            "enabled": (N,),
            "x": (3,),
            "R": (3, 3),
            "jac_g": (6, n),
            "x_d": (3,),
            "R_d": (3, 3),
            "xdot_d": (6,),
        }
        for field, shape in shapes.items():
            arr = _array(f"TickInput.{field}", getattr(self, field))
            if arr.shape != shape:
                raise InvalidParameter(f"TickInput.{field}", f"shape {shape}, got {arr.shape}")
        for field in ("valid", "enabled"):
            if getattr(self, field).dtype != np.bool_:
                raise InvalidParameter(
                    f"TickInput.{field}", f"a bool array, got dtype {getattr(self, field).dtype}"
                )
        return N


def _array(name: str, value: object) -> np.ndarray:
    if not isinstance(value, np.ndarray):
        hint = " (convert it once with np.asarray)" if isinstance(value, list | tuple) else ""
        raise InvalidParameter(name, f"a numpy array, got {type(value).__name__}{hint}")
    return value


@dataclass(slots=True)
class Diagnostics:
    r"""What a controller computed in one tick, for tests, recorders and plots.

    "No spring is compressed" is an ordinary state: ``sigma == 0``, ``J_o`` all zeros,
    ``active`` all False, ``qdot_o == qdot_g``. The arrays are new each tick; treat them as
    read-only (``qdot_o`` and ``qdot_g`` may be one array).

    Attributes:
        sigma: pseudo-energy :math:`\sigma = \sum_k \epsilon_k` [m²].
        energy: (N,) per-sensor pseudo-energies :math:`\epsilon_k` [m²] (named so that
            ``eps`` means only the linear combination's half-width :math:`\epsilon`).
        J_o: (n,) avoidance Jacobian :math:`J_o = \partial\sigma/\partial q`.
        lam: task combination value :math:`\lambda \in [0, 1]`.
        d_min: smallest distance over enabled, non-failed sensors [m] (inf if nothing seen).
        active: (N,) bool; compressed springs (:math:`d_k \le r_k`, enabled, not failed).
        failed: (N,) bool; enabled sensors whose reading failed this tick.
        qdot_o: (n,) avoidance behaviour velocity (before combination and limits).
        qdot_g: (n,) path behaviour velocity (before combination and limits).
        limited: None, or why the command was changed by the safety envelope: "velocity",
            "position", "velocity+position", or "zeroed: <reason>".
        task_error: the path task's error vector (length 3, 6 or 2).
    """

    sigma: float
    energy: np.ndarray
    J_o: np.ndarray
    lam: float
    d_min: float
    active: np.ndarray
    failed: np.ndarray
    qdot_o: np.ndarray
    qdot_g: np.ndarray
    limited: str | None
    task_error: np.ndarray


@dataclass(slots=True)
class Command:
    """One tick's output.

    Attributes:
        qdot: (n,) joint velocity command [m/s or rad/s]; always finite and within the
            controller's :class:`Limits`.
        diagnostics: what was computed on the way.
    """

    qdot: np.ndarray
    diagnostics: Diagnostics


@dataclass(frozen=True)
class Limits:
    """Joint velocity and position limits, validated at construction.

    The arrays are stored as read-only float copies.

    Attributes:
        qdot_max: (n,) joint speed limits [m/s or rad/s], finite and > 0.
        q_min: (n,) lower position limits [m or rad]; ``-inf`` for an unbounded joint.
        q_max: (n,) upper position limits [m or rad]; ``inf`` for an unbounded joint.

    Raises:
        InvalidParameter: shapes differ or are not 1-D, a speed limit is not finite and > 0,
            a position limit is NaN, or ``q_min < q_max`` fails for some joint.
    """

    qdot_max: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray

    def __post_init__(self) -> None:
        arrays = {}
        for field in ("qdot_max", "q_min", "q_max"):
            try:
                arr = np.array(getattr(self, field), dtype=float)
            except (TypeError, ValueError) as exc:
                raise InvalidParameter(f"Limits.{field}", f"an array of numbers ({exc})") from None
            if arr.ndim != 1 or arr.shape[0] == 0:
                raise InvalidParameter(f"Limits.{field}", f"a non-empty 1-D array, got {arr.shape}")
            arr.setflags(write=False)
            arrays[field] = arr
        shapes = {arr.shape for arr in arrays.values()}
        if len(shapes) != 1:
            got = ", ".join(f"{k} {v.shape}" for k, v in arrays.items())
            raise InvalidParameter("Limits", f"arrays of equal shape, got {got}")
        vmax = arrays["qdot_max"]
        if not (np.isfinite(vmax).all() and (vmax > 0.0).all()):
            raise InvalidParameter("Limits.qdot_max", f"finite values > 0, got {vmax.tolist()}")
        lo, hi = arrays["q_min"], arrays["q_max"]
        if np.isnan(lo).any() or np.isnan(hi).any():
            raise InvalidParameter("Limits", "q_min and q_max without NaN (use -inf/inf)")
        bad = np.flatnonzero(~(lo < hi))
        if bad.size:
            i = int(bad[0])
            raise InvalidParameter(
                "Limits", f"q_min < q_max for every joint, got joint {i}: {lo[i]} >= {hi[i]}"
            )
        for field, arr in arrays.items():
            object.__setattr__(self, field, arr)

    @property
    def n(self) -> int:
        """The number of joints."""
        return int(self.qdot_max.shape[0])

    @classmethod
    def unbounded(cls, qdot_max: np.ndarray | float, n: int | None = None) -> Limits:
        """Speed limits only: every joint unbounded in position.

        Args:
            qdot_max: (n,) speed limits, or one limit for all ``n`` joints.
            n: the number of joints when ``qdot_max`` is a scalar.
        """
        vmax = np.array(qdot_max, dtype=float)
        if vmax.ndim == 0:
            if n is None:
                raise InvalidParameter("n", "the number of joints when qdot_max is a scalar")
            vmax = np.full(n, float(vmax))
        return cls(vmax, np.full(vmax.shape, -np.inf), np.full(vmax.shape, np.inf))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Limits):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, f), getattr(other, f))
            for f in ("qdot_max", "q_min", "q_max")
        )

    def __hash__(self) -> int:
        return hash((self.qdot_max.tobytes(), self.q_min.tobytes(), self.q_max.tobytes()))

    def __repr__(self) -> str:
        return (
            f"Limits(qdot_max={self.qdot_max.tolist()}, q_min={self.q_min.tolist()}, "
            f"q_max={self.q_max.tolist()})"
        )


@runtime_checkable
class Controller(Protocol):
    """What every controller offers.

    Attributes:
        name: the registry name, e.g. ``nsb-linear``.
    """

    name: str

    def step(self, inp: TickInput) -> Command:
        """Compute one tick's joint velocity command."""
        ...

    def reset(self) -> None:
        """Forget any state kept between ticks."""
        ...
