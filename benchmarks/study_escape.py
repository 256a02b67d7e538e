"""The deadlock escape on the scenes where the thesis's law stops, with and without it.

    python benchmarks/study_escape.py [--workers 2] [--out docs]

Scenes of :mod:`springskin.scenes.traps`: the symmetric pillar head-on (dynamic and kinematic
mode), a wall with a gap off the path axis on the side the escape takes and on the other,
and a U-shaped trap (kinematic mode). Writes ``escape_study.json`` and prints the table of the
README.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from springskin.analysis.metrics import run_metrics
from springskin.scenes.traps import pillar_scene, u_trap_scene, wall_gap_scene
from springskin.sim.runner import simulate

SCENES = {
    "pillar": lambda p, mode: pillar_scene(p, mode=mode),
    "wall, gap right": lambda p, mode: wall_gap_scene(p, gap="right", mode=mode),
    "wall, gap left": lambda p, mode: wall_gap_scene(p, gap="left", mode=mode),
    "U trap": lambda p, mode: u_trap_scene(p, mode=mode),
}
JOBS = [
    (scene, mode, gain)
    for scene in SCENES
    for mode in (("dynamic", "kinematic") if scene == "pillar" else ("kinematic",))
    for gain in (0.0, 1.0)
]


def _one(job: tuple[str, str, float]) -> dict:
    scene, mode, gain = job
    m = run_metrics(
        simulate(SCENES[scene]({"escape_gain": gain}, mode), kinematic=mode == "kinematic")
    )
    keys = ("collisions", "min_clearance_m", "final_error_m", "path_max_error_m", "chattering")
    return {"scene": scene, "mode": mode, "escape_gain": gain, **{k: m[k] for k in keys}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=Path("docs"))
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(_one, JOBS))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "escape_study.json").write_text(json.dumps(rows, indent=1))
    print(
        "| scene | mode | escape_gain | collisions | min clearance m | final error m "
        "| max path err m | chatter |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['scene']} | {r['mode']} | {r['escape_gain']:g} | {r['collisions']} "
            f"| {r['min_clearance_m']:.3f} | {r['final_error_m']:.3f} "
            f"| {r['path_max_error_m']:.3f} | {r['chattering']:.3g} |"
        )


if __name__ == "__main__":
    main()
