"""Sweep the linear task combination function's ramp half-width on case 1 and plot it.

    python benchmarks/study_epsilon.py [--kinematic] [--out docs]

Writes ``epsilon_sweep.json`` and ``epsilon_sweep.png`` into the output folder.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rich.progress import Progress

from springskin.analysis.studies import epsilon_sweep, plot_epsilon_sweep

EPS = (0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("docs"))
    ap.add_argument("--kinematic", action="store_true")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with Progress() as bar:
        task = bar.add_task("nsb-linear on case 1", total=len(EPS))
        rows, crisp = epsilon_sweep(
            EPS,
            kinematic=args.kinematic,
            progress=lambda done, total: bar.update(task, completed=done),
        )
    (args.out / "epsilon_sweep.json").write_text(
        json.dumps({"linear": rows, "crisp": crisp}, indent=1)
    )
    plot_epsilon_sweep(rows, crisp, args.out / "epsilon_sweep.png")
    print(f"crisp: chattering {crisp['chattering']:.3f}")
    for r in rows:
        print(
            f"eps = {r['eps']:<7g} chattering {r['chattering']:.3f}  "
            f"clearance {r['min_clearance_m']:.3f} m"
        )


if __name__ == "__main__":
    main()
