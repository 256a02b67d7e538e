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
    # its reading moves again: it is a sensor again (its first near frame after a failure
    # held back, as any sudden return)
    dd, ok = _run(h, [[0.6, 0.6, np.inf]] * 2, [[qs[-1][0], 0.0]] * 2)
    assert ok[:, 0].all() and dd[1, 0] == 0.6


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
    h = SkinHealth(N)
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


def test_a_ghost_less_near_than_the_jump_passes_bounded_by_it():
    """The filter bounds a ghost's effect: at most ghost_jump_m nearer than the last frame."""
    h = SkinHealth(N, HealthParams(ghost_jump_m=0.25))
    d = [[0.4, 0.4, 0.4], [0.4, 0.4, 0.4], [0.2, 0.1, 0.4]]
    dd, _ = _run(h, d, [[0.0, 0.0]] * 3)
    assert dd[2, 0] == 0.2  # 0.2 nearer: passes
    assert dd[2, 1] == 0.4  # 0.3 nearer: held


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
    assert not np.array_equal(a.qdot, b.qdot)  # the first return held a frame (sudden)
    a = plain.step(d, v, ok, target, 0.001)
    b = checked.step(d, v, ok, target, 0.001, age=np.zeros(plain.N))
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
