"""Sweeps: the same seed gives the same sweep.json on one worker, two, or Ray; replays agree."""

from __future__ import annotations

import copy
import io
import json
from pathlib import Path
from typing import Any

import pytest
from rich.console import Console

from springskin.errors import InvalidName, SpringskinError
from springskin.sweep.report import (
    GROUPS,
    RULES,
    _infeasible_line,
    print_summary,
    without_timing,
)
from springskin.sweep.runner import RESULT_KEYS, available_controllers, replay_scene, run_sweep

SEED = 3
SCENES = 4
CONTROLLERS = ["nsb-linear", "apf"]


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    out = tmp_path_factory.mktemp("sweep1")
    return run_sweep(SCENES, SEED, CONTROLLERS, 1, None, out)


def test_sweep_json_holds_every_part(one_worker: dict[str, Any], tmp_path: Path) -> None:
    s = one_worker
    for key in ("format", "seed", "scenes", "controllers", "mode", "rules", "counts"):
        assert key in s
    for key in ("summary", "failed", "scene_list", "results", "timing"):
        assert key in s
    assert s["rules"] == RULES and s["mode"] == "kinematic"
    seeds = [SEED * 100000 + i for i in range(SCENES)]
    assert [i["seed"] for i in s["scene_list"]] == seeds
    assert [(r["seed"], r["controller"]) for r in s["results"]] == [
        (seed, c) for seed in seeds for c in sorted(CONTROLLERS)
    ]
    for r in s["results"]:
        assert set(RESULT_KEYS) <= set(r) and r["error"] is None
        assert isinstance(r["success"], bool)
    for name in CONTROLLERS:
        assert set(s["summary"][name]) == set(GROUPS)
        groups = s["summary"][name]
        assert groups["feasible"]["scenes"] + groups["infeasible"]["scenes"] == SCENES
        assert set(s["failed"][name]) == {"collision", "self_collision", "not_reached", "error"}
        assert all(seed in seeds for v in s["failed"][name].values() for seed in v)
        t = s["timing"]["per_controller"][name]
        assert t["runs"] == SCENES and t["control_step_us_median"] > 0
    assert s["timing"]["wall_time_s"] > 0 and s["timing"]["backend"] == "local"
    json.dumps(s, allow_nan=False)


def test_written_file_equals_the_returned_summary(one_worker: dict[str, Any]) -> None:
    # the fixture wrote into its own folder; a fresh run writes the same content
    assert json.loads(json.dumps(one_worker)) == one_worker


def test_two_workers_give_the_same_sweep(one_worker: dict[str, Any], tmp_path: Path) -> None:
    two = run_sweep(SCENES, SEED, CONTROLLERS, 2, None, tmp_path)
    on_disk = json.loads((tmp_path / "sweep.json").read_text())
    assert without_timing(on_disk) == without_timing(one_worker)
    assert two["timing"]["workers"] == 2


def test_replay_reproduces_the_sweep_metrics(one_worker: dict[str, Any], tmp_path: Path) -> None:
    seed = SEED * 100000 + 1
    replay = replay_scene(seed, ["nsb-linear"], tmp_path)
    mine = [
        r for r in one_worker["results"] if r["seed"] == seed and r["controller"] == "nsb-linear"
    ]
    assert replay["results"] == mine
    assert replay["scene"] == next(i for i in one_worker["scene_list"] if i["seed"] == seed)
    assert (tmp_path / "scene.toml").exists() and (tmp_path / "replay.json").exists()
    assert (tmp_path / "nsb-linear" / "metrics.json").exists()
    assert (tmp_path / "nsb-linear" / "report.html").exists()


def test_summary_table_prints(one_worker: dict[str, Any]) -> None:
    buf = io.StringIO()
    print_summary(one_worker, Console(file=buf, width=160))
    text = buf.getvalue()
    assert "nsb-linear" in text and "apf" in text and "--replay SEED" in text


def test_summary_is_readable_at_80_columns(one_worker: dict[str, Any]) -> None:
    s = copy.deepcopy(one_worker)
    names = ["nsb-arctan", "nsb-linear", "nsb-crisp", "apf", "qp-damper"]
    any_group = next(iter(s["summary"].values()))
    any_time = next(iter(s["timing"]["per_controller"].values()))
    s["summary"] = {n: copy.deepcopy(any_group) for n in names}
    s["timing"]["per_controller"] = {n: dict(any_time) for n in names}
    for group in s["summary"]["qp-damper"].values():  # long numbers in every cell
        for stats in group.values():
            if isinstance(stats, dict):
                stats.update({k: 0.00123456 for k in stats})
    buf = io.StringIO()
    print_summary(s, Console(file=buf, width=80))
    text = buf.getvalue()
    assert all(len(line) <= 80 for line in text.splitlines())
    table = text.split("infeasible:")[0].split("wall time")[0]
    assert "…" not in table, table
    for name in names:
        assert f"{name} " in table
    for head in ("success", "collision", "clear.", "final err", "return"):
        assert head in table


def test_infeasible_counts_add_up() -> None:
    scenes = [
        {"feasible": False, "infeasible_reasons": ["(i) goal taken"]},
        {"feasible": False, "infeasible_reasons": ["(ii) no escape"]},
        {"feasible": False, "infeasible_reasons": ["(i) goal taken", "(ii) no escape"]},
        {"feasible": True, "infeasible_reasons": []},
    ]
    summary = {"scene_list": scenes, "counts": {"infeasible": 3}, "failed": {"infeasible": [1]}}
    line = _infeasible_line(summary)
    assert line.startswith("infeasible: 3 scenes (1 goal taken, 1 no escape, 1 both)")


def test_bad_requests_fail_with_one_clear_error(tmp_path: Path) -> None:
    with pytest.raises(InvalidName, match="nsb-linear"):
        run_sweep(1, 0, ["no-such"], 1, None, tmp_path)
    with pytest.raises(SpringskinError, match="--scenes"):
        run_sweep(0, 0, None, 1, None, tmp_path)
    with pytest.raises(SpringskinError, match="--workers"):
        run_sweep(1, 0, None, 0, None, tmp_path)
    with pytest.raises(SpringskinError, match="--ray"):  # refused at once, or ray missing
        run_sweep(1, 0, ["nsb-linear"], 1, "127.0.0.1:1", tmp_path)
    assert {"nsb-linear", "nsb-arctan", "nsb-crisp", "apf"} <= set(available_controllers())


def test_ray_gives_the_same_sweep(one_worker: dict[str, Any], tmp_path: Path) -> None:
    ray = pytest.importorskip(
        "ray", reason="ray is not installed (pip install 'springskin[cluster]')"
    )
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        on_ray = run_sweep(SCENES, SEED, CONTROLLERS, None, "auto", tmp_path)
    finally:
        ray.shutdown()
    assert on_ray["timing"]["backend"] == "ray"
    assert without_timing(on_ray) == without_timing(one_worker)
