"""Save case 1 and case 4 with ideal sensors (dynamic and kinematic) to compare two checkouts.

    PYTHONPATH=<checkout A>/src python tools/ideal_trajectories.py a.npz
    PYTHONPATH=<checkout B>/src python tools/ideal_trajectories.py b.npz
    python tools/ideal_trajectories.py --compare a.npz b.npz

The comparison is bit for bit (the arrays' bytes): a change to the time-of-flight models must
leave ideal sensors exactly as they were.
"""

from __future__ import annotations

import sys
import time

import numpy as np


def save(path: str) -> None:
    """Run the four trajectories and save their joint positions and commands."""
    from springskin.sim.runner import Simulation
    from springskin.sim.scenario import resolve_scenario

    out = {}
    for case in ("case1", "case4"):
        for kinematic in (False, True):
            t0 = time.perf_counter()
            r = Simulation(resolve_scenario(case), kinematic=kinematic).run().robots[0].rec
            key = f"{case}_{'kin' if kinematic else 'dyn'}"
            out[f"{key}_q"], out[f"{key}_qdot_cmd"] = r["q"], r["qdot_cmd"]
            print(f"{key}: {r['q'].shape[0]} ticks, {time.perf_counter() - t0:.1f} s", flush=True)
    np.savez(path, **out)


def compare(a_path: str, b_path: str) -> int:
    """Print which arrays differ; 0 when all are identical."""
    a, b = np.load(a_path), np.load(b_path)
    bad = sorted(set(a.files) ^ set(b.files))
    for k in sorted(set(a.files) & set(b.files)):
        same = a[k].shape == b[k].shape and a[k].tobytes() == b[k].tobytes()
        print(f"{k}: {'identical' if same else 'DIFFERENT'}")
        bad += [] if same else [k]
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--compare":
        sys.exit(compare(sys.argv[2], sys.argv[3]))
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    save(sys.argv[1])
