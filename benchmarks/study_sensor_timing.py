"""Time-of-flight timing as the controller sees it: rates, phase wraps, a shared bus, the bias.

    python benchmarks/study_sensor_timing.py [--seconds 30] [--seed 4]

Sensors of a model face a wall 0.5 m ahead and are read every 1 ms for ``--seconds``; every
figure below is measured from what the controller receives (a new reading: its sample time,
``t - age``, changed), not from the schedule's own arithmetic:

- the rates of 8 unsynchronised VL53L5CX (8x8) and how often the phase between two sensors
  wraps (the offset from one's frame to the other's previous one jumps by a period);
- the rates of 4 and 5 sensors sharing one bus, with 19 ms reads (every output on) and 3.3 ms
  reads (unused outputs off);
- the mean reading of a VL53L1X at the wall against the true distance, for a white, a grey and
  a dark target, and the share of failed zones at ``dropout`` 0.1.
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

from springskin.sensing.system import ToFSensors, zone_rays
from springskin.sensing.tof import tof_spec

WALL = '<mujoco><worldbody><geom type="box" size=".01 2 2" pos=".51 0 0"/></worldbody></mujoco>'
DT = 0.001


def _world():
    m = mujoco.MjModel.from_xml_string(WALL)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d


def arrivals(spec, n: int, seconds: float, seed: int) -> list[np.ndarray]:
    """Per sensor, the sample times of the readings the controller received, in order [s]."""
    m, d = _world()
    s = ToFSensors(m, np.arange(m.ngeom), [], spec, n, reach=2.0, seed=seed)
    pos = np.column_stack([np.zeros(n), np.linspace(-0.5, 0.5, n), np.zeros(n)])
    normal = np.tile([1.0, 0.0, 0.0], (n, 1))
    sampled: list[list[float]] = [[] for _ in range(n)]
    last = np.full(n, np.nan)
    for k in range(int(round(seconds / DT))):
        t = k * DT
        when = t - s.read(d, pos, normal, t).age
        new = np.isfinite(when) & ~(np.abs(when - last) < 1e-6)
        for i in np.flatnonzero(new):
            sampled[i].append(when[i])
        last = np.where(np.isfinite(when), when, last)
    return [np.array(x) for x in sampled]


def rate(times: np.ndarray) -> float:
    """Mean rate of events at ``times`` [Hz]."""
    return (times.size - 1) / (times[-1] - times[0])


def wraps(a: np.ndarray, b: np.ndarray, period: float) -> int:
    """How many times the offset from each of b's frames to a's latest one wrapped."""
    idx = np.searchsorted(a, b, side="right") - 1
    off = (b[idx >= 0] - a[idx[idx >= 0]]) / period
    return int(np.sum(np.abs(np.diff(off)) > 0.5))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=4)
    a = ap.parse_args()
    spec = tof_spec("vl53l5cx-8x8", rays_per_zone=1)
    x = arrivals(spec, 8, a.seconds, a.seed)
    r = np.array([rate(t) for t in x])
    w = [wraps(x[0], x[i], spec.period_s) for i in range(1, 8)]
    print(
        f"8 unsynchronised vl53l5cx-8x8 over {a.seconds:g} s: rates {r.min():.3f}-{r.max():.3f} Hz"
    )
    print(
        f"  phase wraps against sensor 0: {w} (one every {a.seconds / max(np.mean(w), 1e-9):.1f} s)"
    )
    for n, read in ((4, 0.019), (5, 0.019), (5, 0.0033)):
        bus = tof_spec("vl53l5cx-8x8", rays_per_zone=1, bus_size=n, read_s=read)
        r = np.array([rate(t) for t in arrivals(bus, n, a.seconds, a.seed)])
        print(
            f"{n} vl53l5cx-8x8 on one bus, {read * 1e3:g} ms reads: {r.min():.2f}-{r.max():.2f} Hz"
            f" (mean {r.mean():.2f})"
        )
    m, d = _world()
    for rho in (0.88, 0.5, 0.05):
        l1x = tof_spec("vl53l1x", target_reflectance=rho, dropout=0.1)
        s = ToFSensors(m, np.arange(m.ngeom), [], l1x, 1, reach=2.0, seed=a.seed)
        z = []
        for k in range(int(40 / 0.005)):
            s.read(d, np.zeros((1, 3)), np.array([[1.0, 0.0, 0.0]]), k * 0.005)
            z.append(s.zone_distances()[0, 0])
        z = np.array(z[10:])
        true = 0.5 / zone_rays(l1x)[0][:, 2].max()
        got, model = np.nanmean(z) - true, l1x.bias + l1x.bias_slope * true
        print(
            f"vl53l1x at {true:.4f} m, reflectance {rho:g}: mean reading {np.nanmean(z):.4f} m "
            f"(bias {1e3 * got:+.1f} mm, model {1e3 * model:+.1f} mm), "
            f"failed zones {np.isnan(z).mean():.3f} at dropout 0.1"
        )


if __name__ == "__main__":
    main()
