"""The SkinBench table of docs/skinbench.md from a skinbench.json.

Run ``python benchmarks/skinbench_table.py [docs/skinbench.json]``; prints Markdown
(``python tools/doc_tables.py`` puts it into the page).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

LABELS = {
    "nsb-linear+escape+closing": "nsb-linear + options",
    "nsb-linear+escape+closing+sidestep": "nsb-linear + options + sidestep",
    "mink (exact geometry)": "mink, exact geometry",
}


def _num(v: float | None, fmt: str) -> str:
    return "—" if v is None else format(v, fmt)


def _jerk(v: float | None) -> str:
    if v is None:
        return "—"
    return f"{v:.2g}" if v < 10 else f"{v:.0f}"


def table(res: dict) -> str:
    lines = [
        "| family | contestant | success | collided: all / feasible (n) "
        "| clearance p0 / p5 / p50 m | to goal s | chatter | jerk | step µs |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    several = len(res.get("sensor_models", ["ideal"])) > 1
    for r in res["summary"]:
        cf = r["collision_rate_feasible"]
        name = LABELS.get(r["contestant"], r["contestant"])
        if several and r.get("sensor_model", "exact") != "exact":
            name += f" · {r['sensor_model']}"  # the sensor model it read
        lines.append(
            f"| {r['family'].replace('-', ' ')} | {name} "
            f"| {r['success_rate']:.2f} "
            f"| {r['collision_rate']:.2f} / {_num(cf, '.2f')} ({r['feasible_runs']}) "
            f"| {r['clearance_p0_m']:.3f} / {r['clearance_p5_m']:.3f} / "
            f"{r['clearance_p50_m']:.3f} "
            f"| {_num(r['time_to_goal_s'], '.1f')} | {r['chattering']:.2g} | {_jerk(r['jerk'])} "
            f"| {r['step_us']:.0f} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/skinbench.json")
    print(table(json.loads(path.read_text())))
