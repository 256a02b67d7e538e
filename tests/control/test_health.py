"""The skin's health checks (springskin.control.health) on hand-made readings.

One sensor (or a few) on a point that moves with the first joint: J = [1, 0, ...] along x,
the obstacle straight ahead along +x, so that the robot's motion dq[0] > 0 shortens the
reading by dq[0]. Every check runs on both backends; the compiled tick equals the numpy
reference on random sequences.
"""

from __future__ import annotations

import numpy as np
import pytest

from springskin.control.health import HealthParams, SkinHealth
from springskin.control.memory import SkinMemory, ZoneFrames
from springskin.controller import SkinController, Target
from springskin.errors import SpringskinError

pytestmark = pytest.mark.usefixtures("backend")

N, NQ = 3, 2
DT = 0.001
JAC = np.zeros((N, 3, NQ))
JAC[:, 0, 0] = 1.0  # every sensor moves with q[0] along x
DIR = np.tile([1.0, 0.0, 0.0], (N, 1))  # and looks along +x


def _run(h: SkinHealth, distances, qs, ages=None, valid=None):
    out_d, out_ok = [], []
    for i, (d, q) in enumerate(zip(distances, qs, strict=True)):
        age = None if ages is None else np.asarray(ages[i], float)
        ok = np.ones(N, bool) if valid is None else np.asarray(valid[i], bool)
        dd, vv = h.filter(i * DT, np.asarray(q, float), np.asarray(d, float), DIR, ok, age, JAC)
        out_d.append(dd.copy())
        out_ok.append(vv.copy())
    return np.array(out_d), np.array(out_ok)


def test_a_reading_that_does_not_change_while_the_robot_closes_in_is_stuck():
    h = SkinHealth(N)
    T = 200
    qs = [[i * 0.0005, 0.0] for i in range(T)]  # 0.5 mm a tick towards the obstacle: 10 cm
    real = [0.8 - q[0] for q in qs]
    d = [[0.8, r, np.inf] for r in real]  # sensor 0 stuck at 0.8, sensor 1 sees it shorten
    dd, ok = _run(h, d, qs)
    # stuck once its own motion should have changed it by more than stuck_motion_m (5 cm)
    first = int(np.argmax(~ok[:, 0]))
    assert 95 <= first <= 105, first
    assert np.isnan(dd[first:, 0]).all()
    assert ok[:, 1].all() and ok[:, 2].all()  # the honest one and "nothing seen": never
    assert h.state()[0] == "stuck" and h.report()[0].stuck_ticks == T - first
    # its reading moves again: it is a sensor again (its first near frames after a failure
    # held back until ghost_frames (3) agree, as any sudden return)
    dd, ok = _run(h, [[0.6, 0.6, np.inf]] * 3, [[qs[-1][0], 0.0]] * 3)
    assert ok[:, 0].all() and dd[2, 0] == 0.6 and np.isinf(dd[1, 0])


def test_a_reading_held_between_frames_is_not_stuck():
    """A time-of-flight frame is held for a period: the check decides on new frames only."""
    h = SkinHealth(N, HealthParams(stuck_motion_m=0.01))
    T, period = 300, 50  # a frame every 50 ticks, 0.5 mm a tick: 2.5 cm between frames
    qs = [[i * 0.0005, 0.0] for i in range(T)]
    d, ages = [], []
    for i in range(T):
        frame = i - i % period
        d.append([0.8 - qs[frame][0]] * N)
        ages.append([(i - frame) * DT] * N)
    _, ok = _run(h, d, qs, ages)
    assert ok.all()


def test_a_single_frame_ghost_never_reaches_the_law_and_a_real_return_one_frame_late():
    h = SkinHealth(N, HealthParams(ghost_frames=2))  # a one-frame hold
    qs = [[0.0, 0.0]] * 6
    d = [
        [0.9, np.inf, 0.5],
        [0.05, np.inf, 0.5],  # a ghost on sensor 0
        [0.9, np.inf, 0.5],
        [0.9, 0.3, 0.5],  # sensor 1: a real return that appears at once
        [0.9, 0.3, 0.5],
        [0.9, 0.29, 0.5],
    ]
    dd, ok = _run(h, d, qs)
    assert ok.all()
    np.testing.assert_array_equal(dd[:, 0], [0.9, 0.9, 0.9, 0.9, 0.9, 0.9])
    # held one frame (the law sees the last frame's "nothing"), then taken
    np.testing.assert_array_equal(dd[:, 1], [np.inf, np.inf, np.inf, np.inf, 0.3, 0.29])
    assert h.report()[0].ghost_frames == 1 and h.report()[1].ghost_frames == 1
    # a return in the first frame is a sudden one too (before it: nothing, the range)
    np.testing.assert_array_equal(dd[:, 2], [np.inf] + [0.5] * 5)
    assert h.report()[2].ghost_frames == 1


def test_ghost_frames_in_a_row_are_held_until_as_many_agree_bounded_by_ghost_hold_s():
    """Two ghost frames in a row pass a one-frame hold; with ghost_frames 3 they are held.

    A real return that appears at once is taken on its third frame (two frames late); a
    slow frame rate takes it at the first agreeing frame ghost_hold_s after the jump.
    """
    h = SkinHealth(N, HealthParams(ghost_frames=3, ghost_hold_s=0.05))
    d = [
        [0.9, np.inf, 0.9],
        [0.05, np.inf, 0.9],  # sensor 0: a ghost two frames long
        [0.05, np.inf, 0.9],
        [0.9, 0.3, 0.9],  # sensor 1: a real return, at once
        [0.9, 0.3, 0.9],
        [0.9, 0.29, 0.9],
        [0.9, 0.28, 0.9],
    ]
    dd, ok = _run(h, d, [[0.0, 0.0]] * len(d))
    assert ok.all()
    np.testing.assert_array_equal(dd[:, 0], [0.9] * 7)  # the pair never reaches the law
    np.testing.assert_array_equal(dd[:, 1], [np.inf] * 5 + [0.29, 0.28])
    assert h.report()[0].ghost_frames == 1 and h.report()[1].ghost_frames == 1
    # the one-frame hold (ghost_frames 2) lets the pair through on its second frame
    h2 = SkinHealth(N, HealthParams(ghost_frames=2))
    dd2, _ = _run(h2, d, [[0.0, 0.0]] * len(d))
    assert dd2[2, 0] == 0.05
    # a frame every 40 ticks (25 Hz): the hold ends at the first agreeing frame 50 ms on,
    # the second frame after the jump: one frame late, as few frames agreed
    h3 = SkinHealth(N, HealthParams(ghost_frames=5, ghost_hold_s=0.05))
    per = 40
    rows, ages = [], []
    for i in range(4 * per):
        f = i // per
        rows.append([0.9 if f == 0 else 0.3, np.inf, 0.9])
        ages.append([(i % per) * DT] * N)
    dd3, _ = _run(h3, rows, [[0.0, 0.0]] * len(rows), ages)
    first = int(np.argmax(dd3[:, 0] < 0.5))
    assert first == 3 * per, first  # the jump at frame 1, taken at frame 3 (80 ms >= 50 ms)


def test_a_ghost_less_near_than_the_jump_passes_bounded_by_it():
    """The filter bounds a ghost's effect: at most ghost_jump_m nearer than the last frame."""
    h = SkinHealth(N, HealthParams(ghost_jump_m=0.25))
    d = [[0.4, 0.4, 0.4]] * 3 + [[0.2, 0.1, 0.4]]  # 0.4 taken on its third frame
    dd, _ = _run(h, d, [[0.0, 0.0]] * 4)
    assert dd[3, 0] == 0.2  # 0.2 nearer: passes
    assert dd[3, 1] == 0.4  # 0.3 nearer: held
    # nearer than a held reading by more than ghost_jump_m: neither confirms nor ends it
    h = SkinHealth(N, HealthParams(ghost_jump_m=0.25))
    d = [[0.4, 0.4, 0.4], [0.4, 0.1, 0.4], [0.4, 0.4, 0.4], [0.4, 0.4, 0.4]]
    dd, _ = _run(h, d, [[0.0, 0.0]] * 4)
    np.testing.assert_array_equal(dd[:, 1], [np.inf, np.inf, np.inf, 0.4])


def test_stale_and_future_stamps_fail():
    h = SkinHealth(N, HealthParams(max_age_s=0.1))
    dd, ok = _run(h, [[0.5, 0.5, 0.5]], [[0.0, 0.0]], ages=[[0.05, 0.2, -0.2]])
    np.testing.assert_array_equal(ok[0], [True, False, False])
    assert np.isnan(dd[0, 1:]).all()
    assert [r.stale_ticks for r in h.report()] == [0, 1, 1]


def test_a_sensor_failed_long_enough_guards_its_side():
    h = SkinHealth(N, HealthParams(blind_after_s=0.005))
    T = 10
    d = [[np.nan, 0.5, 0.5]] * T
    _run(h, d, [[0.0, 0.0]] * T)
    assert h.blind[0] and not h.blind[1:].any()
    normal = np.tile([1.0, 0.0, 0.0], (N, 1))
    qdot = np.array([0.3, 0.2])
    lim = np.array([1.0, 1.0])
    q = np.zeros(NQ)
    assert h.guard(qdot, normal, JAC, q, DT, lim, -np.inf * lim, np.inf * lim)
    np.testing.assert_allclose(qdot, [0.0, 0.2])  # no motion into the blind cone
    away = np.array([-0.3, 0.2])
    assert not h.guard(away, normal, JAC, q, DT, lim, -np.inf * lim, np.inf * lim)
    np.testing.assert_array_equal(away, [-0.3, 0.2])  # moving away is left alone


def test_the_compiled_tick_equals_the_numpy_reference():
    rng = np.random.default_rng(3)
    T = 400
    qs = np.cumsum(rng.normal(0, 0.002, (T, NQ)), axis=0)
    d = rng.choice([0.05, 0.3, 0.6, 0.9, np.inf, np.nan], size=(T, N))
    d[100:200, 0] = 0.7  # a stuck stretch
    ages = np.abs(rng.normal(0, 0.1, (T, N))) * (rng.random((T, N)) < 0.5)
    valid = rng.random((T, N)) > 0.1
    a = SkinHealth(N, jit=False)
    b = SkinHealth(N, jit=True)
    for h in (a, b):
        h._out = _run(h, d, qs, ages, valid)
    np.testing.assert_array_equal(a._out[0], b._out[0])
    np.testing.assert_array_equal(a._out[1], b._out[1])
    np.testing.assert_array_equal(a.counts, b.counts)
    assert a.report() == b.report()


def test_the_controller_without_health_checks_is_unchanged_and_with_them_reports():
    kw = {"skin": "base8", "task": "planar", "controller": "nsb-arctan"}
    plain = SkinController("youbot", **kw)
    checked = SkinController("youbot", **kw, health=True)
    q = np.zeros(plain.n)
    d = np.full(plain.N, np.inf)
    d[1] = 0.6
    v = np.tile([1.0, 0.0, 0.0], (plain.N, 1))
    ok = np.ones(plain.N, bool)
    target = Target(np.array([0.3, 0.1, 0.0]))
    for ctl in (plain, checked):
        ctl.prepare(q)
    a = plain.step(d, v, ok, target, 0.0)
    b = checked.step(d, v, ok, target, 0.0, age=np.zeros(plain.N))
    assert not np.array_equal(a.qdot, b.qdot)  # the first return held (sudden)
    a = plain.step(d, v, ok, target, 0.001)
    b = checked.step(d, v, ok, target, 0.001, age=np.zeros(plain.N))
    assert not np.array_equal(a.qdot, b.qdot)  # held until ghost_frames (3) frames agree
    a = plain.step(d, v, ok, target, 0.0015)
    b = checked.step(d, v, ok, target, 0.0015, age=np.zeros(plain.N))
    np.testing.assert_array_equal(a.qdot, b.qdot)  # then nothing wrong: the same command
    assert plain.health() is None
    assert [s.state for s in checked.health()] == ["ok"] * plain.N
    d[1] = np.nan
    checked.step(d, v, ok, target, 0.002, age=np.zeros(plain.N))
    assert checked.health()[1].state == "failed"
    with pytest.raises(SpringskinError, match="age"):
        checked.step(d, v, ok, target, 0.003, age=np.zeros(3))
    with pytest.raises(SpringskinError, match="health"):
        SkinController("youbot", **kw, health="yes")
    with pytest.raises(SpringskinError, match="max_age_s"):
        HealthParams(max_age_s=-1.0)


# -- stuck at "nothing seen": a contradiction with the memory ------------------------------------


def _two_sensors(jit: bool, empty_reach=None):
    """Two sensors side by side looking along +x, one zone each (its clearing cone 15°, the
    spread of its return 3°), 1 m reach."""
    axes = np.array([[[0.0, 0.0, 1.0]]] * 2)
    clear, spread = np.full((2, 1), np.radians(15.0)), np.full((2, 1), np.radians(3.0))
    mem = SkinMemory(axes, clear, spread, np.full(2, 1.0), empty_reach=empty_reach, jit=jit)
    pos = np.array([[0.0, 0.05, 0.0], [0.0, -0.05, 0.0]])
    nrm = np.tile([1.0, 0.0, 0.0], (2, 1))
    return mem, pos, nrm


def _loop(h: SkinHealth, mem: SkinMemory, pos, nrm, zones_of, T: int, period=1, occ=None):
    """The controller's order each tick: check_empty, filter, the frame withheld, memory.

    A frame every ``period`` ticks; ``zones_of(frame)`` its two zone distances."""
    jac = np.zeros((2, 3, NQ))
    dirs = nrm.copy()
    states, alive = [], []
    for i in range(T):
        t, f = i * DT, i // period
        z = np.array(zones_of(f), float).reshape(2, 1)
        fr = ZoneFrames(np.array([f, f]), np.full(2, f * period * DT), z)
        h.check_empty(fr, mem, pos, nrm, occ)
        age = np.full(2, t - f * period * DT)
        h.filter(t, np.zeros(NQ), z[:, 0].copy(), dirs, np.ones(2, bool), age, jac)
        zz = z.copy()
        zz[h.withhold] = np.nan
        mem.update(t, pos, nrm, ZoneFrames(fr.frame, fr.sample_t, zz))
        states.append(h.state())
        alive.append(mem.count)
    return states, alive


def test_a_sensor_stuck_at_nothing_seen_contradicts_what_is_in_its_cone():
    """Sensor 0 sees a wall at 0.5 m; sensor 1 (its cone over the same wall) from frame 3 on
    says "nothing": a wall seen 1 ms ago cannot have left its cone at 0.5 m/s.

    Sensor 1 comes after sensor 0 in the memory's update: without the check its "nothing"
    rays clear each point sensor 0 just placed (the memory ends every tick empty). With it,
    its frames are withheld from the first contradicted one, and after empty_frames (3) in a
    row it is failed as empty, until a frame of it sees something.
    """
    jit = h_jit()
    for check in (True, False):
        mem, pos, nrm = _two_sensors(jit)
        h = SkinHealth(2, HealthParams(empty=check, ghosts=False), jit=jit)
        states, alive = _loop(h, mem, pos, nrm, lambda i: [0.5, 0.5 if i < 3 else np.inf], 12)
        if check:
            assert [s[1] for s in states[:5]] == ["ok"] * 5  # 3 and 4: contradicted, withheld
            assert all(s[1] == "empty" for s in states[5:])
            assert min(alive) >= 1  # its rays did not clear the wall
            assert not h.valid[1] and np.isnan(h.d[1]) and h.report()[1].empty_ticks == 7
            assert h.report()[0].empty_ticks == 0
        else:
            assert all(s[1] == "ok" for s in states) and alive[-1] == 0
    # it sees something again: a sensor again
    mem, pos, nrm = _two_sensors(jit)
    h = SkinHealth(2, HealthParams(ghosts=False), jit=jit)
    states, _ = _loop(h, mem, pos, nrm, lambda i: [0.5, np.inf if 3 <= i < 10 else 0.5], 12)
    assert states[9][1] == "empty" and states[10][1] == "ok"
    # alone (sensor 0 turned away): what it saw itself a frame ago is as good a witness
    mem, pos, _ = _two_sensors(jit)
    nrm = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    h = SkinHealth(2, HealthParams(ghosts=False), jit=jit)
    states, _ = _loop(h, mem, pos, nrm, lambda i: [np.inf, 0.5 if i < 3 else np.inf], 8)
    assert states[-1] == ["ok", "empty"]


def test_nothing_seen_is_not_a_contradiction_when_nothing_says_so():
    """Not failed: an obstacle last seen longer ago than empty_confirm_s (frames 0.15 s apart),
    one beyond the reach, one outside the cone, and a self-masked sensor's "nothing" (empty
    reach 0) without the robot's geometry or with another body in front of the wall."""
    jit = h_jit()
    gone = lambda i: [0.5 if i < 3 else np.inf, 0.5 if i < 3 else np.inf]  # noqa: E731
    wall = lambda i: [0.5, np.inf]  # noqa: E731
    no_geoms = (np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int64), np.zeros(2, np.int64))
    arm = (np.array([[0.25, -0.05, 0.0]]), np.array([0.05]), np.array([7]), np.zeros(2, np.int64))
    cases = [
        (None, gone, 150, None),  # seen 0.15 s before the first "nothing": it may have left
        (None, lambda i: [0.98, np.inf], 1, None),  # beyond the reach less the margin
        (np.zeros(2), wall, 1, None),  # self-masked: "nothing" may be its body
        (np.zeros(2), wall, 1, arm),  # self-masked, another body in the cone before it
    ]
    for reach, zones, period, occ in cases:
        mem, pos, nrm = _two_sensors(jit, reach)
        h = SkinHealth(2, HealthParams(ghosts=False), jit=jit)
        states, _ = _loop(h, mem, pos, nrm, zones, 20 * period, period, occ)
        assert all(s == ["ok", "ok"] for s in states), (reach, period, states[-1])
    # the same self-masked sensor with the robot's geometry and nothing in front: empty
    mem, pos, nrm = _two_sensors(jit, np.zeros(2))
    h = SkinHealth(2, HealthParams(ghosts=False), jit=jit)
    states, _ = _loop(h, mem, pos, nrm, wall, 10, 1, no_geoms)
    assert states[-1] == ["ok", "empty"]
    # sensor 0 turned away: its wall is not in sensor 1's cone
    mem, pos, nrm = _two_sensors(jit)
    nrm = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    h = SkinHealth(2, HealthParams(ghosts=False), jit=jit)
    states, _ = _loop(h, mem, pos, nrm, wall, 20)
    assert all(s == ["ok", "ok"] for s in states)


def h_jit() -> bool:
    from springskin._jit import jit_enabled

    return jit_enabled()
