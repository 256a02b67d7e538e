"""Timing of the kinematics the control loop calls every tick.

Measures :meth:`MujocoKinematics.sensor_points` for the 17 sensors of ``full17`` and for 1000
sensors spread by ``auto_layout`` over the base and the arm, and ``frame_pose("ee")``. Each case
is warmed up, then timed call by call with ``perf_counter_ns`` at random configurations; the
median and the 99th percentile are reported in microseconds against the targets.

Run ``python benchmarks/bench_kinematics.py``; ``bench_kinematics()`` returns the numbers.
"""

from __future__ import annotations

import platform
import time
from collections.abc import Callable

import mujoco
import numpy as np

from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.model import robot_info
from springskin.robot.skin import auto_layout, preset

#: Median targets [us].
TARGETS_US = {"sensor_points_N17": 20.0, "sensor_points_N1000": 300.0, "frame_pose_ee": None}
#: The links the 1000-sensor layout covers: the base and the whole arm.
LAYOUT_LINKS = (
    "base_link",
    "arm_link_1",
    "arm_link_2",
    "arm_link_3",
    "arm_link_4",
    "arm_link_5",
    "gripper",
)


def _time(fn: Callable[[np.ndarray], object], qs: np.ndarray, warmup: int) -> np.ndarray:
    """Per-call durations [ns] of fn over the configurations qs, after a warm-up."""
    for i in range(warmup):
        fn(qs[i % len(qs)])
    out = np.empty(len(qs), dtype=np.int64)
    clock = time.perf_counter_ns
    for i, q in enumerate(qs):
        t0 = clock()
        fn(q)
        out[i] = clock() - t0
    return out


def _summary(ns: np.ndarray, target: float | None) -> dict[str, float | int | bool | None]:
    median = float(np.median(ns)) / 1e3
    return {
        "median_us": median,
        "p99_us": float(np.percentile(ns, 99)) / 1e3,
        "min_us": float(ns.min()) / 1e3,
        "calls": int(len(ns)),
        "target_us": target,
        "met": None if target is None else median <= target,
    }


def bench_kinematics(calls: int = 5000, warmup: int = 500, seed: int = 0) -> dict:
    """Time the kinematics calls of the control loop.

    Args:
        calls: timed calls per case (the 1000-sensor case uses a fifth of them).
        warmup: untimed calls first.
        seed: seed of the random configurations.

    Returns:
        ``{case: {median_us, p99_us, min_us, calls, target_us, met}}`` for the cases
        ``sensor_points_N17``, ``sensor_points_N1000`` and ``frame_pose_ee``, plus ``env``
        (versions and machine).
    """
    kin = MujocoKinematics("youbot")
    info = robot_info("youbot", kin.model)
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(info.q_min), info.q_min, -3.0)
    hi = np.where(np.isfinite(info.q_max), info.q_max, 3.0)
    qs = rng.uniform(lo, hi, (calls, info.n))
    skin17 = preset("full17", info.link_names)
    skin1000 = auto_layout(kin.model, LAYOUT_LINKS, 1000, seed=seed)
    cases = {
        "sensor_points_N17": (lambda q: kin.sensor_points(q, skin17), qs),
        "sensor_points_N1000": (lambda q: kin.sensor_points(q, skin1000), qs[: max(calls // 5, 1)]),
        "frame_pose_ee": (lambda q: kin.frame_pose(q, "ee"), qs),
    }
    out: dict = {}
    for name, (fn, q_set) in cases.items():
        out[name] = _summary(_time(fn, q_set, warmup), TARGETS_US[name])
    out["env"] = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
    }
    return out


def main() -> None:
    """Print the table."""
    res = bench_kinematics()
    print(f"{'case':<22}{'median':>12}{'p99':>12}{'target':>12}  met")
    for name, r in res.items():
        if name == "env":
            continue
        target = "-" if r["target_us"] is None else f"{r['target_us']:.0f} us"
        met = "-" if r["met"] is None else ("yes" if r["met"] else "NO")
        print(f"{name:<22}{r['median_us']:>9.1f} us{r['p99_us']:>9.1f} us{target:>12}  {met}")
    print(" ".join(f"{k}={v}" for k, v in res["env"].items()))


if __name__ == "__main__":
    main()
