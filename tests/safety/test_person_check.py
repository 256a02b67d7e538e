"""SkinBench's person family checks S_p: seen from at least S_p, a person at 1.6 m/s stays out.

ISO/TS 15066's protective separation distance (:mod:`springskin.safety`) says how far the
skin must see a person approaching at 1.6 m/s for the robot to keep them farther than the
intrusion distance C. ``person-approach``'s skin sees that far for ideal sensors and for the
VL53L5CX in 8x8 mode, and a walking person there never touches the robot (dynamic mode, the
skin's memory on with the 8x8 zones, as by default).
"""

from __future__ import annotations

import pytest

from springskin.bench.separation_check import person_check
from springskin.bench.skinbench import scene_draw
from springskin.errors import SpringskinError
from springskin.safety import HUMAN_SPEED, measure_stop, sensed_range, separation_distance
from springskin.scenes.families import PERSON_RANGE, SCENE_T_S

#: A person-approach scene whose person walks at 1.6 m/s.
SCENE = 4


@pytest.fixture(scope="module")
def stop():
    return measure_stop("youbot", skin="base8", t_s=0.001, mode="dynamic")


@pytest.mark.parametrize("kind", ["ideal", "vl53l5cx-8x8"])
def test_the_person_familys_skin_sees_at_least_s_p(kind, stop) -> None:
    sp = separation_distance("youbot", sensor_model=kind, t_s=SCENE_T_S, stop=stop)
    assert sensed_range(kind, PERSON_RANGE) >= sp.total
    # and case 1's 1 m would not do for either
    assert sensed_range(kind, 1.0) < sp.total


@pytest.mark.parametrize("kind", ["ideal", "vl53l5cx-8x8"])
def test_a_person_at_the_default_approach_speed_never_comes_closer_than_c(kind, stop) -> None:
    assert scene_draw("person-approach", SCENE).obstacles[0]["motion"]["speed"] == HUMAN_SPEED
    check = person_check(SCENE, kind, stop=stop)
    assert check.mode == "dynamic" and check.speed_m_s == HUMAN_SPEED
    assert check.covered  # the skin sees at least S_p ...
    assert check.collisions == 0 and check.min_distance_m >= check.intrusion_m  # ... it holds
    assert check.holds
    # the person did come near: the robot moved out of the way, the scene was no walk-by
    assert check.min_distance_m < 0.6


def test_a_bad_contestant_is_a_clear_error() -> None:
    with pytest.raises(SpringskinError, match="contestant: expected one of"):
        person_check(0, "ideal", contestant="mink (exact geometry)")
