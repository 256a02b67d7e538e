"""The verdict: a run that went badly says so, from its metrics alone."""

from __future__ import annotations

from springskin.analysis.verdict import verdict

GOOD = {
    "collisions": 0,
    "self_collisions": 0,
    "joint_limit_violations": 0,
    "final_error_m": 0.004,
    "goal_tolerance_m": 0.02,
}


def test_a_clean_run_passes_and_says_why() -> None:
    v = verdict(GOOD)
    assert v.ok
    assert v.line() == (
        "OK: no collisions, no self-collisions, no joint-limit violations, "
        "goal reached (final error 0.4 cm)"
    )


def test_each_failure_is_named_with_its_number() -> None:
    bad = GOOD | {"collisions": 30, "joint_limit_violations": 29907, "final_error_m": 0.075}
    v = verdict(bad)
    assert not v.ok
    assert [c.key for c in v.failed] == ["collisions", "joint_limit_violations", "final_error_m"]
    line = v.line()
    assert line.startswith("FAILED: 30 collisions, no self-collisions, 29907 joint-limit")
    assert "goal missed by 7.5 cm (tolerance 2.0 cm)" in line


def test_one_self_collision_fails_alone() -> None:
    v = verdict(GOOD | {"self_collisions": 1})
    assert [c.text for c in v.failed] == ["1 self-collision"]


def test_the_goal_tolerance_comes_from_the_metrics_or_the_caller() -> None:
    m = GOOD | {"final_error_m": 0.03}
    assert not verdict(m).ok
    assert verdict(m | {"goal_tolerance_m": 0.05}).ok
    assert verdict(m, goal_tolerance_m=0.05).ok


def test_missing_metrics_are_not_judged() -> None:
    v = verdict({"collisions": 0})
    assert v.ok
    assert "not recorded" in v.line()
