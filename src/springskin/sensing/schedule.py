r"""When each time-of-flight frame samples the scene and when it reaches the controller.

A real skin's sensors are not synchronised: each ranges on its own clock, and the host reads
their results over a shared bus. :func:`frame_schedule` turns a :class:`~.tof.ToFSpec` into
the table of frames the controller receives, a pure function of the spec, the number of
sensors and the seed (the scene does not enter: it only fills the frames with distances).

Clocks. Sensor k's first frame starts at a phase :math:`\phi_k` drawn uniformly in one
nominal period :math:`P = 1/\text{rate\_hz}`. Its clock runs fast or slow by a constant
fraction :math:`\epsilon_k`, drawn uniformly in :math:`\pm` ``clock_spread``, and every frame
period wanders by a further fraction :math:`w_{kj}`, drawn uniformly in :math:`\pm`
``clock_drift``:

.. math::

    t_{k,j+1} = t_{kj} + \frac{P}{1 + \epsilon_k}\,(1 + w_{kj}).

So the mean rates spread over :math:`\text{rate}(1 \pm \text{clock\_spread})`, no frame
period is off by more than about ``clock_spread + clock_drift``, and the phases between the
sensors wander and wrap (two sensors whose rates differ by :math:`\Delta f` come back into
step every :math:`1/\Delta f` seconds). With both at zero every sensor ranges at exactly
``rate_hz`` from its phase (:math:`t_{kj} = \phi_k + jP`), the schedule springskin had before
clocks were modelled.

Frames and the bus. A frame samples the scene when it starts and its result is ready
``budget_s`` later (scaled with the sensor's clock; the multizone parts range continuously,
so their budget is the frame period). Sensors are assigned to buses in skin order,
``bus_size`` to a bus. A bus reads one result at a time, each read taking ``read_s``; when it
is free it reads the next sensor in turn that has a result ready (polling them in order, as
a host's loop does), taking its newest frame: a frame not read before the sensor's next frame
is ready is overwritten and never reaches the controller. A frame reaches the controller
when its read ends. With one sensor per bus and ``read_s`` below a period, every frame
arrives ``budget_s + read_s`` after it sampled; five VL53L5CX in 8x8 mode on one bus, each
read 19 ms, share the bus at about :math:`1/(5 \cdot 0.019) \approx 10.5` Hz each.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from springskin.sensing.tof import ToFSpec

__all__ = ["FrameSchedule", "clock_rates", "frame_schedule", "max_age", "max_delay"]

#: The stream of the phases (the seed's first draw, as before clocks were modelled).
_PHASE_STREAM = 0x70F
#: The stream of the clock errors and the period wander.
_CLOCK_STREAM = 0xC10C


@dataclass(frozen=True)
class FrameSchedule:
    """The frames N sensors deliver up to a horizon, per sensor in order.

    Attributes:
        start: (N, M) sample time of each delivered frame [s] (inf past ``count``).
        delay: (N, M) time from its sample to its arrival at the controller [s].
        frame: (N, M) the frame's index j in its sensor's sequence (frames lost on the bus
            leave gaps; -1 past ``count``).
        count: (N,) delivered frames per sensor within the horizon.
        horizon: every frame that starts at or before this time is in the table [s].
        phase: (N,) each sensor's first frame start [s].
        rate_hz: (N,) each sensor's mean rate, ``rate_hz / (1 + ...)`` without the wander.
    """

    start: np.ndarray
    delay: np.ndarray
    frame: np.ndarray
    count: np.ndarray
    horizon: float
    phase: np.ndarray
    rate_hz: np.ndarray


def _phases(spec: ToFSpec, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(np.random.SeedSequence([seed, _PHASE_STREAM]))
    return rng.uniform(0.0, spec.period_s, n)


def clock_rates(spec: ToFSpec, n: int, seed: int) -> np.ndarray:
    r"""(N,) each sensor's clock factor :math:`1 + \epsilon_k` (its mean rate over the nominal)."""
    if spec.clock_spread == 0.0:
        return np.ones(n)
    rng = np.random.default_rng(np.random.SeedSequence([seed, _CLOCK_STREAM]))
    return 1.0 + rng.uniform(-spec.clock_spread, spec.clock_spread, n)


def max_delay(spec: ToFSpec) -> float:
    """A bound on a delivered frame's delay from sample to controller [s].

    A frame is read before its sensor's next frame is ready (else it is overwritten), so it
    waits less than one period for the bus, then takes one read.
    """
    slow = (1.0 + spec.clock_drift) / (1.0 - spec.clock_spread)
    return (spec.budget_s + spec.period_s) * slow + spec.read_s


def max_age(spec: ToFSpec) -> float:
    """A bound on the age of the reading the controller holds, once the first has arrived [s].

    The held reading is replaced when the sensor's next delivered frame arrives: at most one
    frame period later than it would on a free bus, plus a turn of the bus (``bus_size``
    reads), so the age stays under :func:`max_delay` plus those (the figure a reaction time
    must use, not ``latency_s``).
    """
    slow = (1.0 + spec.clock_drift) / (1.0 - spec.clock_spread)
    return max_delay(spec) + spec.period_s * slow + spec.bus_size * spec.read_s


def _frame_starts(
    spec: ToFSpec, phase: float, clock: float, k: int, seed: int, until: float
) -> np.ndarray:
    """Frame start times of one sensor up to ``until`` (the first past it included)."""
    period = spec.period_s / clock
    count = int(math.ceil((until - phase) / (period * (1.0 - spec.clock_drift)))) + 2
    count = max(count, 2)
    j = np.arange(count, dtype=float)
    if spec.clock_drift == 0.0:
        return phase + j * period
    rng = np.random.default_rng(np.random.SeedSequence([seed, _CLOCK_STREAM, k]))
    wander = rng.uniform(-spec.clock_drift, spec.clock_drift, count - 1)
    offset = np.concatenate([[0.0], np.cumsum(wander)])
    return phase + (j + offset) * period


def _read_bus(ready: list[np.ndarray], read_s: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """The reads of one bus: per sensor, the frames read (indices) and when each read ends.

    ``ready[i]`` holds the ready times of sensor i's frames, increasing. The host polls the
    sensors in turn: when the bus is free it reads the next sensor in order after the last
    one read that has a frame ready (its newest), or, when none has, the first to get one.
    """
    n = len(ready)
    if n == 1 and (ready[0].size < 2 or np.diff(ready[0]).min() >= read_s):
        # alone on a bus that keeps up: every frame is read as soon as it is ready
        return [(np.arange(ready[0].size), ready[0] + read_s)]
    out: list[tuple[list[int], list[float]]] = [([], []) for _ in range(n)]
    size = [r.size for r in ready]
    nxt = [0] * n  # each sensor's first frame neither read nor overwritten
    free = -math.inf
    last = n - 1
    while True:
        waiting = [i for i in range(n) if nxt[i] < size[i]]
        if not waiting:
            break
        t = free
        now = [i for i in waiting if ready[i][nxt[i]] <= t]
        if not now:
            t = min(float(ready[i][nxt[i]]) for i in waiting)
            now = [i for i in waiting if ready[i][nxt[i]] <= t]
        i = min(now, key=lambda x: (x - last - 1) % n)  # the next in turn
        r, j = ready[i], nxt[i]
        while j + 1 < size[i] and r[j + 1] <= t:
            j += 1  # the older frames were overwritten
        free = t + read_s
        out[i][0].append(j)
        out[i][1].append(free)
        nxt[i] = j + 1
        last = i
    return [(np.array(f, np.int64), np.array(e, float)) for f, e in out]


def frame_schedule(spec: ToFSpec, n: int, seed: int, horizon: float) -> FrameSchedule:
    """The frames ``n`` sensors of ``spec`` deliver, for every frame starting up to ``horizon``.

    Args:
        spec: the sensor model (its clock, budget, bus).
        n: sensors, assigned to buses in order, ``spec.bus_size`` to a bus.
        seed: the seed of the phases, the clock errors and the wander.
        horizon: the table holds every frame starting at or before this time [s].

    Returns:
        The schedule; the same (seed, spec, n) give the same frames for any horizon that
        covers them.
    """
    phase = _phases(spec, n, seed)
    clock = clock_rates(spec, n, seed)
    # frames starting past the horizon can delay no frame within it by more than this
    until = horizon + max_delay(spec) + spec.bus_size * spec.read_s + spec.period_s
    starts = [_frame_starts(spec, phase[k], clock[k], k, seed, until) for k in range(n)]
    ready = []
    for k in range(n):
        s = starts[k]
        span = np.diff(s, append=s[-1] + spec.period_s / clock[k])
        ready.append(s + spec.budget_s * span * spec.rate_hz)  # the budget on its own clock
    per: list[tuple[np.ndarray, np.ndarray]] = [(np.zeros(0, np.int64), np.zeros(0))] * n
    for b0 in range(0, n, spec.bus_size):
        members = list(range(b0, min(n, b0 + spec.bus_size)))
        reads = _read_bus([ready[k] for k in members], spec.read_s)
        for k, r in zip(members, reads, strict=True):
            per[k] = r
    kept = []
    for k in range(n):
        j, end = per[k]
        keep = starts[k][j] <= horizon
        kept.append((j[keep], end[keep]))
    width = max((j.size for j, _ in kept), default=0)
    start = np.full((n, width), np.inf)
    delay = np.zeros((n, width))
    frame = np.full((n, width), -1, np.int64)
    count = np.zeros(n, np.int64)
    for k, (j, end) in enumerate(kept):
        c = j.size
        count[k] = c
        start[k, :c] = starts[k][j]
        delay[k, :c] = end - starts[k][j]
        frame[k, :c] = j
    return FrameSchedule(start, delay, frame, count, float(horizon), phase, spec.rate_hz * clock)
