"""The sidestep (springskin.control.sidestep): direction, off-is-the-thesis, the person scene."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from control_helpers import base_tick

from springskin.control import NSB, Limits, Sidestep, make_controller
from springskin.control.sidestep import SidestepTracker
from springskin.control.types import InvalidParameter

DT = 0.01


def _walk(y_line: float, speed: float, *, T: float = 1.2, x0: float = 3.0):
    """Ticks of one base sensor at the origin seeing a point walk along -x at height y_line."""
    for k in range(int(T / DT)):
        t = k * DT
        inp = base_tick([[x0 - speed * t, y_line, 0.0]], x_d=[0.0, 0.0])
        yield replace(inp, t=t)


def _last_push(y_line: float, speed: float) -> tuple[np.ndarray, np.ndarray, SidestepTracker]:
    tr = SidestepTracker(gain=2.0, speed=0.8, bandwidth=5.0, dt=DT)
    for inp in _walk(y_line, speed):
        out = tr.apply(inp)
    return -inp.direction[0], -out.direction[0], tr


@pytest.mark.parametrize("y_line", [0.2, -0.2])
def test_a_point_walking_at_the_sensor_turns_the_push_away_from_its_line(y_line):
    plain, turned, tr = _last_push(y_line, 2.0)
    u = tr.velocity[0]
    assert u[0] == pytest.approx(-2.0, abs=0.1) and abs(u[1]) < 0.05  # the walk, measured
    assert tr.activation[0] == 1.0
    assert np.linalg.norm(turned) == pytest.approx(1.0)
    # the robot's middle (the sensor, at y 0) is on the other side of the line from y_line:
    # the turned push leans that way, by far more than the plain push does
    side = -np.sign(y_line)
    assert side * turned[1] > 0.8
    assert side * turned[1] > side * plain[1] + 0.5
    # perpendicular to the walk (x): the lean is the added component, the retreat shrinks
    assert abs(turned[0]) < abs(plain[0])


def test_a_standing_or_slow_obstacle_turns_nothing():
    for speed in (0.0, 0.3):  # standing; a walker slower than half the retreat speed
        plain, turned, tr = _last_push(0.2, speed)
        assert tr.activation[0] == 0.0
        np.testing.assert_array_equal(turned, plain)


def test_a_receding_obstacle_turns_nothing():
    plain, turned, tr = _last_push(0.2, -2.0)
    assert tr.activation[0] == 0.0
    np.testing.assert_array_equal(turned, plain)


def test_a_new_obstacle_restarts_the_estimate():
    tr = SidestepTracker(2.0, 0.8, 5.0, DT)
    for inp in _walk(0.2, 2.0):
        tr.apply(inp)
    assert tr.velocity[0, 0] < -1.5
    far = replace(base_tick([[0.0, 1.5, 0.0]], x_d=[0.0, 0.0]), t=1.0)  # another, 1.5 m off
    out = tr.apply(far)
    np.testing.assert_array_equal(tr.velocity[0], [0.0, 0.0])
    np.testing.assert_array_equal(out.direction, far.direction)


def _ctrl(**kw):
    return make_controller(
        "nsb-linear", n=3, limits=Limits.unbounded(10.0, 3), dt=DT, task="planar", **kw
    )


def test_off_by_default_and_identical_commands_when_nothing_moves_fast(backend):
    assert NSB().sidestep is None
    assert "sidestep_gain" not in NSB().params().extra
    plain, side = _ctrl(closing_gain=1.0), _ctrl(closing_gain=1.0, sidestep_gain=2.0)
    assert plain._sidestep is None and side._sidestep is not None
    for inp in _walk(0.2, 0.3, T=2.0, x0=0.8):  # a slow walker: the sidestep never acts
        a, b = plain.step(inp), side.step(inp)
        np.testing.assert_array_equal(a.qdot, b.qdot)


def test_a_fast_walker_moves_the_base_out_of_its_line(backend):
    def lateral(**kw):
        c = _ctrl(**kw)
        cmds = [c.step(inp).qdot for inp in _walk(0.2, 2.0)]
        return cmds[-1]

    # the closing springs (as SkinBench's contestant) make the walker's spring act from afar
    plain, side = lateral(closing_gain=1.0), lateral(closing_gain=1.0, sidestep_gain=2.0)
    assert plain[0] < 0.0 and side[0] < 0.0  # both back off
    assert side[1] < plain[1] - 0.05 and side[1] < -abs(side[0])  # mostly out of the line


def test_sidestep_parameters_are_validated_and_round_trip():
    for key, bad in (("gain", -1.0), ("speed", 0.0), ("bandwidth", 0.0)):
        with pytest.raises(InvalidParameter, match=f"sidestep_{key}"):
            Sidestep(**{key: bad})
    with pytest.raises(InvalidParameter, match="NSB.sidestep"):
        NSB(sidestep=2.0)
    spec = NSB(sidestep=Sidestep(3.0, 0.7, 4.0))
    assert NSB.from_params("linear", spec.params()) == spec
    c = spec.build(n=3, limits=Limits.unbounded(10.0, 3), dt=DT, task="planar")
    assert (c.sidestep_gain, c.sidestep_speed, c.sidestep_bandwidth) == (3.0, 0.7, 4.0)


# -- the person walking at the base at 2.0 m/s (SkinBench person-approach) -------------------
def _person_run(index: int, sidestep: bool, mode: str, sensor_model: str) -> dict:
    from springskin.bench.skinbench import _run

    name = "nsb-linear+escape+closing" + ("+sidestep" if sidestep else "")
    return _run(("person-approach", index, name, mode, None, sensor_model, None, "tof87"))


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_person_3_at_2_m_s_is_stepped_aside_from_with_ideal_sensors(mode):
    without = _person_run(3, False, mode, "ideal")
    with_ = _person_run(3, True, mode, "ideal")
    assert without["collisions"] > 0  # fled along the walk and caught
    assert with_["collisions"] == 0 and with_["clearance_m"] > 0.2


def test_person_1_at_2_m_s_is_stepped_aside_from_with_the_8x8_zones_and_memory():
    without = _person_run(1, False, "dynamic", "vl53l5cx-8x8")
    with_ = _person_run(1, True, "dynamic", "vl53l5cx-8x8")
    assert without["memory"] and with_["memory"]
    assert without["collisions"] > 0
    assert with_["collisions"] == 0 and with_["clearance_m"] > 0.2
