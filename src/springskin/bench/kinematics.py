"""Timing of the kinematics the control loop calls every tick.

Measures :meth:`MujocoKinematics.tick` (all sensor points with their Jacobians and the
controlled point "ee", from one FK call) for N = 8 (``base8``), 17 (``full17``), 100 and 1000
sensors (spread by ``auto_layout`` over the base and the arm), with the compiled kernel and
with the numpy reference (``jit=False``). The two take turns every 50 calls over the same random
configurations, so their ratio comes from one run under the same conditions. Every case is
warmed up first; medians and 99th percentiles are in microseconds.

Also times the separate calls ``sensor_points`` (N = 17 and 1000) and ``frame_pose("ee")`` on
the default path (the kernel unless ``SPRINGSKIN_NO_JIT`` is set).

Run ``python benchmarks/bench_kinematics.py``; ``bench_kinematics()`` returns the numbers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from springskin.bench.timing import alternate, environment, kernel_row, summary
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.model import robot_info
from springskin.robot.skin import auto_layout, preset

#: The sensor counts of the tick timings.
TICK_SIZES = (8, 17, 100, 1000)
#: Median targets [us] of the kernel's tick (kinematics' share of a ~30 us control tick).
TICK_TARGETS_US: dict[int, float | None] = {8: 6.0, 17: 6.0, 100: None, 1000: None}
#: Median targets [us] of the separate calls.
TARGETS_US = {"sensor_points_N17": 20.0, "sensor_points_N1000": 300.0, "frame_pose_ee": None}
#: The links the auto_layout skins cover: the base and the whole arm.
LAYOUT_LINKS = (
    "base_link",
    "arm_link_1",
    "arm_link_2",
    "arm_link_3",
    "arm_link_4",
    "arm_link_5",
    "gripper",
)
#: The shipped presets used for the small sizes.
PRESETS = {8: "base8", 17: "full17"}


def _time(fn: Callable[[np.ndarray], object], qs: np.ndarray, warmup: int) -> np.ndarray:
    """Per-call durations [ns] of fn over the configurations qs, after a warm-up."""
    return alternate([fn], qs, warmup)[0]


def _skin(n: int, model: mujoco.MjModel, links: Sequence[str], seed: int):
    if n in PRESETS:
        return preset(PRESETS[n], links)
    return auto_layout(model, LAYOUT_LINKS, n, seed=seed)


def bench_kinematics(calls: int = 5000, warmup: int = 500, seed: int = 0) -> dict:
    """Time the kinematics calls of the control loop.

    Args:
        calls: timed calls per case (the 1000-sensor cases use a fifth of them).
        warmup: untimed calls first.
        seed: seed of the random configurations and of the auto_layout skins.

    Returns:
        ``tick``: ``{N: {"kernel": s, "numpy": s, "speedup": numpy median / kernel median}}``
        with s = ``{median_us, p99_us, min_us, calls, target_us, met}``; the separate calls
        ``sensor_points_N17``, ``sensor_points_N1000`` and ``frame_pose_ee`` (each an s);
        ``jit`` (the default path) and ``env`` (versions and machine).
    """
    kernel = MujocoKinematics("youbot", jit=True)
    numpy_ref = MujocoKinematics("youbot", jit=False)
    default = MujocoKinematics("youbot")
    info = robot_info("youbot", kernel.model)
    frame = info.ee_site
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(info.q_min), info.q_min, -3.0)
    hi = np.where(np.isfinite(info.q_max), info.q_max, 3.0)
    qs = rng.uniform(lo, hi, (calls, info.n))
    small = qs[: max(calls // 5, 1)]
    skins = {n: _skin(n, kernel.model, info.link_names, seed) for n in TICK_SIZES}
    out: dict = {"tick": {}}
    for n, skin in skins.items():
        samples = alternate(
            [
                lambda q, s=skin: kernel.tick(q, s, frame),
                lambda q, s=skin: numpy_ref.tick(q, s, frame),
            ],
            small if n >= 1000 else qs,
            warmup,
        )
        out["tick"][n] = kernel_row(samples, TICK_TARGETS_US[n])
    cases = {
        "sensor_points_N17": (lambda q: default.sensor_points(q, skins[17]), qs),
        "sensor_points_N1000": (lambda q: default.sensor_points(q, skins[1000]), small),
        "frame_pose_ee": (lambda q: default.frame_pose(q, frame), qs),
    }
    for name, (fn, q_set) in cases.items():
        out[name] = summary(_time(fn, q_set, warmup), TARGETS_US[name])
    out["jit"] = default.jit
    out["env"] = environment()
    return out


def main() -> None:
    """Print the tables."""
    res = bench_kinematics()
    print("tick (sensor points + ee frame), median / p99 [us]")
    print(f"{'N':>6}{'kernel':>18}{'numpy':>18}{'speedup':>10}{'target':>10}  met")
    for n, row in res["tick"].items():
        k, r = row["kernel"], row["numpy"]
        target = "-" if k["target_us"] is None else f"{k['target_us']:.0f} us"
        met = "-" if k["met"] is None else ("yes" if k["met"] else "NO")
        print(
            f"{n:>6}{k['median_us']:>9.2f} / {k['p99_us']:>5.1f}{r['median_us']:>9.2f} / "
            f"{r['p99_us']:>5.1f}{row['speedup']:>9.1f}x{target:>10}  {met}"
        )
    print(f"separate calls (jit={res['jit']}), median / p99 [us]")
    for name in TARGETS_US:
        r = res[name]
        target = "-" if r["target_us"] is None else f"{r['target_us']:.0f} us"
        met = "-" if r["met"] is None else ("yes" if r["met"] else "NO")
        print(f"{name:<22}{r['median_us']:>9.2f} / {r['p99_us']:>6.1f}{target:>10}  {met}")
    print(" ".join(f"{k}={v}" for k, v in res["env"].items()))


if __name__ == "__main__":
    main()
