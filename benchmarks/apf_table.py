"""APF tuned on case 1, from an apf_tuning.json (``python benchmarks/study.py apf``).

Run ``python benchmarks/apf_table.py [docs/apf_tuning.json]``; prints Markdown: every
setting of the repulsive gain η and influence distance ρ₀ (ρ₀ "r_k": each sensor's rest
length), the NSB controllers on the same scene, the chosen setting marked.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _same(a: dict, b: dict) -> bool:
    return a.get("eta") == b.get("eta") and a.get("rho_0") == b.get("rho_0")


def table(res: dict) -> str:
    chosen = res["chosen"]
    lines = [
        "| controller | η [m⁴/s] | ρ₀ [m] | collisions | min clearance [m] | return [s] "
        "| RMS / max path error [m] | chatter |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in [*res["nsb"], *res["apf"]]:
        apf = r["controller"] == "apf"
        eta = f"{r['eta']:g}" if apf else ""
        rho = ("r_k" if r["rho_0"] is None else f"{r['rho_0']:g}") if apf else ""
        name = r["controller"] + (" **(chosen)**" if apf and _same(r, chosen) else "")
        lines.append(
            f"| {name} | {eta} | {rho} | {r['collisions']} | {r['min_clearance_m']:.3f} "
            f"| {r['return_time_s']:.2f} | {r['path_rms_error_m']:.3f} / "
            f"{r['path_max_error_m']:.3f} | {r['chattering']:.3g} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/apf_tuning.json")
    print(table(json.loads(path.read_text())))
