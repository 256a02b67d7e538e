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

A run as long as one likes. The clocks and the bus are sequential: a frame's start needs the
previous one's, a read needs the bus's state when it is free. :class:`FrameStream` keeps just
that state at the cut (each clock's generator, its last start and its wander so far; each
bus's turn, when it is free and each sensor's first frame not yet read) and produces the
frames in order, a stretch at a time: a bus read is made only once every sensor on the bus has
a frame ready later than it, so it is the read a table reaching to infinity would have. A read
ends less than :func:`max_delay` after its frame started, so every frame starting that long
before the reads made so far is settled. :class:`RollingSchedule` is the window the simulator
ticks through: the frames not yet started, extended a stretch (:data:`CHUNK_S`) before they
run out, the ones already cast dropped. Its size and the work of each extension stay the same
however long the run, and its frames are :func:`frame_schedule`'s, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from springskin.sensing.tof import ToFSpec

__all__ = [
    "CHUNK_S",
    "FrameSchedule",
    "FrameStream",
    "RollingSchedule",
    "clock_rates",
    "frame_schedule",
    "max_age",
    "max_delay",
]

#: The stream of the phases (the seed's first draw, as before clocks were modelled).
_PHASE_STREAM = 0x70F
#: The stream of the clock errors and the period wander.
_CLOCK_STREAM = 0xC10C
#: The stretch of time a :class:`RollingSchedule` adds at a time [s] (at least 16 periods).
CHUNK_S = 1.0


@dataclass(frozen=True)
class FrameSchedule:
    """The frames N sensors deliver up to a horizon, per sensor in order.

    Row k holds sensor k's delivered frames from its entry ``base[k]`` on (entry e: its e-th
    delivered frame, counted from the start of the run): :func:`frame_schedule` from the first
    (``base`` 0), a :class:`RollingSchedule` from the first not yet cast.

    Attributes:
        start: (N, M) sample time of each delivered frame [s] (inf past ``count``).
        delay: (N, M) time from its sample to its arrival at the controller [s].
        frame: (N, M) the frame's index j in its sensor's sequence (frames lost on the bus
            leave gaps; -1 past ``count``).
        count: (N,) delivered frames per sensor in the table (its entries ``base[k]`` to
            ``base[k] + count[k] - 1``).
        horizon: every frame that starts at or before this time is in the table [s].
        phase: (N,) each sensor's first frame start [s].
        rate_hz: (N,) each sensor's mean rate, ``rate_hz / (1 + ...)`` without the wander.
        base: (N,) the entry of each row's first column (zeros when None is given).
    """

    start: np.ndarray
    delay: np.ndarray
    frame: np.ndarray
    count: np.ndarray
    horizon: float
    phase: np.ndarray
    rate_hz: np.ndarray
    base: np.ndarray = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.base is None:
            object.__setattr__(self, "base", np.zeros(self.count.size, np.int64))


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


def _buses(spec: ToFSpec, n: int) -> list[range]:
    """The sensors of each bus, in skin order, ``spec.bus_size`` to a bus."""
    return [range(b0, min(n, b0 + spec.bus_size)) for b0 in range(0, n, spec.bus_size)]


class FrameStream:
    """The frames ``n`` sensors of ``spec`` deliver, produced in order, a stretch at a time.

    The state kept between stretches is the state at the cut, not the frames before it: per
    sensor its clock's generator, the number of frame starts drawn and the wander summed so
    far, and the starts from its first frame not yet read on (a few periods); per bus the
    sensor read last and when the bus is free again. So :meth:`advance` costs the frames it
    adds, whenever it is called, and the state stays the same size.

    Args:
        spec: the sensor model (its clock, budget, bus).
        n: sensors, assigned to buses in order, ``spec.bus_size`` to a bus.
        seed: the seed of the phases, the clock errors and the wander.

    Attributes:
        phase: (N,) each sensor's first frame start [s].
        rate_hz: (N,) each sensor's mean rate [Hz].
        settled: every delivered frame starting at or before this time has been produced [s].
    """

    def __init__(self, spec: ToFSpec, n: int, seed: int) -> None:
        self.spec = spec
        self.n = int(n)
        self.seed = int(seed)
        self.phase = _phases(spec, self.n, self.seed)
        self.clock = clock_rates(spec, self.n, self.seed)
        self.rate_hz = spec.rate_hz * self.clock
        self._rng = (
            [
                np.random.default_rng(np.random.SeedSequence([self.seed, _CLOCK_STREAM, k]))
                for k in range(self.n)
            ]
            if spec.clock_drift != 0.0
            else None
        )
        self._made = [0] * self.n  # frame starts drawn per sensor
        self._wander = [0.0] * self.n  # the wander summed up to the last start drawn
        self._j0 = [0] * self.n  # the frame index of each buffer's first entry
        self._start = [np.zeros(0) for _ in range(self.n)]  # starts from _j0 on
        self._ready = [np.zeros(0) for _ in range(self.n)]  # ready times (one fewer)
        self._buses = _buses(spec, self.n)
        self._free = [-math.inf] * len(self._buses)  # when each bus is free again
        self._last = [len(b) - 1 for b in self._buses]  # the member read last
        self._next = [0] * self.n  # each sensor's first frame neither read nor overwritten
        self.settled = -math.inf

    def __repr__(self) -> str:
        return (
            f"FrameStream(kind={self.spec.kind!r}, n={self.n}, seed={self.seed}, "
            f"settled={self.settled:.6g})"
        )

    def buffered(self) -> int:
        """The frame starts held in the state, all sensors together (it does not grow)."""
        return sum(s.size for s in self._start)

    def _draw(self, k: int, until: float) -> None:
        """Draw sensor k's frame starts until a frame is ready at or after ``until``."""
        spec = self.spec
        period = spec.period_s / self.clock[k]
        while self._ready[k].size == 0 or self._ready[k][-1] < until:
            a = self._made[k]
            last = self._start[k][-1] if self._start[k].size else self.phase[k]
            m = max(int(math.ceil((until - last) / (period * (1.0 - spec.clock_drift)))) + 2, 16)
            j = np.arange(a, a + m, dtype=float)
            if self._rng is None:
                new = self.phase[k] + j * period
            else:
                rng, d = self._rng[k], spec.clock_drift
                if a == 0:  # the first start has no wander
                    offset = np.concatenate([[0.0], np.cumsum(rng.uniform(-d, d, m - 1))])
                else:  # the running sum carried on, term by term
                    w = rng.uniform(-d, d, m)
                    offset = np.cumsum(np.concatenate([[self._wander[k]], w]))[1:]
                self._wander[k] = float(offset[-1])
                new = self.phase[k] + (j + offset) * period
            self._made[k] = a + m
            s = np.concatenate([self._start[k], new])
            self._start[k] = s
            # a frame is ready its budget after it started, on the sensor's own clock
            self._ready[k] = s[:-1] + spec.budget_s * (s[1:] - s[:-1]) * spec.rate_hz

    def _read(self, b: int, out: list[tuple[list, list, list]]) -> float:
        """Make bus b's reads that every member's drawn frames decide; returns their limit.

        The host polls the sensors in turn: when the bus is free it reads the next sensor in
        order after the last one read that has a frame ready (its newest), or, when none has,
        the first to get one. A read at time t is made only when every member has a frame
        ready after t drawn, so no frame still to be drawn could change it.
        """
        read_s = self.spec.read_s
        members = self._buses[b]
        nb = len(members)
        ready = [self._ready[k] for k in members]
        start = [self._start[k] for k in members]
        j0 = [self._j0[k] for k in members]
        nxt = [self._next[k] for k in members]
        limit = min(float(r[-1]) for r in ready)
        free, last = self._free[b], self._last[b]
        if nb == 1:
            r = ready[0][nxt[0] - j0[0] :]
            if r.size >= 2 and r[0] >= free and (r[1:] - r[:-1]).min() >= read_s:
                # alone on a bus that keeps up: every frame is read as soon as it is ready
                j = np.arange(nxt[0], j0[0] + ready[0].size - 1)
                s = start[0][j - j0[0]]
                end = r[:-1] + read_s
                o = out[members[0]]
                o[0].append(j)
                o[1].append(s)
                o[2].append(end - s)
                self._free[b] = float(end[-1])
                self._last[b] = 0
                self._next[members[0]] = int(j[-1]) + 1
                return limit
        got: list[tuple[list[int], list[float], list[float]]] = [([], [], []) for _ in range(nb)]
        while True:
            head = [float(ready[i][nxt[i] - j0[i]]) for i in range(nb)]
            t = free
            now = [i for i in range(nb) if head[i] <= t]
            if not now:
                t = min(head)
                now = [i for i in range(nb) if head[i] <= t]
            if t >= limit:
                break  # a frame not yet drawn may be ready by then
            i = min(now, key=lambda x: (x - last - 1) % nb)  # the next in turn
            r, j = ready[i], nxt[i] - j0[i]
            while r[j + 1] <= t:
                j += 1  # the older frames were overwritten
            free = t + read_s
            s = start[i][j]
            got[i][0].append(j0[i] + j)
            got[i][1].append(s)
            got[i][2].append(free - s)
            nxt[i] = j0[i] + j + 1
            last = i
        for i, k in enumerate(members):
            if got[i][0]:
                out[k][0].append(np.array(got[i][0], np.int64))
                out[k][1].append(np.array(got[i][1], float))
                out[k][2].append(np.array(got[i][2], float))
            self._next[k] = nxt[i]
        self._free[b], self._last[b] = free, last
        return limit

    def advance(self, until: float) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Produce the delivered frames up to ``until`` at least (``settled >= until`` after).

        Returns:
            Per sensor the frames produced by this call, in order: their index j in the
            sensor's sequence, their sample time [s] and their delay to the controller [s].
        """
        spec = self.spec
        # a frame starting at `until` is read, if at all, within max_delay of its start
        need = until + max_delay(spec) + spec.bus_size * spec.read_s + spec.period_s
        out: list[tuple[list, list, list]] = [([], [], []) for _ in range(self.n)]
        settled = math.inf
        for b, members in enumerate(self._buses):
            for k in members:
                self._draw(k, need)
            limit = self._read(b, out)
            settled = min(settled, limit - max_delay(spec) - spec.period_s)
            for k in members:  # drop the frames read or overwritten
                cut = self._next[k] - self._j0[k]
                self._start[k] = self._start[k][cut:]
                self._ready[k] = self._ready[k][cut:]
                self._j0[k] = self._next[k]
        self.settled = max(self.settled, float(until) if settled == math.inf else settled)
        empty = (np.zeros(0, np.int64), np.zeros(0), np.zeros(0))
        return [
            (np.concatenate(j), np.concatenate(s), np.concatenate(d)) if j else empty
            for j, s, d in out
        ]


def _table(
    rows: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
    horizon: float,
    stream: FrameStream,
    base: np.ndarray,
) -> FrameSchedule:
    """A :class:`FrameSchedule` of per-sensor (frame, start, delay) rows."""
    n = len(rows)
    width = max((f.size for f, _, _ in rows), default=0)
    start = np.full((n, width), np.inf)
    delay = np.zeros((n, width))
    frame = np.full((n, width), -1, np.int64)
    count = np.zeros(n, np.int64)
    for k, (f, s, d) in enumerate(rows):
        c = f.size
        count[k] = c
        start[k, :c] = s
        delay[k, :c] = d
        frame[k, :c] = f
    return FrameSchedule(
        start, delay, frame, count, float(horizon), stream.phase, stream.rate_hz, base
    )


def frame_schedule(spec: ToFSpec, n: int, seed: int, horizon: float) -> FrameSchedule:
    """The frames ``n`` sensors of ``spec`` deliver, for every frame starting up to ``horizon``.

    Args:
        spec: the sensor model (its clock, budget, bus).
        n: sensors, assigned to buses in order, ``spec.bus_size`` to a bus.
        seed: the seed of the phases, the clock errors and the wander.
        horizon: the table holds every frame starting at or before this time [s].

    Returns:
        The schedule; the same (seed, spec, n) give the same frames for any horizon that
        covers them (and a :class:`RollingSchedule` gives them too).
    """
    stream = FrameStream(spec, n, seed)
    rows = []
    for f, s, d in stream.advance(float(horizon)):
        keep = s <= horizon
        rows.append((f[keep], s[keep], d[keep]))
    return _table(rows, horizon, stream, np.zeros(int(n), np.int64))


class RollingSchedule:
    """The frames still to come, as a :class:`FrameSchedule` window that does not grow.

    :attr:`table` holds, per sensor, its delivered frames from the first one the simulator
    still needs on, up to at least :attr:`table.horizon <FrameSchedule.horizon>`; each entry
    keeps its index in the whole run (``base``), so the tick's counters go on across
    extensions. :meth:`extend` drops the entries before the ones still needed and adds a
    stretch of ``chunk_s``: the table's width stays within the frames of that stretch and
    the few pending, and an extension's work is the stretch's frames, however long the run.

    Args:
        spec: the sensor model.
        n: sensors.
        seed: the seed of the phases, the clock errors and the wander.
        chunk_s: the stretch added by an extension [s] (at least 16 frame periods).
    """

    def __init__(self, spec: ToFSpec, n: int, seed: int, chunk_s: float = CHUNK_S) -> None:
        self.stream = FrameStream(spec, n, seed)
        self.chunk_s = max(float(chunk_s), 16.0 * spec.period_s)
        self.extensions = 0
        empty = (np.zeros(0, np.int64), np.zeros(0), np.zeros(0))
        self.table = _table([empty] * self.stream.n, 0.0, self.stream, np.zeros(n, np.int64))
        self._add(self.chunk_s, self.table.base)

    def __repr__(self) -> str:
        sc = self.table
        return (
            f"RollingSchedule(n={self.stream.n}, chunk_s={self.chunk_s:g}, "
            f"horizon={sc.horizon:.6g}, width={sc.start.shape[1]}, "
            f"extensions={self.extensions})"
        )

    def extend(self, t: float, keep_from: np.ndarray) -> FrameSchedule:
        """Cover time ``t`` and a stretch after it; returns the new :attr:`table`.

        Args:
            t: the table is to hold every frame starting up to ``t`` [s] (and ``chunk_s`` more).
            keep_from: (N,) per sensor the first entry still needed (the earlier ones are
                dropped); at most each row's end.
        """
        keep = np.maximum(np.asarray(keep_from, np.int64), self.table.base)
        self._add(max(float(t), self.table.horizon) + self.chunk_s, keep)
        self.extensions += 1
        return self.table

    def _add(self, horizon: float, keep: np.ndarray) -> None:
        sc = self.table
        new = self.stream.advance(horizon)
        rows = []
        for k, (f, s, d) in enumerate(new):
            lo, hi = int(keep[k] - sc.base[k]), int(sc.count[k])
            rows.append(
                (
                    np.concatenate([sc.frame[k, lo:hi], f]),
                    np.concatenate([sc.start[k, lo:hi], s]),
                    np.concatenate([sc.delay[k, lo:hi], d]),
                )
            )
        self.table = _table(rows, horizon, self.stream, keep.copy())
