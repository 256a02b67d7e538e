"""The parameter studies behind the README's claims (springskin.analysis.studies).

    python benchmarks/study.py apf [--kinematic] [--out docs]      # APF tuned on case 1
    python benchmarks/study.py epsilon [--kinematic] [--out docs]  # the linear ramp's width
    python benchmarks/study.py case5 [--kinematic] [--out docs]    # case 5's error over time

Each writes its figure (``apf_tuning.png``, ``epsilon_sweep.png``, ``case5_error.png``) and,
for the first two, its rows as JSON into the output folder, and prints what it found.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from rich.progress import Progress

from springskin.analysis import studies

APF_ETAS = (0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1)
APF_RHO0S = (None, 0.7, 0.5)
EPS = (0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2)


def apf(out: Path, kinematic: bool) -> None:
    with Progress() as bar:
        task = bar.add_task("APF on case 1", total=len(APF_ETAS) * len(APF_RHO0S) + 2)
        rows, nsb = studies.apf_tuning(
            APF_ETAS,
            APF_RHO0S,
            kinematic=kinematic,
            progress=lambda done, total: bar.update(task, completed=done),
        )
    pick = studies.pick_apf(rows, nsb)
    (out / "apf_tuning.json").write_text(
        json.dumps({"apf": rows, "nsb": nsb, "chosen": pick}, indent=1)
    )
    studies.plot_apf_tuning(rows, nsb, pick, out / "apf_tuning.png")
    for r in [*nsb, pick]:
        print(
            f"{r['controller']:10s} {r.get('eta', '')!s:6s} {r.get('rho_0', '')!s:5s} return "
            f"{r['return_time_s']:.3f} s, clearance {r['min_clearance_m']:.3f} m, "
            f"RMS {r['path_rms_error_m']:.4f} m"
        )


def epsilon(out: Path, kinematic: bool) -> None:
    with Progress() as bar:
        task = bar.add_task("nsb-linear on case 1", total=len(EPS))
        rows, crisp = studies.epsilon_sweep(
            EPS,
            kinematic=kinematic,
            progress=lambda done, total: bar.update(task, completed=done),
        )
    (out / "epsilon_sweep.json").write_text(json.dumps({"linear": rows, "crisp": crisp}, indent=1))
    studies.plot_epsilon_sweep(rows, crisp, out / "epsilon_sweep.png")
    print(f"crisp: chattering {crisp['chattering']:.3f}")
    for r in rows:
        print(
            f"eps = {r['eps']:<7g} chattering {r['chattering']:.3f}  "
            f"clearance {r['min_clearance_m']:.3f} m"
        )


def case5(out: Path, kinematic: bool) -> None:
    errors = studies.case5_errors(kinematic=kinematic)
    studies.plot_case5_errors(errors, out / "case5_error.png")
    for label, (t, err) in errors.items():
        at20 = float(err[np.searchsorted(t, 20.0)])
        print(f"{label:45s} error at 20 s {at20 * 100:6.2f} cm, at the end {err[-1] * 100:6.2f} cm")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("study", choices=["apf", "epsilon", "case5"])
    ap.add_argument("--out", type=Path, default=Path("docs"))
    ap.add_argument("--kinematic", action="store_true")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    {"apf": apf, "epsilon": epsilon, "case5": case5}[args.study](args.out, args.kinematic)


if __name__ == "__main__":
    main()
