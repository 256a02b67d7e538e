"""SkinBench in dynamic mode: nsb-linear with and without its options, ideal and 8x8 sensors.

Run ``python benchmarks/skinbench_dynamic.py [--scenes 3] [--person-scenes 8] [--skin tof87]
[--families F,G] [--json docs/skinbench_dynamic.json]``: every family (``person-approach``
with more scenes, so that both walking speeds come up), ``nsb-linear`` and
``nsb-linear+escape+closing`` (the deadlock escape and the closing springs) and
``nsb-linear+escape+closing+sidestep`` (and the sidestep), each on
``ideal`` sensors and on the VL53L5CX in 8x8 mode at its real timing with the skin's memory
(on by default for time-of-flight models; the script checks that it is), MuJoCo's forward
dynamics, one worker. The robot wears the shipped real-sensor skin ``tof87`` (full17 and 70
more sensors, laid out for the zones) with each family's springs; ``--skin family`` keeps
the families' own skins (``base8``, ``full17``). ``--contestants C --keep OLD.json`` runs only
C and keeps the other contestants' runs of OLD.json (the same scenes, sensor models and skin:
checked). It writes the JSON and
prints, per family, the collisions on feasible scenes; ``python
benchmarks/skinbench_table.py docs/skinbench_dynamic.json`` renders the table of
docs/skinbench.md (``python tools/doc_tables.py`` puts it there).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from springskin.bench.skinbench import (
    FAMILIES,
    VERSION,
    _summary,
    run_skinbench,
    skinbench_scene,
)
from springskin.sim.runner import Simulation

CONTESTANTS = ["nsb-linear", "nsb-linear+escape+closing", "nsb-linear+escape+closing+sidestep"]
SENSOR_MODELS = ["ideal", "vl53l5cx-8x8"]


def memory_on(skin: str | None) -> bool:
    """Whether a SkinBench run on the 8x8 model builds the controller with its memory."""
    scn = skinbench_scene("clutter", 0, mode="dynamic", sensor_model="vl53l5cx-8x8", skin=skin)
    return Simulation(scn, controller="nsb-linear").runs[0].ctl.memory is not None


def keep_others(res: dict, old: dict) -> dict:
    """``res`` with the runs of ``old`` whose contestant ``res`` did not run (same setup)."""
    for key in ("version", "mode", "sensor_models", "skin", "scenes_per_family", "memory"):
        if res[key] != old[key]:
            raise SystemExit(f"--keep: {key} differs ({old[key]!r}, now {res[key]!r})")
    ran = {r["contestant"] for r in res["runs"]}
    rows = [r for r in old["runs"] if r["contestant"] not in ran] + res["runs"]
    order = list(FAMILIES)
    rows.sort(key=lambda r: order.index(r["family"]))
    return res | {"runs": rows, "summary": _summary(rows), "wall_s": res["wall_s"] + old["wall_s"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenes", type=int, default=3)
    ap.add_argument("--person-scenes", type=int, default=8)
    ap.add_argument("--skin", default="tof87", help="a skin preset or file, or 'family'")
    ap.add_argument("--families", default=None, help="comma-separated (default: all)")
    ap.add_argument("--json", type=Path, default=Path("docs/skinbench_dynamic.json"))
    ap.add_argument("--contestants", default=None, help="comma-separated (default: all three)")
    ap.add_argument("--keep", type=Path, default=None, help="a JSON whose other runs to keep")
    args = ap.parse_args()
    skin = None if args.skin == "family" else args.skin
    chosen = list(FAMILIES) if args.families is None else args.families.split(",")
    contestants = CONTESTANTS if args.contestants is None else args.contestants.split(",")
    memory = memory_on(skin)
    print(f"memory on in the 8x8 runs: {memory}", flush=True)
    t0 = time.perf_counter()

    def progress(done: int, total: int) -> None:
        print(f"  {done}/{total} runs, {time.perf_counter() - t0:.0f} s", flush=True)

    person = "person-approach"
    others = [f for f in chosen if f != person]
    groups = [(others, args.scenes), ([person] if person in chosen else [], args.person_scenes)]
    rows, wall = [], 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for fams, n in groups:
            if not fams:
                continue
            got = run_skinbench(
                Path(tmp),
                scenes=n,
                workers=1,
                contestants=contestants,
                families=fams,
                mode="dynamic",
                sensor_models=SENSOR_MODELS,
                progress=progress,
                skin=skin,
            )
            rows += got["runs"]
            wall += got["wall_s"]
    order = [f for f in FAMILIES if f in chosen]
    rows.sort(key=lambda r: order.index(r["family"]))  # stable: each family's own order kept
    res = {
        "version": VERSION,
        "mode": "dynamic",
        "sensor_models": SENSOR_MODELS,
        "skin": args.skin,
        "backend": {"backend": "local", "workers": 1},
        "scenes_per_family": {f: args.person_scenes if f == person else args.scenes for f in order},
        "runs": rows,
        "summary": _summary(rows),
        "wall_s": wall,
    }
    res["memory"] = memory
    if args.keep is not None:
        res = keep_others(res, json.loads(args.keep.read_text()))
    args.json.write_text(json.dumps(res, indent=1) + "\n")
    for s in res["summary"]:
        hit = sum(
            1
            for r in res["runs"]
            if (r["family"], r["contestant"], r["sensor_model"])
            == (s["family"], s["contestant"], s["sensor_model"])
            and r["feasible"]
            and r["collisions"] > 0
        )
        print(
            f"{s['family']:18s} {s['contestant']:26s} {s['sensor_model']:13s} "
            f"collided on {hit} of {s['feasible_runs']} feasible scenes, "
            f"success {s['success_rate']:.2f}, clearance p0 {s['clearance_p0_m']:.3f} m"
        )
    print(f"wrote {args.json} ({res['wall_s']:.0f} s)")


if __name__ == "__main__":
    main()
