"""Case 5's end-effector error against time, with and without the joint weights.

    python benchmarks/study_case5.py [--kinematic] [--out docs]

Writes ``case5_error.png`` into the output folder and prints each variant's final error.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from springskin.analysis.studies import case5_errors, plot_case5_errors


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("docs"))
    ap.add_argument("--kinematic", action="store_true")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    errors = case5_errors(kinematic=args.kinematic)
    plot_case5_errors(errors, args.out / "case5_error.png")
    for label, (t, err) in errors.items():
        at20 = float(err[np.searchsorted(t, 20.0)])
        print(f"{label:45s} error at 20 s {at20 * 100:6.2f} cm, at the end {err[-1] * 100:6.2f} cm")


if __name__ == "__main__":
    main()
