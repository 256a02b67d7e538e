"""The shipped Panda scenarios: avoidance is necessary, and with it nothing collides (dynamics)."""

from __future__ import annotations

import pytest

from springskin.analysis.metrics import run_metrics
from springskin.sim.runner import simulate
from springskin.sim.scenario import Scenario, resolve_scenario

NAMES = ["panda-reach", "panda-mobile-clutter"]


def _blind(scn: Scenario) -> Scenario:
    """The same scene with every sensor disabled: the path task alone."""
    r = scn.robot[0]
    r = r.model_copy(update={"skin_params": dict(r.skin_params) | {"enabled": False}})
    return scn.model_copy(update={"robot": [r]})


@pytest.fixture(scope="module", params=NAMES)
def runs(request: pytest.FixtureRequest) -> tuple[str, dict, dict]:
    scn = resolve_scenario(request.param)
    assert scn.mode == "dynamic"
    return request.param, run_metrics(simulate(scn)), run_metrics(simulate(_blind(scn)))


def test_with_avoidance_nothing_collides(runs: tuple[str, dict, dict]) -> None:
    name, m, _ = runs
    assert m["collisions"] == 0 and m["self_collisions"] == 0, name
    assert m["min_clearance_m"] > 0.05, name
    assert m["joint_limit_violations"] == 0, name
    assert m["final_error_m"] < 0.01, name  # back on the path's end after avoiding


def test_without_avoidance_the_robot_collides(runs: tuple[str, dict, dict]) -> None:
    name, _, blind = runs
    assert blind["collisions"] > 0, name
