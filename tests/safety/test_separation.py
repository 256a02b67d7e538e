"""The separation distance of ISO/TS 15066: each term from its source, the stop measured."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import pytest
from typer.testing import CliRunner

from springskin import SkinController
from springskin.cli import app
from springskin.safety import HUMAN_SPEED, max_point_speed, measure_stop, separation_distance
from springskin.safety.separation import _collision_points, _world_points
from springskin.sensing.schedule import max_age
from springskin.sensing.tof import tof_spec

ONE_SLIDE = """
<mujoco>
  <worldbody>
    <body name="cart">
      <joint name="x" type="slide" axis="1 0 0" range="-1 1"/>
      <geom type="box" size="0.1 0.1 0.1" mass="1"/>
      <site name="tool" pos="0.1 0 0"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_a_single_slide_moves_every_point_at_its_speed_limit() -> None:
    ctl = SkinController(mujoco.MjModel.from_xml_string(ONE_SLIDE), "auto:2", task="position")
    assert max_point_speed(ctl, np.array([0.7]), samples=4) == pytest.approx(0.7, rel=1e-12)


@pytest.fixture(scope="module")
def youbot() -> SkinController:
    return SkinController("youbot", "base8", task="position")


def test_the_fastest_point_is_a_corner_of_the_speed_box_and_bounds_every_command(youbot) -> None:
    """No joint speed within the limits moves a point faster than max_point_speed says."""
    qmax = np.asarray(youbot.limits.qdot_max, float)
    v = max_point_speed(youbot, qmax, samples=8, seed=3)
    m = youbot.kin.model
    d = mujoco.MjData(m)
    local, bodies = _collision_points(m)
    rng = np.random.default_rng(3)  # the function's poses: the same seed, the same draws
    speeds = np.random.default_rng(4)
    lo, hi = youbot.kin.info.q_min, youbot.kin.info.q_max
    jacp = np.zeros((3, m.nv))
    finite = np.isfinite(lo)
    best = 0.0
    for _ in range(8):
        q = np.zeros(m.nq)
        q[finite] = rng.uniform(lo[finite], hi[finite])  # the same poses as the function's
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        for p, b in zip(_world_points(m, d, local, bodies), bodies, strict=True):
            mujoco.mj_jac(m, d, jacp, None, p, int(b))
            inside = speeds.uniform(-1, 1, (200, m.nv)) * qmax  # random speeds within the box
            assert np.linalg.norm(inside @ jacp.T, axis=1).max() <= v + 1e-9
            corner = np.array(list(itertools.product((-1.0, 1.0), repeat=m.nv))) * qmax
            best = max(best, float(np.linalg.norm(corner @ jacp.T, axis=1).max()))
    assert best == pytest.approx(v, rel=1e-12)
    # and it is more than the base's own top speed: the arm adds to it
    assert v > np.hypot(qmax[0], qmax[1])


def test_a_kinematic_robot_stops_in_one_tick_where_it_is() -> None:
    stop = measure_stop("youbot", t_s=0.002, mode="kinematic")
    assert stop.time_s == pytest.approx(0.002) or stop.time_s == 0.0
    assert stop.distance_m < 1e-12
    assert stop.tracking_m < 1e-9
    assert stop.speed_m_s > 1.0  # it was moving at speed when told to stop


def test_a_dynamic_robot_needs_time_and_distance_to_stop_and_comes_to_rest() -> None:
    stop = measure_stop("youbot", t_s=0.002, mode="dynamic")
    assert stop.mode == "dynamic"
    assert 0.01 < stop.time_s < 1.5
    assert 0.0 < stop.distance_m
    # a body that decelerates covers less than its speed at the stop times the stop's time
    # plus the servos' lag it still catches up on
    assert stop.distance_m <= stop.speed_m_s * stop.time_s + stop.tracking_m


@pytest.fixture(scope="module")
def stop():
    return measure_stop("youbot", t_s=0.002, mode="dynamic")


@pytest.mark.parametrize("kind", ["vl53l5cx-8x8", "vl53l1x", "ideal"])
def test_every_term_from_its_source(kind: str, stop, youbot) -> None:
    sp = separation_distance("youbot", sensor_model=kind, t_s=0.002, stop=stop)
    terms = {t.symbol: t.value for t in sp.terms}
    assert list(terms) == ["S_h", "S_r", "S_s", "C", "Z_d", "Z_r"]
    if kind == "ideal":
        T_r = 2 * 0.002
        sigma = 0.0
    else:
        spec = tof_spec(kind)
        T_r = max_age(spec) + 0.002  # the held reading's age bound, measured in its own tests
        assert T_r > 1 / spec.rate_hz + spec.budget_s  # at least a period and a measurement
        sigma = spec.noise + spec.noise_rel * sp.total
        sigma += (spec.bias + (spec.bias_rel + spec.bias_dark) * sp.total) / 3  # black target
    assert sp.reaction_time_s == pytest.approx(T_r, rel=1e-12)
    assert terms["S_h"] == pytest.approx(HUMAN_SPEED * (T_r + stop.time_s), rel=1e-12)
    assert terms["S_r"] == pytest.approx(sp.robot_speed_m_s * T_r, rel=1e-12)
    assert terms["S_s"] == stop.distance_m
    assert terms["Z_d"] == pytest.approx(3 * sigma, rel=1e-9, abs=1e-12)
    assert sp.total == pytest.approx(sum(terms.values()), rel=1e-12)


def test_a_slower_sensor_needs_a_larger_distance(stop) -> None:
    fast = separation_distance("youbot", sensor_model="vl53l5cx-4x4", stop=stop).total
    slow = separation_distance("youbot", sensor_model="vl53l5cx-8x8", stop=stop).total
    assert slow > fast


def test_the_command_prints_each_term_and_refuses_an_unknown_model() -> None:
    runner = CliRunner()
    ok = runner.invoke(app, ["safety", "youbot", "--kinematic", "--t-s", "0.002"])
    assert ok.exit_code == 0, ok.output
    for symbol in ("S_h", "S_r", "S_s", "Z_d", "Z_r", "S_p ="):
        assert symbol in ok.output
    bad = runner.invoke(app, ["safety", "youbot", "--sensor-model", "vl99"])
    assert bad.exit_code == 2
    assert "vl53l5cx-8x8" in bad.output  # the valid names are listed


SPRINGS = {"rest_length": 0.9, "threshold": 0.4, "range": 2.5}
STOWED = [0.0, 0.0, 0.0, 0.0, 1.4, 1.0, 0.5, 0.0]


def _reaction(mode: str, kind: str = "ideal", **params: float):
    from springskin.safety import measure_reaction

    return measure_reaction(
        "youbot",
        skin="base8",
        sensor_model=kind,
        human_speed=HUMAN_SPEED,
        t_s=0.005,
        params={"eps": 0.08, **params},
        skin_params=SPRINGS,
        initial_q=STOWED,
        mode=mode,
    )


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_the_controller_acts_on_a_person_only_when_a_spring_passes_its_threshold(mode) -> None:
    # the thesis's springs: nothing happens until a reading is within f + eps, however far
    # the skin sees; the person walks the difference meanwhile
    plain = _reaction(mode)
    assert plain.mode == mode and plain.seen_m > 2.3  # read as soon as within the 2.5 m range
    assert 0.4 < plain.acted_m <= 0.4 + 0.08 + HUMAN_SPEED * 0.005
    walked = (plain.seen_m - plain.acted_m) / HUMAN_SPEED
    assert plain.processing_s == pytest.approx(walked, abs=0.02)
    # closing springs reach ahead by closing_gain times the estimated closing speed
    closing = _reaction(mode, closing_gain=1.0)
    assert closing.acted_m > 1.5 and closing.processing_s < 0.5 * plain.processing_s
    assert closing.processing_s > 0.05  # the observer needs time to see the closing speed


def test_the_processing_time_is_part_of_t_r_and_s_p_grows_with_it(stop) -> None:
    from springskin.errors import InvalidParameter

    react = _reaction("dynamic", "vl53l5cx-8x8", closing_gain=1.0)
    assert np.isfinite(react.processing_s) and react.processing_s > 0.1
    kw = {"skin": "base8", "sensor_model": "vl53l5cx-8x8", "t_s": 0.005, "stop": stop}
    without = separation_distance("youbot", **kw)
    with_p = separation_distance("youbot", reaction=react, **kw)
    assert with_p.reaction_time_s == pytest.approx(
        without.reaction_time_s + react.processing_s, rel=1e-12
    )
    s_h = {t.symbol: t for t in with_p.terms}["S_h"]
    assert s_h.value == pytest.approx(
        HUMAN_SPEED * (with_p.reaction_time_s + stop.time_s), rel=1e-12
    )
    assert "processing" in s_h.source and "measured" in s_h.source
    grown = (HUMAN_SPEED + with_p.robot_speed_m_s) * react.processing_s
    assert with_p.total - without.total >= grown  # and Z_d grows with the distance
    assert with_p.as_dict()["reaction"]["processing_s"] == react.processing_s
    with pytest.raises(InvalidParameter, match="measured with 'ideal'"):
        separation_distance("youbot", skin="base8", sensor_model="ideal", stop=stop, reaction=react)
    with pytest.raises(InvalidParameter, match="human_speed"):
        _reaction_at(0.0)


def _reaction_at(speed: float):
    from springskin.safety import measure_reaction

    return measure_reaction("youbot", skin="base8", sensor_model="ideal", human_speed=speed)
