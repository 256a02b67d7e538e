"""Benchmarks behind ``springskin bench``: controller, sensing, kinematics, full tick, peers.

Speed is measured here, never in unit tests. Every timing is a median and a p99 over thousands
of calls after a warm-up; the machine and library versions are recorded with the numbers.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from springskin.bench.timing import environment

__all__ = ["run_bench", "environment"]


def run_bench(out: Path, *, peers: bool = False, quick: bool = False, progress=None) -> dict:
    """Run every benchmark, write ``bench.json`` and ``bench.png`` into ``out``.

    Args:
        out: output folder.
        peers: also time the QP peer and mink (extra ``peers``).
        quick: fewer ticks (a smoke run, not for reporting).
        progress: called with a short label before each part.
    """
    from springskin.bench.controller import bench_controller
    from springskin.bench.full import (
        bench_controller_object,
        bench_full_tick,
        bench_realtime,
        bench_tof_tick,
    )
    from springskin.bench.kinematics import bench_kinematics
    from springskin.bench.sensing import bench_sensing

    say = progress or (lambda _label: None)
    ticks = 300 if quick else 5000
    res: dict[str, Any] = {"environment": environment()}
    say("controller step")
    res["controller"] = bench_controller(ticks=ticks)
    say("kinematics")
    res["kinematics"] = bench_kinematics(calls=ticks)
    say("sensing")
    res["sensing"] = bench_sensing(calls=ticks)
    say("full tick")
    res["full_tick"] = bench_full_tick(ticks=max(ticks // 2, 100), warmup=50 if quick else 300)
    say("time-of-flight tick")
    res["tof_tick"] = bench_tof_tick(ticks=max(ticks // 2, 100), warmup=50 if quick else 300)
    say("SkinController step against the earlier tick")
    res["skin_controller"] = bench_controller_object(ticks=ticks, warmup=50 if quick else 500)
    say("realtime factor")
    res["realtime_factor"] = bench_realtime(
        duration=1.0 if quick else 8.0, repeats=1 if quick else 3
    )
    if peers:
        say("peers")
        try:
            from springskin.bench.peers import bench_peers
        except ImportError as err:
            res["peers"] = {"error": f"springskin.peers unavailable: {err}"}
        else:
            res["peers"] = bench_peers(peers=True)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.json").write_text(json.dumps(res, indent=2, default=str))
    _plot(res, out / "bench.png")
    return res


def _plot(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
    for i, (name, rows) in enumerate(res["controller"]["results"].items()):
        Ns = sorted(int(n) for n in rows)
        ax.plot(
            Ns,
            [rows[n]["median_us"] for n in Ns],
            "o--",
            color=colours[i % 4],
            label=f"{name}: controller step",
        )
    for i, (name, rows) in enumerate(res["full_tick"].items()):
        Ns = sorted(int(n) for n in rows)
        ax.plot(
            Ns,
            [rows[n]["median_us"] for n in Ns],
            "s-",
            color=colours[i % 4],
            label=f"{name}: full tick",
        )
    ax.axhline(1000, color="gray", ls=":", lw=1, label="1 kHz budget")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("sensors N")
    ax.set_ylabel("median time per tick [µs]")
    ax.set_title("springskin on the youBot (n = 8): cost against the number of sensors")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
