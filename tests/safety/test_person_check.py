"""SkinBench's person family against S_p, with the controller's processing time counted.

ISO/TS 15066's protective separation distance (:mod:`springskin.safety`) says how far the
skin must see a person approaching at 1.6 m/s for the robot to stop before the intrusion
distance C. Its T_r includes the processing until the robot acts: the spring controller acts
only once a spring (grown by the closing speed) passes its threshold, a third of a second
after its first reading of the person (measured). Counted, S_p is longer than
``person-approach``'s 2.5 m range for ideal sensors and for the VL53L5CX in 8x8 mode, so
the family no longer covers the claim; a walking person still does not touch the robot on
the shipped real-sensor skin ``tof87`` (dynamic and kinematic mode, the skin's memory on
with the 8x8 zones, as by default).
"""

from __future__ import annotations

import pytest

from springskin.bench.separation_check import SKIN, person_check, reaction
from springskin.bench.skinbench import scene_draw
from springskin.errors import SpringskinError
from springskin.safety import HUMAN_SPEED, measure_stop, sensed_range, separation_distance
from springskin.scenes.families import PERSON_RANGE, SCENE_T_S

#: A person-approach scene whose person walks at 1.6 m/s.
SCENE = 4
CONTESTANT = "nsb-linear+escape+closing"


@pytest.fixture(scope="module")
def stop():
    return measure_stop("youbot", skin="base8", t_s=0.001, mode="dynamic")


@pytest.mark.parametrize("kind", ["ideal", "vl53l5cx-8x8"])
def test_the_familys_range_is_short_of_s_p_once_the_processing_counts(kind, stop) -> None:
    kw = {"skin": SKIN, "sensor_model": kind, "t_s": SCENE_T_S, "stop": stop}
    sensing_only = separation_distance("youbot", **kw)
    assert sensed_range(kind, PERSON_RANGE) >= sensing_only.total  # the figure it was made for
    react = reaction(SKIN, kind, HUMAN_SPEED, CONTESTANT, "dynamic")
    assert 0.2 < react.processing_s < 0.6  # the closing observer and the grown threshold
    assert react.acted_m < react.seen_m - HUMAN_SPEED * 0.2  # the person walked meanwhile
    sp = separation_distance("youbot", reaction=react, **kw)
    assert sp.total > sensed_range(kind, PERSON_RANGE)


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
@pytest.mark.parametrize("kind", ["ideal", "vl53l5cx-8x8"])
def test_a_person_at_the_default_approach_speed_does_not_touch_the_real_sensor_skin(
    kind, mode, stop
) -> None:
    assert scene_draw("person-approach", SCENE).obstacles[0]["motion"]["speed"] == HUMAN_SPEED
    check = person_check(SCENE, kind, stop=stop, mode=mode)
    assert check.mode == mode and check.speed_m_s == HUMAN_SPEED and check.skin == "tof87"
    assert check.processing_s > 0.2 and not check.covered  # S_p counts the processing ...
    assert check.collisions == 0 and check.min_distance_m >= check.intrusion_m  # ... it held
    assert check.holds
    # the person did come near: the robot moved out of the way, the scene was no walk-by
    assert check.min_distance_m < 0.6


def test_a_bad_contestant_is_a_clear_error() -> None:
    with pytest.raises(SpringskinError, match="contestant: expected one of"):
        person_check(0, "ideal", contestant="mink (exact geometry)")


def test_closing_springs_that_reach_farther_act_sooner_and_a_bad_range_is_refused() -> None:
    base = reaction(SKIN, "ideal", HUMAN_SPEED, CONTESTANT, "dynamic")
    far = reaction(SKIN, "ideal", HUMAN_SPEED, CONTESTANT, "dynamic", (("closing_gain", 3.0),))
    assert far.processing_s < 0.6 * base.processing_s and far.acted_m > base.acted_m
    with pytest.raises(SpringskinError, match="skin_range: expected a finite range > 0"):
        person_check(0, "ideal", skin_range=-1.0)
