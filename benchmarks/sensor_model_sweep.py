"""The README's sensor-model table and figure: one sweep per sensor model and margin setting.

Runs ``springskin sweep`` (the same random scenes, seed and controllers) for the ideal sensors
and the time-of-flight models, with and without the latency-aware margin, skipping a setting
whose ``sweep.json`` is already in the output folder; then prints a markdown table (collision
and success rates and clearance percentiles on the feasible scenes) and writes
``sensor_models.png``.

Run: ``python benchmarks/sensor_model_sweep.py --scenes 150 --seed 1 --workers 2 --out DIR``
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

#: (folder, sensor model, latency margin), in table order. The ideal sensors have age 0, so
#: the margin changes nothing for them and is not run.
SETTINGS = (
    ("ideal", "ideal", False),
    ("vl53l1x", "vl53l1x", False),
    ("vl53l1x-margin", "vl53l1x", True),
    ("vl53l5cx-4x4", "vl53l5cx-4x4", False),
    ("vl53l5cx-4x4-margin", "vl53l5cx-4x4", True),
    ("vl53l5cx-8x8", "vl53l5cx-8x8", False),
    ("vl53l5cx-8x8-margin", "vl53l5cx-8x8", True),
)
CONTROLLERS = ("nsb-linear", "nsb-arctan", "qp-damper", "apf")


def run(scenes: int, seed: int, workers: int | None, out: Path) -> dict[str, dict]:
    """Run (or load) every setting's sweep; returns folder -> sweep.json content."""
    from springskin.sweep import run_sweep

    results = {}
    for folder, kind, margin in SETTINGS:
        path = out / folder / "sweep.json"
        if not path.exists():
            run_sweep(
                scenes,
                seed,
                list(CONTROLLERS),
                workers,
                None,
                out / folder,
                sensor_model=kind,
                latency_margin=margin,
            )
        results[folder] = json.loads(path.read_text())
    return results


def table(results: dict[str, dict]) -> str:
    """The markdown table of the feasible scenes."""
    lines = [
        "| sensor model | margin | controller | collisions | success | clearance p5 / p50 [m] |",
        "|---|---|---|---|---|---|",
    ]
    for folder, kind, margin in SETTINGS:
        if folder not in results:
            continue
        for name, per in results[folder]["summary"].items():
            f = per["feasible"]
            c = f["min_clearance_m"]
            lines.append(
                f"| {kind} | {'on' if margin else 'off'} | {name} | "
                f"{100 * f['collision_rate']:.1f} % | {100 * f['success_rate']:.1f} % | "
                f"{c['p5']:.3f} / {c['p50']:.3f} |"
            )
    n = next(iter(results.values()))["summary"][CONTROLLERS[0]]["feasible"]["scenes"]
    lines.append(f"\n({n} feasible scenes of {next(iter(results.values()))['scenes']})")
    return "\n".join(lines)


def figure(results: dict[str, dict], path: Path) -> None:
    """Collision rate per sensor model and controller, without and with the margin."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    kinds = [k for f, k, m in SETTINGS if not m]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=False)
    width = 0.2
    colours = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd"]
    for ax, key, label in (
        (axes[0], "collision_rate", "collision rate [%]"),
        (axes[1], "success_rate", "success rate [%]"),
    ):
        for i, name in enumerate(CONTROLLERS):
            for margin, hatch in ((False, None), (True, "//")):
                vals = []
                for kind in kinds:
                    folder = kind + ("-margin" if margin and kind != "ideal" else "")
                    res = results.get(folder)
                    v = res["summary"][name]["feasible"][key] if res else np.nan
                    vals.append(100 * v)
                x = np.arange(len(kinds)) + (i - 1.5) * width + (width / 2 if margin else 0)
                ax.bar(
                    x,
                    vals,
                    width / 2,
                    color=colours[i],
                    hatch=hatch,
                    edgecolor="white" if hatch else None,
                    label=f"{name}{' + margin' if margin else ''}",
                )
        ax.set_xticks(np.arange(len(kinds)), kinds, fontsize=8)
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].legend(fontsize=6.5, ncol=2)
    n = next(iter(results.values()))["summary"][CONTROLLERS[0]]["feasible"]["scenes"]
    fig.suptitle(f"the same {n} feasible random scenes, per sensor model (hatched: margin on)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    """Run the sweeps, print the table, write the figure."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", type=int, default=150)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--out", type=Path, default=Path("runs/sensor-models"))
    a = p.parse_args()
    results = run(a.scenes, a.seed, a.workers, a.out)
    print(table(results))
    figure(results, a.out / "sensor_models.png")
    print(f"wrote {a.out / 'sensor_models.png'}")


if __name__ == "__main__":
    main()
