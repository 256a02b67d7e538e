"""``springskin tune``: the springs and gain it picks stop an approach where its rule says."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from springskin.analysis.tune import tune
from springskin.cli import app
from springskin.controller import SkinController, Target
from springskin.errors import InvalidParameter
from springskin.robot.skin import load_skin

SLIDER = """<mujoco model="slider">
  <custom><numeric name="qdot_max" data="1.0"/></custom>
  <worldbody>
    <body name="cart"><joint name="x" type="slide" axis="1 0 0" range="-50 50"/>
      <geom type="box" size="0.05 0.05 0.05" mass="1"/></body>
  </worldbody>
</mujoco>
"""
ONE = """[[sensor]]
name = "front"
link = "cart"
position = [0.05, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
rest_length = 0.4
threshold = 0.2
range = 0.5
"""


@pytest.fixture
def slider(tmp_path: Path) -> tuple[Path, Path]:
    (tmp_path / "slider.xml").write_text(SLIDER)
    (tmp_path / "one.toml").write_text(ONE)
    return tmp_path / "slider.xml", tmp_path / "one.toml"


def _approach(robot: Path, skin: Path, t, v_o: float, rate_hz: float) -> np.ndarray:  # noqa: ANN001
    """A wall closing on the cart's sensor at v_o from the sensor's range; readings sampled at
    rate_hz and held; returns the true distance at each 1 ms tick over 15 s."""
    sk = load_skin(skin, ("cart",)).with_params(
        rest_length=t.rest_length, threshold=t.threshold, range=t.range
    )
    ctl = SkinController(robot, skin=sk, params={"gamma_o": t.gamma_o}, frame="cart", dt=1e-3)
    q, held, out = np.zeros(1), np.inf, []
    hold_every = round(1000 / rate_hz)
    for k in range(15000):
        sp = ctl.prepare(q)
        d_true = 0.05 + t.range - v_o * k * 1e-3 - sp.pos[0, 0]
        if k % hold_every == 0:
            held = d_true if d_true < t.range else np.inf
        cmd = ctl.step(np.array([held]), np.array([[1.0, 0, 0]]), np.array([True]),
                       Target(np.zeros(3)), k * 1e-3)  # fmt: skip
        q = q + cmd.qdot * 1e-3
        out.append(d_true)
    return np.array(out)


def test_the_tuned_springs_stop_the_approach_where_the_rule_says(slider) -> None:  # noqa: ANN001
    robot, skin = slider
    t = tune(str(robot), str(skin), obstacle_speed=0.3, sensor_range=0.5, rate_hz=50)
    assert t.feasible and t.tau == pytest.approx(0.02)
    assert t.rest_length == pytest.approx(0.5 - 0.3 * 0.02)  # seen in time
    assert t.gamma_lo == pytest.approx(2 * 0.3 / (t.rest_length - 0.05))
    assert t.gamma_o == pytest.approx(2 * t.gamma_lo)  # within 2 v_max / (r - d_min) = 4.5
    assert t.threshold <= t.rest_length <= t.range
    d = _approach(robot, skin, t, 0.3, 50)
    # measured: the cart recedes at the wall's speed, the distance settles at d* = r - 2 v_o / g
    assert d[-1] == pytest.approx(t.stop_at, abs=2e-3)
    assert d.min() >= 0.05 and np.ptp(d[-2000:]) < 1e-3


def test_an_obstacle_faster_than_the_joints_is_infeasible_and_does_hit(slider) -> None:  # noqa: ANN001
    robot, skin = slider
    t = tune(str(robot), str(skin), obstacle_speed=1.5, sensor_range=0.5, rate_hz=50)
    assert not t.feasible and t.slow == ("front",)  # the cart's 1 m/s cannot outrun 1.5 m/s
    assert _approach(robot, skin, t, 1.5, 50).min() < 0.0


def test_tune_refuses_a_range_with_no_room_and_prints_the_rule(slider, tmp_path: Path) -> None:  # noqa: ANN001
    robot, skin = slider
    with pytest.raises(InvalidParameter, match="sensor_range"):
        tune(str(robot), str(skin), obstacle_speed=0.3, sensor_range=0.05)
    res = CliRunner().invoke(app, ["tune", str(robot), "--skin", str(skin)])
    assert res.exit_code == 0, res.output
    assert "seen in time" in res.output and "gamma_o =" in res.output
    assert "skin_params" in res.output
