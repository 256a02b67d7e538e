"""Springs that see motion: a ball rolls at the base, with and without ``closing_gain``.

    python benchmarks/study_closing.py [--workers 2] [--dynamic] [--out docs]

The base holds its place (``nsb-linear``, the ``base8`` skin of case 1, sensing range 1 m); a
ball of radius 0.15 m rolls at it at 0.5 to 1.1 times the flee speed (the base's speed
limit, 0.8 m/s), on its centre line and 0.2 and 0.4 m beside it
(:func:`springskin.scenes.traps.mover_scene`). For each ``closing_gain`` (and with the deadlock
escape off and on: holding its place, the base must step aside to let the ball pass) it reports the
collision rate (runs with any contact) and the clearance (smallest exact distance, 0 on
contact). Writes ``closing_study.json``.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from springskin.analysis.metrics import run_metrics
from springskin.robot.model import DEFAULT_QDOT_MAX
from springskin.scenes.traps import mover_scene
from springskin.sim.runner import simulate

FLEE = DEFAULT_QDOT_MAX["youbot"][0]  # the base's speed limit [m/s]
RATIOS = (0.5, 0.7, 0.9, 1.1)
OFFSETS = (0.0, 0.2, 0.4)
#: (closing_gain, escape_gain): the thesis's law, each option, both.
CONFIGS = ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0))


def _one(job: tuple[float, float, tuple[float, float], bool]) -> dict:
    ratio, offset, (gain, escape), dynamic = job
    params = {"closing_gain": gain, "escape_gain": escape}
    scn = mover_scene(
        ratio * FLEE,
        {k: v for k, v in params.items() if v},
        offset=offset,
        mode="dynamic" if dynamic else "kinematic",
    )
    m = run_metrics(simulate(scn, kinematic=not dynamic))
    return {
        "ratio": ratio,
        "speed": ratio * FLEE,
        "offset": offset,
        "closing_gain": gain,
        "escape_gain": escape,
        "collisions": m["collisions"],
        "clearance_m": max(m["min_clearance_m"], 0.0) if m["collisions"] == 0 else 0.0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("docs"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--dynamic", action="store_true")
    args = ap.parse_args()
    jobs = [(r, o, c, args.dynamic) for r in RATIOS for o in OFFSETS for c in CONFIGS]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(_one, jobs))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "closing_study.json").write_text(
        json.dumps({"flee_speed": FLEE, "dynamic": args.dynamic, "runs": rows}, indent=1)
    )
    print(f"flee speed {FLEE} m/s; {'dynamic' if args.dynamic else 'kinematic'} mode")
    print("ratio  closing  escape  collision rate  clearance min / mean m")

    def line(label: str, sel: list[dict], g: float, e: float) -> None:
        hit = np.mean([x["collisions"] > 0 for x in sel])
        clr = [x["clearance_m"] for x in sel]
        print(f"{label:5}  {g:7.1f}  {e:6.1f}  {hit:14.2f}  {min(clr):.3f} / {np.mean(clr):.3f}")

    for r in (*RATIOS, "all"):
        for g, e in CONFIGS:
            sel = [
                x
                for x in rows
                if (r == "all" or x["ratio"] == r)
                and x["closing_gain"] == g
                and x["escape_gain"] == e
            ]
            line(str(r), sel, g, e)


if __name__ == "__main__":
    main()
