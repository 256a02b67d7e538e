"""The deadlock escape's table from an escape_study.json (``benchmarks/study_escape.py``).

Run ``python benchmarks/escape_table.py [docs/escape_study.json]``; prints Markdown.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

LABELS = {
    "pillar": "pillar, head-on",
    "wall, gap right": "wall, gap on the right",
    "wall, gap left": "wall, gap on the left",
    "U trap": "U-shaped trap",
}


def table(rows: list[dict]) -> str:
    lines = [
        "| scene | mode | escape_gain | collisions | min clearance m | final error m "
        "| max path err m | chatter |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {LABELS.get(r['scene'], r['scene'])} | {r['mode']} | {r['escape_gain']:g} "
            f"| {r['collisions']} | {r['min_clearance_m']:.3f} | {r['final_error_m']:.3f} "
            f"| {r['path_max_error_m']:.3f} | {r['chattering']:.3g} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/escape_study.json")
    print(table(json.loads(path.read_text())))
