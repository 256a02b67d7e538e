"""The linear ramp's width on case 1, from an epsilon_sweep.json (``study.py epsilon``).

Run ``python benchmarks/epsilon_table.py [docs/epsilon_sweep.json]``; prints Markdown: per
ε, chattering (and its ratio to the crisp supervisor's), clearance and return time.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def table(res: dict) -> str:
    crisp = res["crisp"]
    lines = [
        "| controller | ε [m] | chatter | crisp / this | min clearance [m] | return [s] "
        "| RMS path error [m] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in [*res["linear"], crisp]:
        eps = r.get("eps")
        lines.append(
            f"| {r['controller']} | {'—' if eps is None else f'{eps:g}'} "
            f"| {r['chattering']:.3g} | {crisp['chattering'] / r['chattering']:.0f} "
            f"| {r['min_clearance_m']:.3f} | {r['return_time_s']:.2f} "
            f"| {r['path_rms_error_m']:.3f} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/epsilon_sweep.json")
    print(table(json.loads(path.read_text())))
