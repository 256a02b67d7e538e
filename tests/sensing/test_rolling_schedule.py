"""The rolling frame schedule: the whole-table schedule's frames, bit for bit, in a window that
does not grow with the run.

``_whole_table`` is the schedule as it was built before it rolled (every frame of every sensor
from the start to the horizon, the bus read over the whole table at once), kept here as the
reference: the rolling schedule must deliver the same frames, at the same times, in the same
order on every bus.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.sensing.schedule import (
    FrameSchedule,
    FrameStream,
    RollingSchedule,
    clock_rates,
    frame_schedule,
    max_delay,
)
from springskin.sensing.tof import TOF_KINDS, tof_spec

_PHASE_STREAM, _CLOCK_STREAM = 0x70F, 0xC10C


# -- the whole-table schedule (the reference) --------------------------------------------------
def _whole_starts(spec, phase, clock, k, seed, until):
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


def _whole_bus(ready, read_s):
    n = len(ready)
    if n == 1 and (ready[0].size < 2 or np.diff(ready[0]).min() >= read_s):
        return [(np.arange(ready[0].size), ready[0] + read_s)]
    out = [([], []) for _ in range(n)]
    size = [r.size for r in ready]
    nxt = [0] * n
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
        i = min(now, key=lambda x: (x - last - 1) % n)
        r, j = ready[i], nxt[i]
        while j + 1 < size[i] and r[j + 1] <= t:
            j += 1
        free = t + read_s
        out[i][0].append(j)
        out[i][1].append(free)
        nxt[i] = j + 1
        last = i
    return [(np.array(f, np.int64), np.array(e, float)) for f, e in out]


def _whole_table(spec, n, seed, horizon) -> FrameSchedule:
    rng = np.random.default_rng(np.random.SeedSequence([seed, _PHASE_STREAM]))
    phase = rng.uniform(0.0, spec.period_s, n)
    clock = clock_rates(spec, n, seed)
    until = horizon + max_delay(spec) + spec.bus_size * spec.read_s + spec.period_s
    starts = [_whole_starts(spec, phase[k], clock[k], k, seed, until) for k in range(n)]
    ready = []
    for k in range(n):
        s = starts[k]
        span = np.diff(s, append=s[-1] + spec.period_s / clock[k])
        ready.append(s + spec.budget_s * span * spec.rate_hz)
    per = [(np.zeros(0, np.int64), np.zeros(0))] * n
    for b0 in range(0, n, spec.bus_size):
        members = list(range(b0, min(n, b0 + spec.bus_size)))
        for k, r in zip(members, _whole_bus([ready[k] for k in members], spec.read_s), strict=True):
            per[k] = r
    width = max(int((starts[k][j] <= horizon).sum()) for k, (j, _) in enumerate(per))
    start = np.full((n, width), np.inf)
    delay = np.zeros((n, width))
    frame = np.full((n, width), -1, np.int64)
    count = np.zeros(n, np.int64)
    for k, (j, end) in enumerate(per):
        keep = starts[k][j] <= horizon
        j, end = j[keep], end[keep]
        c = count[k] = j.size
        start[k, :c], delay[k, :c], frame[k, :c] = starts[k][j], end - starts[k][j], j
    return FrameSchedule(start, delay, frame, count, float(horizon), phase, spec.rate_hz * clock)


# -- helpers -----------------------------------------------------------------------------------
def _roll(spec, n, seed, seconds, *, chunk_s=1.0, steps=None):
    """Roll a schedule through ``seconds``, extending at the times ``steps`` gives (default:
    just past each horizon, as a tick does); per sensor every entry it held, in order, and the
    schedule."""
    r = RollingSchedule(spec, n, seed, chunk_s=chunk_s)
    rows = [([], [], []) for _ in range(n)]
    taken = np.zeros(n, np.int64)  # each sensor's first entry not yet collected

    def collect():
        sc = r.table
        for k in range(n):
            lo, hi = int(taken[k] - sc.base[k]), int(sc.count[k])
            assert lo >= 0  # nothing dropped before it was collected
            for out, a in zip(rows[k], (sc.frame, sc.start, sc.delay), strict=True):
                out.append(a[k, lo:hi].copy())
            taken[k] = sc.base[k] + hi

    collect()
    t = 0.0
    while r.table.horizon < seconds:
        t = max(t, r.table.horizon) + 1e-3 if steps is None else next(steps)
        if t > r.table.horizon:
            r.extend(t, taken)
            collect()
    return [tuple(np.concatenate(a) for a in row) for row in rows], r


def _assert_same_frames(rows, whole: FrameSchedule) -> None:
    for k, (f, s, d) in enumerate(rows):
        c = int(whole.count[k])
        assert f.size >= c
        np.testing.assert_array_equal(f[:c], whole.frame[k, :c])
        np.testing.assert_array_equal(s[:c], whole.start[k, :c])
        np.testing.assert_array_equal(d[:c], whole.delay[k, :c])


def _bus_order(rows, whole, bus_size):
    """Per bus, the sensors in the order their frames reach the controller (up to the
    horizon), from the rows and from the whole table."""
    out = []
    for b0 in range(0, len(rows), bus_size):
        ks = range(b0, min(len(rows), b0 + bus_size))
        for src in ("rows", "whole"):
            ends, who = [], []
            for k in ks:
                c = int(whole.count[k])
                if src == "rows":
                    end = rows[k][1][:c] + rows[k][2][:c]
                else:
                    end = whole.start[k, :c] + whole.delay[k, :c]
                ends.append(end)
                who.append(np.full(c, k))
            e, w = np.concatenate(ends), np.concatenate(who)
            out.append(w[np.argsort(e, kind="stable")])
    return out


SPECS = {
    "8x8 alone on a bus": dict(kind="vl53l5cx-8x8"),
    "8x8 five to a bus": dict(kind="vl53l5cx-8x8", bus_size=5),
    "4x4 four to a bus, wide clocks": dict(
        kind="vl53l5cx-4x4", bus_size=4, clock_spread=0.02, clock_drift=0.01
    ),
    "l1x, a bus slower than the frames": dict(kind="vl53l1x", bus_size=3, read_s=0.012),
    "synchronised clocks": dict(kind="vl53l5cx-8x8", bus_size=2, clock_spread=0.0, clock_drift=0.0),
}


# -- the same frames ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(SPECS))
def test_rolling_gives_the_whole_tables_frames_bit_for_bit(name: str) -> None:
    cfg = dict(SPECS[name])
    spec = tof_spec(cfg.pop("kind"), rays_per_zone=1, **cfg)
    n, seed, seconds = 7, 12, 40.0
    rows, r = _roll(spec, n, seed, seconds)
    assert r.extensions >= 30  # it crossed many extensions
    whole = _whole_table(spec, n, seed, seconds)
    assert whole.count.min() > 0.5 * seconds * spec.rate_hz / max(1, spec.bus_size)
    _assert_same_frames(rows, whole)
    order = _bus_order(rows, whole, spec.bus_size)
    for a, b in zip(order[0::2], order[1::2], strict=True):
        np.testing.assert_array_equal(a, b)  # the same sensor order on every bus
    np.testing.assert_array_equal(r.table.phase, whole.phase)
    np.testing.assert_array_equal(r.table.rate_hz, whole.rate_hz)
    # frame_schedule is the same frames too
    sc = frame_schedule(spec, n, seed, seconds)
    for f in ("start", "delay", "frame", "count"):
        np.testing.assert_array_equal(getattr(sc, f), getattr(whole, f))


def test_where_the_cuts_fall_changes_no_frame() -> None:
    spec = tof_spec("vl53l5cx-8x8", rays_per_zone=1, bus_size=3)
    rows, _ = _roll(spec, 6, 5, 20.0, chunk_s=1.0)
    rng = np.random.default_rng(3)
    times = iter(np.cumsum(rng.uniform(0.0, 1.7, 400)))
    other, r = _roll(spec, 6, 5, 20.0, chunk_s=0.37, steps=times)
    assert r.chunk_s == pytest.approx(16 * spec.period_s)  # at least 16 periods
    for a, b in zip(rows, other, strict=True):
        c = min(a[0].size, b[0].size)
        assert c > 200
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x[:c], y[:c])


@settings(max_examples=25, deadline=None)
@given(
    kind=st.sampled_from(TOF_KINDS),
    n=st.integers(1, 8),
    bus_size=st.integers(1, 6),
    read_s=st.floats(0.0, 0.03),
    spread=st.floats(0.0, 0.02),
    drift=st.floats(0.0, 0.01),
    seed=st.integers(0, 2**31),
    horizon=st.floats(0.5, 6.0),
)
def test_frame_schedule_is_the_whole_table(
    kind, n, bus_size, read_s, spread, drift, seed, horizon
) -> None:
    spec = tof_spec(kind, bus_size=bus_size, read_s=read_s, clock_spread=spread, clock_drift=drift)
    new, old = frame_schedule(spec, n, seed, horizon), _whole_table(spec, n, seed, horizon)
    for f in ("start", "delay", "frame", "count", "phase", "rate_hz"):
        np.testing.assert_array_equal(getattr(new, f), getattr(old, f), err_msg=f)
    rows, _ = _roll(spec, n, seed, horizon, chunk_s=0.0)  # extensions of 16 periods
    _assert_same_frames(rows, old)


# -- bounded memory, determinism ---------------------------------------------------------------
@pytest.mark.parametrize("bus_size", [1, 5])
def test_the_window_does_not_grow_with_the_run(bus_size: int) -> None:
    spec = tof_spec("vl53l5cx-8x8", rays_per_zone=1, bus_size=bus_size)
    n = 17
    r = RollingSchedule(spec, n, 1)
    widths, held = [], []
    for _ in range(600):  # 600 s of a run, the table cut at each sensor's next entry
        sc = r.table
        r.extend(sc.horizon + 1e-3, sc.base + sc.count)
        widths.append(r.table.start.shape[1])
        held.append(r.stream.buffered())
    assert r.table.horizon > 600.0
    assert r.table.base.min() > 0.5 * 600 * spec.rate_hz / bus_size  # it rolled on
    # the window holds about a stretch of frames and those pending, not the run
    per_stretch = (r.chunk_s + max_delay(spec) + 20 * spec.period_s) * spec.rate_hz * 1.05
    assert max(widths) <= per_stretch
    assert max(widths[-100:]) <= max(widths[:100]) + 4  # it varies by a frame or two
    assert max(held) <= n * 2 * per_stretch
    assert max(held[-100:]) <= max(held[:100]) + 4 * n
    for a in (r.table.start, r.table.delay, r.table.frame):
        assert a.size <= n * per_stretch


def test_the_same_seed_gives_the_same_frames_and_another_seed_others() -> None:
    spec = tof_spec("vl53l5cx-8x8", rays_per_zone=1, bus_size=4)
    a, _ = _roll(spec, 8, 21, 15.0)
    b, _ = _roll(spec, 8, 21, 15.0)
    c, _ = _roll(spec, 8, 22, 15.0)
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x, y, strict=True):
            np.testing.assert_array_equal(u, v)
    assert not all(np.array_equal(x[1][:50], z[1][:50]) for x, z in zip(a, c, strict=True))


def test_the_stream_settles_the_frames_it_was_asked_for() -> None:
    spec = tof_spec("vl53l5cx-8x8", rays_per_zone=1, bus_size=5)
    s = FrameStream(spec, 10, 2)
    got = s.advance(3.0)
    assert s.settled >= 3.0
    whole = _whole_table(spec, 10, 2, 3.0)
    for k, (f, start, _) in enumerate(got):
        c = int(whole.count[k])
        np.testing.assert_array_equal(f[:c], whole.frame[k, :c])
        assert start[c:].size == 0 or start[c:].min() > 3.0  # past the horizon, if any
    assert FrameStream(spec, 0, 2).advance(1.0) == []


# -- in the simulator --------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("mode", "bus_size"), [("dynamic", 1), ("kinematic", 1), ("dynamic", 5), ("kinematic", 5)]
)
def test_a_run_records_the_same_with_the_whole_table(monkeypatch, mode: str, bus_size: int):
    """Case 1 with the 8x8 zones, past its first avoidance: the recording with the rolling
    schedule is the recording with the whole table built at once, bit for bit."""
    from springskin.sensing import system
    from springskin.sim.runner import Simulation
    from springskin.sim.scenario import resolve_scenario
    from springskin.sim.variants import with_sensor_model

    duration = 8.5
    scn = with_sensor_model(resolve_scenario("case1"), "vl53l5cx-8x8", bus_size=bus_size)

    def run():
        sim = Simulation(scn, kinematic=mode == "kinematic", duration=duration)
        return sim, sim.run().robots[0].rec

    sim, rolled = run()
    sensors = sim.runs[0].sensors
    assert isinstance(sensors, system.ToFSensors)
    assert sensors.rolling.extensions >= 7
    assert sensors.schedule.start.shape[1] < 2 * 15  # a window, not the run

    class Whole:
        """The whole run's table at once (never extended)."""

        def __init__(self, spec, n, seed):
            self.table = _whole_table(spec, n, seed, duration + 1.0)

        def extend(self, t, keep_from):  # pragma: no cover - a failure
            raise AssertionError("the whole table was extended")

    monkeypatch.setattr(system, "RollingSchedule", Whole)
    _, whole = run()
    assert rolled["energy"].max() > 0  # the springs worked: the sensors saw the obstacle
    assert set(rolled) == set(whole)
    for key, v in rolled.items():
        if isinstance(v, np.ndarray) and key != "ctrl_us":  # ctrl_us: wall time
            np.testing.assert_array_equal(v, whole[key], err_msg=key)
