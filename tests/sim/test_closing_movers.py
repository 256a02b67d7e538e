"""Springs that see motion, with the escape, against a ball rolling at the base (dynamic mode).

benchmarks/study_closing.py measures the whole grid (0.5-1.1 times the flee speed, three
offsets); this is its hardest head-on point that both options together pass.
"""

from __future__ import annotations

from springskin.analysis.metrics import run_metrics
from springskin.scenes.traps import mover_scene
from springskin.sim.runner import simulate

SPEED = 0.9 * 0.8  # 0.9 times the base's speed limit [m/s]


def _metrics(params):
    return run_metrics(simulate(mover_scene(SPEED, params, mode="dynamic")))


def test_a_fast_ball_hits_the_thesis_law_and_not_the_springs_that_see_it():
    assert _metrics({})["collisions"] > 0
    m = _metrics({"closing_gain": 1.0, "escape_gain": 1.0})
    assert m["collisions"] == 0 and m["min_clearance_m"] > 0.15
