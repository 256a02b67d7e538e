"""Compare `springskin bench` runs of two source trees, row by row, as ratios of medians.

Run the bench alternately on each tree (the same machine, the same load), e.g. three rounds::

    for i in 1 2 3; do
      PYTHONPATH=OLD/src springskin bench --out runs/cmp/old$i
      PYTHONPATH=NEW/src springskin bench --out runs/cmp/new$i
    done
    python benchmarks/compare_bench.py runs/cmp/old{1,2,3} -- runs/cmp/new{1,2,3}

Each row's value is the median over its runs of the row's median per call; the ratio is
new / old (below 1: faster). Rows that exist in only one of the trees are left out.

``--best`` takes the lowest of the runs' medians instead. On a shared machine a process's
timings can land in a slow mode for its whole life (the same tree's compiled NSB step at 5 or
at 8 µs, depending on the process), so with few runs the median over runs still follows the
modes the runs happened to land in; the best run is the fast mode of each tree, compared like
for like.
"""

from __future__ import annotations

import json
import math
import statistics
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any


def rows(tree: Any, path: tuple[str, ...] = ()) -> Iterator[tuple[str, float]]:
    """Every ``median_us`` of a bench.json, named by its path."""
    if isinstance(tree, dict):
        if isinstance(tree.get("median_us"), int | float):
            yield "/".join(path), float(tree["median_us"])
        for key, value in tree.items():
            if isinstance(value, dict):
                yield from rows(value, (*path, str(key)))


def medians(folders: list[str], best: bool = False) -> dict[str, float]:
    """Each row's median (or, with ``best``, lowest) over the runs of its median per call."""
    runs = [dict(rows(json.loads((Path(f) / "bench.json").read_text()))) for f in folders]
    common = set.intersection(*(set(r) for r in runs))
    pick = min if best else statistics.median
    return {k: pick(r[k] for r in runs) for k in common}


def main(argv: list[str]) -> None:
    best = "--best" in argv
    argv = [a for a in argv if a != "--best"]
    if "--" not in argv:
        raise SystemExit("usage: compare_bench.py [--best] OLD_RUN... -- NEW_RUN...")
    cut = argv.index("--")
    old, new = medians(argv[:cut], best), medians(argv[cut + 1 :], best)
    ratios = sorted((new[k] / old[k], k) for k in old.keys() & new.keys())
    if not ratios:
        raise SystemExit("no row in common")
    for ratio, key in ratios:
        print(f"{ratio:6.2f}  {old[key]:9.2f} -> {new[key]:9.2f} µs  {key}")
    values = [r for r, _ in ratios]
    geo = math.exp(sum(map(math.log, values)) / len(values))
    mid = statistics.median(values)
    print(f"{len(values)} rows: median ratio {mid:.3f}, geometric mean {geo:.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
