"""The deadlock escape on the scenes where the thesis's law stops: both modes, no collision.

``escape_gain = 0`` is the thesis's law (the case studies run it, tests/sim/test_case_studies.py);
here it is shown to stop, and the escape to get through, or (the U-shaped trap) not.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from springskin.analysis.metrics import run_metrics
from springskin.scenes.traps import pillar_scene, u_trap_scene, wall_gap_scene
from springskin.sim.runner import simulate

GOAL = 0.02  # [m]: reached


@cache
def _run(scene: str, gain: float, mode: str, **kw):
    build = {"pillar": pillar_scene, "gap": wall_gap_scene, "u": u_trap_scene}[scene]
    rec = simulate(build({"escape_gain": gain}, mode=mode, **kw), kinematic=mode == "kinematic")
    return run_metrics(rec), rec.robots[0].rec["q"]


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_the_symmetric_pillar_stops_the_thesis_law_and_not_the_escape(mode):
    stuck, _ = _run("pillar", 0.0, mode)
    assert stuck["collisions"] == 0
    assert stuck["final_error_m"] > 1.0  # it never gets past the pillar
    m, q = _run("pillar", 1.0, mode)
    assert m["collisions"] == 0 and m["min_clearance_m"] > 0.25
    assert m["final_error_m"] < GOAL
    # the stated side: counterclockwise about the pillar, i.e. on its right, and only there
    assert q[:, 1].min() < -0.5 and q[:, 1].max() < 0.05


def test_a_wall_with_a_gap_off_the_axis():
    stuck, _ = _run("gap", 0.0, "kinematic", gap="right")
    assert stuck["final_error_m"] > 1.0
    m, q = _run("gap", 1.0, "kinematic", gap="right")
    assert m["collisions"] == 0 and m["final_error_m"] < GOAL
    at_wall = (q[:, 0] > 1.8) & (q[:, 0] < 2.0)
    assert at_wall.any() and np.all((q[at_wall, 1] > -2.0) & (q[at_wall, 1] < -0.6))  # the gap


def test_a_gap_on_the_other_side_is_not_seen_the_wall_end_is():
    """Sensing reaches 1 m: a gap on the side not taken stays unseen; the escape follows the
    wall to its end instead and still gets to the goal."""
    m, q = _run("gap", 1.0, "kinematic", gap="left")
    assert m["collisions"] == 0 and m["final_error_m"] < GOAL
    assert q[:, 1].max() < 0.05 and q[:, 1].min() < -3.0


def test_the_u_shaped_trap_is_no_collision():
    for gain in (0.0, 1.0):
        m, _ = _run("u", gain, "kinematic")
        assert m["collisions"] == 0


@pytest.mark.xfail(
    strict=True,
    reason="a local method: the escape slides into the U's corner "
    "and stays (final error 2.9 m); it does not leave a concave trap",
)
def test_the_escape_leaves_a_u_shaped_trap():
    m, _ = _run("u", 1.0, "kinematic")
    assert m["final_error_m"] < GOAL
