"""The sweep's results: ``sweep.json`` and the summary table.

``sweep.json`` holds

* ``format``, ``seed``, ``scenes``, ``controllers``, ``mode``;
* ``rules``: the scene-seed, infeasibility, success and rate rules, in words;
* ``scene_list``: one record per scene (:func:`springskin.sweep.scenes.scene_info`: seed,
  kind, noise, obstacles, feasibility and its reasons);
* ``results``: one record per (scene, controller), sorted by seed then controller
  (:func:`springskin.sweep.runner.scene_result`);
* ``summary``: per controller and per group of scenes (``clean``: feasible, exact sensors;
  ``noisy``: feasible, noisy sensors; ``feasible``: both; ``infeasible``) the success rate,
  collision rate, percentiles of the minimum clearance, of the path errors, of the return time
  and of the chattering;
* ``failed``: per controller, the seeds of the feasible scenes it failed (by cause), and the
  seeds of the infeasible scenes; any one reruns alone with ``springskin sweep --replay SEED``;
* ``timing``: wall time, machine load, per-controller step times and run times. Everything
  that changes from run to run is here, so two sweeps with the same seed have equal
  ``sweep.json`` once ``timing`` is removed.

Success: no collision with an obstacle, no self-collision, and a final path error below
:data:`SUCCESS_TOLERANCE_M`. Collision rate: the fraction of scenes (of the group) with at
least one collision event.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.table import Table

__all__ = [
    "FORMAT",
    "GROUPS",
    "PERCENTILES",
    "RULES",
    "SUCCESS_TOLERANCE_M",
    "print_replay",
    "print_summary",
    "summarize",
    "without_timing",
]

#: The ``format`` field of ``sweep.json``.
FORMAT = "springskin-sweep/1"
#: Final path error below which a run that did not collide counts as a success [m].
SUCCESS_TOLERANCE_M = 0.02
#: Percentiles reported for the distributions.
PERCENTILES = (0, 5, 25, 50, 75, 95, 100)
#: The groups of scenes of the summary.
GROUPS = ("clean", "noisy", "feasible", "infeasible")

RULES = {
    "scene_seed": "scene i of a sweep with seed S has the scene seed S * 100000 + i; "
    "numpy.random.default_rng(scene seed) draws the whole scene, so "
    "`springskin sweep --replay SEED` rebuilds it alone",
    "infeasible": "a scene is infeasible if (i) at the end time some obstacle's surface is "
    "closer to the path's last point than r_goal, the largest rest length of the enabled "
    "sensors on the link carrying the controlled point (base springs for a planar task, the "
    "gripper's for an end-effector task), or (ii) with moving obstacles, no escape: the robot "
    "keeps its planned motion until a sensor could see a moving obstacle (within the skin's "
    "range cut to the sensor model's) and for the sensor model's reaction time after, then "
    "keeps that motion, stops or drives its base towards 0.8 m/s in one of 16 directions at "
    "the base's measured acceleration, and none of these 18 motions keeps 0.02 m from every "
    "obstacle (SkinBench's rule, for the sweep's sensor model); decided from the scene's "
    "parameters before it runs; infeasible scenes run but are reported apart, never as "
    "controller failures",
    "success": f"no collision, no self-collision and final path error < {SUCCESS_TOLERANCE_M} m",
    "collision_rate": "fraction of the group's scenes with at least one robot-obstacle "
    "collision event",
    "groups": "clean: feasible with exact sensors; noisy: feasible with noise_std 0.01 m "
    "and 5% dropout; feasible: both; infeasible: by the rule above",
}


def _pct(values: list[float | None]) -> dict[str, float] | None:
    v = np.array([x for x in values if x is not None], float)
    if v.size == 0:
        return None
    return {f"p{p}": float(np.percentile(v, p)) for p in PERCENTILES}


def _rate(flags: list[bool]) -> float | None:
    return float(np.mean(flags)) if flags else None


def _stats(rows: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [r for r in rows if r["error"] is None]
    returned = [r["return_time_s"] for r in ok]
    return {
        "scenes": len(rows),
        "errors": len(rows) - len(ok),
        "success_rate": _rate([r["success"] for r in rows]),
        "collision_rate": _rate([(r["collisions"] or 0) > 0 for r in ok]),
        "self_collision_rate": _rate([(r["self_collisions"] or 0) > 0 for r in ok]),
        "collisions_total": int(sum(r["collisions"] or 0 for r in ok)),
        "min_clearance_m": _pct([r["min_clearance_m"] for r in ok]),
        "path_rms_error_m": _pct([r["path_rms_error_m"] for r in ok]),
        "path_max_error_m": _pct([r["path_max_error_m"] for r in ok]),
        "final_error_m": _pct([r["final_error_m"] for r in ok]),
        "return_time_s": _pct(returned),
        "returned_rate": _rate([t is not None for t in returned]),
        "chattering": _pct([r["chattering"] for r in ok]),
    }


def _group_of(info: dict[str, Any]) -> str:
    if not info["feasible"]:
        return "infeasible"
    return "noisy" if info["noisy"] else "clean"


def summarize(
    meta: dict[str, Any],
    infos: list[dict[str, Any]],
    results: list[dict[str, Any]],
    timing: list[dict[str, Any]],
    run_info: dict[str, Any],
) -> dict[str, Any]:
    """Assemble ``sweep.json`` (see the module docstring).

    Args:
        meta: ``seed``, ``scenes``, ``controllers``, ``mode``.
        infos: one scene record per scene.
        results: one result per (scene, controller), in any order.
        timing: one timing record per (scene, controller), in any order.
        run_info: back end, wall time and machine load.
    """
    key = lambda r: (r["seed"], r["controller"])  # noqa: E731
    infos = sorted(infos, key=lambda i: i["seed"])
    results = sorted(results, key=key)
    timing = sorted(timing, key=key)
    group = {i["seed"]: _group_of(i) for i in infos}
    names = list(meta["controllers"])
    summary: dict[str, dict[str, Any]] = {}
    failed: dict[str, Any] = {}
    for name in names:
        mine = [r for r in results if r["controller"] == name]
        per = {g: [r for r in mine if group[r["seed"]] == g] for g in ("clean", "noisy")}
        per["feasible"] = per["clean"] + per["noisy"]
        per["feasible"].sort(key=key)
        per["infeasible"] = [r for r in mine if group[r["seed"]] == "infeasible"]
        summary[name] = {g: _stats(per[g]) for g in GROUPS}
        bad = [r for r in per["feasible"] if not r["success"]]
        failed[name] = {
            "collision": [r["seed"] for r in bad if r["error"] is None and r["collisions"]],
            "self_collision": [
                r["seed"]
                for r in bad
                if r["error"] is None and not r["collisions"] and r["self_collisions"]
            ],
            "not_reached": [
                r["seed"]
                for r in bad
                if r["error"] is None and not r["collisions"] and not r["self_collisions"]
            ],
            "error": [r["seed"] for r in bad if r["error"] is not None],
        }
    infeasible = [i for i in infos if not i["feasible"]]
    failed["infeasible"] = [i["seed"] for i in infeasible]
    counts = {
        "scenes": len(infos),
        "base": sum(1 for i in infos if i["kind"] == "base"),
        "arm": sum(1 for i in infos if i["kind"] == "arm"),
        "noisy": sum(1 for i in infos if i["noisy"]),
        "clean": sum(1 for i in infos if group[i["seed"]] == "clean"),
        "noisy_feasible": sum(1 for i in infos if group[i["seed"]] == "noisy"),
        "infeasible": len(infeasible),
        "infeasible_goal_taken": sum(
            1 for i in infeasible if any(r.startswith("(i)") for r in i["infeasible_reasons"])
        ),
        "infeasible_no_escape": sum(
            1 for i in infeasible if any(r.startswith("(ii)") for r in i["infeasible_reasons"])
        ),
    }
    per_ctrl_time: dict[str, Any] = {}
    for name in names:
        mine = [t for t in timing if t["controller"] == name and t.get("run_wall_s") is not None]
        per_ctrl_time[name] = {
            "runs": len(mine),
            "control_step_us_median": _median([t["control_step_us_median"] for t in mine]),
            "control_step_us_p99": _median([t["control_step_us_p99"] for t in mine]),
            "run_wall_s_mean": _mean([t["run_wall_s"] for t in mine]),
            "run_wall_s_total": float(sum(t["run_wall_s"] for t in mine)),
        }
    busy = float(sum(t["run_wall_s"] or 0.0 for t in timing))
    return {
        "format": FORMAT,
        **meta,
        "rules": RULES,
        "counts": counts,
        "summary": summary,
        "failed": failed,
        "scene_list": infos,
        "results": results,
        "timing": {
            **run_info,
            "worker_busy_s": busy,
            "per_scene_s_mean": busy / max(len(infos), 1),
            "per_controller": per_ctrl_time,
            "tasks": timing,
        },
    }


def _median(v: list[float | None]) -> float | None:
    x = [a for a in v if a is not None]
    return float(np.median(x)) if x else None


def _mean(v: list[float | None]) -> float | None:
    x = [a for a in v if a is not None]
    return float(np.mean(x)) if x else None


def without_timing(sweep: dict[str, Any]) -> dict[str, Any]:
    """``sweep.json`` without the fields that change from run to run (for comparisons)."""
    return {k: v for k, v in sweep.items() if k != "timing"}


def _f(v: Any, fmt: str = "{:.3g}") -> str:
    if v is None:
        return "-"
    return fmt.format(v)


def _p(stats: dict[str, Any], key: str, p: str) -> str:
    d = stats.get(key)
    return "-" if d is None else _f(d[p])


#: The sweep's summary, split in two tables that fit 80 columns: (header, key, percentile).
_OUTCOME_COLS = (("success", "success_rate", None), ("collision", "collision_rate", None))
_SPREAD_COLS = (
    ("clear.\np5", "min_clearance_m", "p5"),
    ("clear.\np50", "min_clearance_m", "p50"),
    ("RMS err\np50", "path_rms_error_m", "p50"),
    ("final err\np95", "final_error_m", "p95"),
    ("return\np50", "return_time_s", "p50"),
)


def _summary_tables(summary: dict[str, Any]) -> tuple[Table, Table]:
    """The two tables of the summary: outcomes and step time; clearance and errors."""
    from rich import box

    c = summary["counts"]
    t = summary["timing"]
    title = (
        f"sweep seed {summary['seed']}: {c['scenes']} scenes ({c['base']} base, "
        f"{c['arm']} arm; {c['clean']} clean, {c['noisy_feasible']} noisy, "
        f"{c['infeasible']} infeasible) · {summary['mode']}"
    )
    look = {"header_style": "bold", "box": box.SIMPLE_HEAD, "show_edge": False, "pad_edge": False}
    outcome = Table(title=title, **look)
    spread = Table(
        title=escape("percentiles per group: clearance and errors [m], return [s]"),
        **look,
    )
    for table in (outcome, spread):
        table.add_column("controller", no_wrap=True)
        table.add_column("scenes", no_wrap=True)
    outcome.add_column("n", justify="right")
    for head, _, _ in _OUTCOME_COLS:
        outcome.add_column(head, justify="right", no_wrap=True)
    outcome.add_column("chatter p50", justify="right", no_wrap=True)
    outcome.add_column(escape("step [µs]"), justify="right", no_wrap=True)
    for head, _, _ in _SPREAD_COLS:
        spread.add_column(head, justify="right", no_wrap=True)
    for name, groups in summary["summary"].items():
        step = t["per_controller"][name]["control_step_us_median"]
        for g in ("clean", "noisy", "infeasible"):
            s = groups[g]
            if not s["scenes"]:
                continue
            first = name if g == "clean" or not groups["clean"]["scenes"] else ""
            outcome.add_row(
                first,
                g,
                str(s["scenes"]),
                _f(s["success_rate"], "{:.1%}"),
                _f(s["collision_rate"], "{:.1%}"),
                _p(s, "chattering", "p50"),
                _f(step, "{:.0f}") if first else "",
            )
            spread.add_row(first, g, *(_p(s, key, pct) for _, key, pct in _SPREAD_COLS))
        outcome.add_section()
        spread.add_section()
    return outcome, spread


def _infeasible_line(summary: dict[str, Any]) -> str:
    """The infeasible scenes, counted so that the parts add up (a scene can have both)."""
    infos = [i for i in summary.get("scene_list", []) if not i["feasible"]]

    def has(info: dict[str, Any], tag: str) -> bool:
        return any(r.startswith(tag) for r in info["infeasible_reasons"])

    both = sum(1 for i in infos if has(i, "(i)") and has(i, "(ii)"))
    goal = sum(1 for i in infos if has(i, "(i)")) - both
    trapped = sum(1 for i in infos if has(i, "(ii)")) - both
    parts = [f"{goal} goal taken", f"{trapped} no escape"] + ([f"{both} both"] if both else [])
    n = summary["counts"]["infeasible"]
    return f"infeasible: {n} scenes ({', '.join(parts)}): {_seeds(summary['failed']['infeasible'])}"


def print_summary(summary: dict[str, Any], console: Console) -> None:
    """Print the sweep's summary: two tables that fit 80 columns, then the failed seeds."""
    c = summary["counts"]
    t = summary["timing"]
    for table in _summary_tables(summary):
        console.print(table)
    if c["infeasible"]:
        console.print(_infeasible_line(summary), highlight=False)
    for name in summary["controllers"]:
        f = summary["failed"][name]
        parts = [f"{k.replace('_', ' ')} {_seeds(v)}" for k, v in f.items() if v]
        if parts:
            console.print(f"{name} failed: " + "; ".join(parts))
    console.print(
        f"wall time {t['wall_time_s']:.1f} s ({t['per_scene_s_mean']:.2f} s of work per scene, "
        f"{t.get('backend')}); rerun one scene: springskin sweep --replay SEED"
    )


def _seeds(seeds: list[int], most: int = 8) -> str:
    shown = ", ".join(str(s) for s in seeds[:most])
    more = f" … (+{len(seeds) - most})" if len(seeds) > most else ""
    return f"[{shown}{more}]"


def print_replay(replay: dict[str, Any], console: Console) -> None:
    """Print one replayed scene: its record and one row per controller."""
    info = replay["scene"]
    feas = (
        "feasible" if info["feasible"] else "infeasible: " + "; ".join(info["infeasible_reasons"])
    )
    console.print(
        f"scene {info['seed']}: {info['kind']}, {info['obstacles']} obstacle(s) "
        f"({info['moving_obstacles']} moving), {'noisy' if info['noisy'] else 'exact'} "
        f"sensors, {feas}"
    )
    table = Table(
        title=f"scene {info['seed']}, each controller", title_justify="left", header_style="bold"
    )
    for col in ("controller", "success", "collisions", "min clear. [m]", "final err [m]"):
        table.add_column(col, justify="left" if col == "controller" else "right")
    for r in replay["results"]:
        table.add_row(
            r["controller"],
            "yes" if r["success"] else "no",
            _f(r["collisions"], "{}"),
            _f(r["min_clearance_m"]),
            _f(r["final_error_m"]),
        )
    console.print(table)
