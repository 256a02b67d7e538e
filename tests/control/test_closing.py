"""Springs that see motion (``closing_gain``): the closing-speed observers and the grown springs."""

from __future__ import annotations

import numpy as np
import pytest
from control_helpers import base_tick
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin._jit import jit_enabled
from springskin.control import Limits, make_controller
from springskin.control.closing import JUMP, ClosingSpeed
from springskin.control.nsb import NSBController
from springskin.control.types import InvalidParameter


def _run(d_of_t, T=1.0, dt=0.001, gain=0.5, bandwidth=10.0, valid=None):
    """The growth of one spring over a run, on the backend the ``backend`` fixture chose."""
    obs = ClosingSpeed(gain, bandwidth, dt, jit=jit_enabled())
    out = []
    for i in range(int(round(T / dt))):
        t = i * dt
        inp = base_tick([[0.5, 0.0, 0.0]], x_d=[0.0, 0.0])
        inp.distance = np.array([d_of_t(t)])
        inp.t = t
        if valid is not None:
            inp.valid = np.array([valid(t)])
        grown = obs.apply(inp)
        out.append(grown.rest_length[0] - inp.rest_length[0])
        assert grown.threshold[0] - inp.threshold[0] == pytest.approx(out[-1], abs=1e-15)
    return np.array(out), obs


def test_a_steady_approach_is_measured_and_grows_the_spring(backend):
    grow, obs = _run(lambda t: 1.5 - 0.8 * t)
    assert obs.closing[0] == pytest.approx(0.8, rel=0.02)  # 10 time constants in
    assert grow[-1] == pytest.approx(0.5 * 0.8, rel=0.02)


def test_a_receding_obstacle_grows_nothing(backend):
    grow, _ = _run(lambda t: 0.5 + 0.8 * t)
    assert np.all(grow == 0.0)


def test_noisy_readings_give_a_steady_estimate(backend):
    rng = np.random.default_rng(0)
    noise = rng.normal(0.0, 0.005, 2000)  # 5 mm, every tick at 1 kHz
    grow, _ = _run(lambda t: 2.0 - 0.6 * t + noise[int(round(t / 0.001))], T=2.0, gain=1.0)
    tail = grow[1000:]
    assert abs(tail.mean() - 0.6) < 0.03
    assert tail.std() < 0.02  # a raw finite difference of this noise has 7 m/s of it


def test_readings_held_by_a_slow_sensor_are_smoothed(backend):
    # a 30 Hz sensor read by a 1 kHz loop: the value changes every 33 ticks
    grow, _ = _run(lambda t: 2.0 - 0.6 * (np.floor(t * 30.0) / 30.0), T=2.0, gain=1.0)
    tail = grow[1000:]
    assert abs(tail.mean() - 0.6) < 0.03
    assert tail.max() < 0.7


def test_failed_readings_and_jumps_restart_the_observer(backend):
    grow, obs = _run(lambda t: 1.5 - 0.8 * t, valid=lambda t: not 0.5 <= t < 0.501)
    assert grow[500] == 0.0 and grow[501] == 0.0  # failed, then restarted at v = 0
    assert grow[-1] > 0.3  # and tracking again
    jump, _ = _run(lambda t: 1.5 - 0.8 * t - (JUMP + 0.1) * (t >= 0.5))
    assert jump[500] == 0.0  # another obstacle became the nearest: no spike


def test_a_closing_obstacle_compresses_the_grown_springs_first(backend):
    def c(gain):
        return make_controller(
            "nsb-linear",
            n=3,
            limits=Limits.unbounded(10.0, 3),
            dt=0.01,
            task="planar",
            closing_gain=gain,
        )

    plain, seeing = c(0.0), c(1.0)
    assert seeing._closing.jit == (backend == "kernel")
    for i in range(60):  # an obstacle closing at 1 m/s, still beyond the 0.9 m rest length
        inp = base_tick([[1.6 - 0.01 * i, 0.0, 0.0]], x_d=[0.0, 0.0])
        inp.t = 0.01 * i
        a, b = plain.step(inp), seeing.step(inp)
    assert a.diagnostics.sigma == 0.0 and a.diagnostics.lam == 0.0
    assert b.diagnostics.sigma > 0.0 and b.qdot[0] < 0.0  # already backing away
    assert seeing.closing_speed[0] == pytest.approx(1.0, rel=0.1)
    seeing.reset()
    assert seeing.closing_speed.shape == (0,)
    assert plain.closing_speed is None


def test_closing_parameters_are_validated():
    for key, bad in (("closing_gain", -0.1), ("closing_bandwidth", 0.0)):
        with pytest.raises(InvalidParameter, match=key):
            make_controller(
                "nsb-arctan", n=3, limits=Limits.unbounded(1.0, 3), dt=0.01, **{key: bad}
            )


def test_the_closing_kernel_equals_the_numpy_observers():
    rng = np.random.default_rng(5)
    N = 12
    a, b = ClosingSpeed(0.7, 8.0, 0.01), ClosingSpeed(0.7, 8.0, 0.01, jit=True)
    d0 = rng.uniform(0.2, 1.5, N)
    speed = rng.uniform(-1.0, 1.0, N)
    tracked = 0.0
    drift = rng.normal(0.0, 0.5, (N, 3))  # the sensors move too [m/s]
    for i in range(200):
        inp = base_tick(np.zeros((N, 3)) + [1.0, 0.0, 0.0], x_d=[0.0, 0.0])
        inp.sensor_pos = drift * 0.01 * i
        inp.distance = d0 - speed * 0.01 * i + rng.normal(0, 0.003, N)
        inp.distance[rng.random(N) < 0.05] = rng.choice([np.inf, np.nan])
        inp.distance[rng.random(N) < 0.02] += 0.5  # a jump
        inp.valid = rng.random(N) > 0.03
        inp.t = 0.01 * i
        ga, gb = a.apply(inp), b.apply(inp)
        np.testing.assert_allclose(gb.rest_length, ga.rest_length, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(gb.threshold, ga.threshold, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(b.closing, a.closing, rtol=1e-12, atol=1e-14)
        tracked = max(tracked, a.closing.max())
    assert tracked > 0.3  # the observers did track approaches


def _moving_sensor(sensor_x, obstacle_x, *, jit, T=1.0, dt=0.001):
    """The closing estimate of one sensor at ``sensor_x(t)`` seeing a point at ``obstacle_x(t)``."""
    obs = ClosingSpeed(1.0, 10.0, dt, jit=jit)
    for i in range(int(round(T / dt))):
        t = i * dt
        s, o = sensor_x(t), obstacle_x(t)
        inp = base_tick([[o - s, 0.0, 0.0]], x_d=[0.0, 0.0])  # distance o - s, direction +x
        inp.sensor_pos = np.array([[s, 0.0, 0.0]])
        inp.t = t
        obs.apply(inp)
    return obs.closing[0]


@pytest.mark.parametrize("jit", [False, True])
def test_fleeing_does_not_shrink_the_spring(jit):
    # the obstacle closes at 0.9 m/s while the sensor backs away at 0.4 m/s: the distance
    # falls at 0.5 m/s only, but the spring keeps the obstacle's own 0.9 m/s
    c = _moving_sensor(lambda t: -0.4 * t, lambda t: 1.5 - 0.9 * t, jit=jit)
    assert c == pytest.approx(0.9, rel=0.02)
    # approaching a standing point: the relative speed, as before
    c = _moving_sensor(lambda t: 0.3 * t, lambda t: 1.5, jit=jit)
    assert c == pytest.approx(0.3, rel=0.02)
    # backing away from a standing point: nothing closes
    assert _moving_sensor(lambda t: -0.3 * t, lambda t: 1.5, jit=jit) == pytest.approx(
        0.0, abs=0.01
    )


@pytest.mark.usefixtures("backend")
@settings(max_examples=12, deadline=None)
@given(
    sensor_speed=st.floats(-0.5, 0.5),
    obstacle_speed=st.floats(-0.5, 0.5),
    bandwidth=st.floats(10.0, 40.0),
)
def test_the_observers_converge_to_the_closed_form_of_two_ramps(
    sensor_speed, obstacle_speed, bandwidth
):
    # The sensor moves at a along +x, the point it sees at b: the distance falls at a - b.
    # Both lags settle on the ramps' slopes, so (written here, independently of the
    # observers) c = max(-(b - a) - min(a, 0), 0): the obstacle's approach kept while fleeing.
    a, b = sensor_speed, obstacle_speed
    dt = 0.001
    obs = ClosingSpeed(0.5, bandwidth, dt, jit=jit_enabled())
    for i in range(int(15.0 / bandwidth / dt)):  # 15 time constants
        t = i * dt
        s, o = a * t, 1.5 + b * t
        inp = base_tick([[o - s, 0.0, 0.0]], x_d=[0.0, 0.0])
        inp.sensor_pos = np.array([[s, 0.0, 0.0]])
        inp.t = t
        grown = obs.apply(inp)
    expected = max(-(b - a) - min(a, 0.0), 0.0)
    assert obs.closing[0] == pytest.approx(expected, abs=1e-3)
    assert grown.rest_length[0] - inp.rest_length[0] == pytest.approx(0.5 * expected, abs=1e-3)


def test_a_sensor_starting_to_flee_keeps_the_obstacles_own_approach_throughout(backend):
    # The obstacle closes at 0.9 m/s all along; once the observer has settled, the sensor
    # starts backing away at 0.4 m/s. The distance's rate and the sensor's own rate of approach
    # go through the same two lags, so c stays at 0.9 m/s during the transient too (a lag of
    # u_hat slower or faster than that of v_hat would show as a dip or a bump of several cm/s).
    dt = 0.001
    obs = ClosingSpeed(1.0, 10.0, dt, jit=jit_enabled())
    worst = 0.0
    for i in range(2200):
        t = i * dt
        s, o = -0.4 * max(t - 1.5, 0.0), 2.5 - 0.9 * t
        inp = base_tick([[o - s, 0.0, 0.0]], x_d=[0.0, 0.0])
        inp.sensor_pos = np.array([[s, 0.0, 0.0]])
        inp.t = t
        obs.apply(inp)
        if t >= 1.5:
            worst = max(worst, abs(obs.closing[0] - 0.9))
    assert worst < 0.01


def test_a_custom_combination_keeps_compiled_observers():
    """The law falls back to numpy for a callable λ; the observers, which never read it, not."""
    if not jit_enabled():
        pytest.skip("kernels switched off")

    def custom(margin):
        return 1.0 if margin < 0.0 else 0.0

    def nsb(**kw):
        return NSBController(3, Limits.unbounded(1.0, 3), 0.01, custom, closing_gain=0.5, **kw)

    assert not nsb().jit  # the law: numpy
    assert nsb()._closing.jit  # the observers: compiled
    assert not nsb(jit=False)._closing.jit
