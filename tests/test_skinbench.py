"""SkinBench's scenes are seeded and versioned; its command checks its options."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from springskin.bench.skinbench import CONTESTANTS, FAMILIES, _run, _summary, skinbench_scene
from springskin.cli import app


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_a_scene_is_the_same_for_the_same_family_and_index(family):
    a, b, c = skinbench_scene(family, 0), skinbench_scene(family, 0), skinbench_scene(family, 1)
    assert a.model_dump() == b.model_dump()
    assert [o.model_dump() for o in a.obstacle] != [o.model_dump() for o in c.obstacle]
    assert a.name == f"{family}-0"


def test_contestants_get_their_own_parameters():
    scn = skinbench_scene("clutter", 0, CONTESTANTS["nsb-linear+escape+closing"][1])
    assert scn.robot[0].params["escape_gain"] == 1.0
    assert "escape_gain" not in skinbench_scene("clutter", 0).robot[0].params


def test_the_summary_rates_and_percentiles():
    rows = [
        {
            "family": "pinch",
            "contestant": "nsb-linear",
            "success": s,
            "collisions": k,
            "clearance_m": c,
            "time_to_goal_s": 5.0,
            "chattering": 0.1,
            "jerk": 1.0,
            "step_us": 5.0,
        }
        for s, k, c in ((True, 0, 0.3), (False, 2, 0.0), (True, 0, 0.2), (True, 0, 0.4))
    ]
    (s,) = _summary(rows)
    assert s["success_rate"] == 0.75 and s["collision_rate"] == 0.25
    assert s["clearance_p0_m"] == 0.0 and s["clearance_p50_m"] == pytest.approx(0.25)


@pytest.mark.parametrize("args", [["--scenes", "0"], ["--workers", "0"]])
def test_bad_options_are_one_line_errors(args, tmp_path):
    res = CliRunner().invoke(app, ["bench", "--skinbench", "--out", str(tmp_path), *args])
    assert res.exit_code == 2
    assert "expected" in res.output


def test_a_mover_scene_sensing_with_the_options_against_mink_with_the_geometry():
    """mink's damper only restricts the robot's own motion: a ball rolling at it still hits."""
    pytest.importorskip("mink")
    ours = _run(("head-on-mover", 0, "nsb-linear+escape+closing"))
    assert ours["success"] and ours["collisions"] == 0 and ours["clearance_m"] > 0.2
    oracle = _run(("head-on-mover", 0, "mink (exact geometry)"))
    assert oracle["collisions"] > 0 and not oracle["success"]
