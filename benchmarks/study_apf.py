"""Tune Khatib's APF on case 1 by the rule of springskin.analysis.studies and plot it.

    python benchmarks/study_apf.py [--kinematic] [--out docs]

Writes ``apf_tuning.json`` and ``apf_tuning.png`` into the output folder.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rich.progress import Progress

from springskin.analysis.studies import apf_tuning, pick_apf, plot_apf_tuning

ETAS = (0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1)
RHO0S = (None, 0.7, 0.5)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("docs"))
    ap.add_argument("--kinematic", action="store_true")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with Progress() as bar:
        task = bar.add_task("APF on case 1", total=len(ETAS) * len(RHO0S) + 2)
        rows, nsb = apf_tuning(
            ETAS,
            RHO0S,
            kinematic=args.kinematic,
            progress=lambda done, total: bar.update(task, completed=done),
        )
    pick = pick_apf(rows, nsb)
    (args.out / "apf_tuning.json").write_text(
        json.dumps({"apf": rows, "nsb": nsb, "chosen": pick}, indent=1)
    )
    plot_apf_tuning(rows, nsb, pick, args.out / "apf_tuning.png")
    print(
        "NSB:",
        *(
            f"{r['controller']}: return {r['return_time_s']:.3f} s, clearance "
            f"{r['min_clearance_m']:.3f} m, RMS {r['path_rms_error_m']:.4f} m"
            for r in nsb
        ),
        sep="\n  ",
    )
    print(
        f"chosen: eta = {pick['eta']}, rho_0 = {pick['rho_0']}: return "
        f"{pick['return_time_s']:.3f} s, clearance {pick['min_clearance_m']:.3f} m, "
        f"RMS {pick['path_rms_error_m']:.4f} m"
    )


if __name__ == "__main__":
    main()
