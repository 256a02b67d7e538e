"""The closing springs' table from a closing_study.json (``benchmarks/study_closing.py``).

Run ``python benchmarks/closing_table.py [docs/closing_study.json]``; prints Markdown: per
setting of ``closing_gain`` and ``escape_gain``, the collision rate over every run, the
smallest and mean clearance, and the collision rate of the fastest ball alone.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _rate(runs: list[dict]) -> float:
    return sum(r["collisions"] > 0 for r in runs) / len(runs)


def table(res: dict) -> str:
    runs = res["runs"]
    fastest = max(r["ratio"] for r in runs)
    settings = list(dict.fromkeys((r["closing_gain"], r["escape_gain"]) for r in runs))
    rates = []
    for g, e in settings:
        sel = [r for r in runs if (r["closing_gain"], r["escape_gain"]) == (g, e)]
        rates.append((g, e, sel, _rate(sel)))
    best = min(rate for *_, rate in rates)
    lines = [
        "| closing_gain | escape_gain | collision rate | clearance min / mean m "
        f"| at {fastest:g} × flee speed |",
        "|---|---|---|---|---|",
    ]
    for g, e, sel, rate in rates:
        clr = [r["clearance_m"] for r in sel]
        top = [r for r in sel if r["ratio"] == fastest]
        cell = f"{rate:.2f}"
        low = f"{min(clr):.3f}"
        if rate == best and min(clr) > 0:
            cell, low = f"**{cell}**", f"**{low}**"
        lines.append(
            f"| {f'{g:g} s' if g else '0'} | {e:g} | {cell} | {low} / {sum(clr) / len(clr):.3f} "
            f"| {_rate(top):.2f} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/closing_study.json")
    print(table(json.loads(path.read_text())))
