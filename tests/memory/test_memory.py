"""The skin's memory: placing under latency, clearing by rays, retention, capacity and merging.

Every test runs on both backends (the numpy reference and the compiled kernel) through the
``jit`` parameter; ``test_kernel_and_reference_agree`` compares them on random sequences.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control.memory import MemoryParams, SkinMemory, ZoneFrames, sensor_basis
from springskin.errors import InvalidParameter
from springskin.sensing.system import sensor_frame, zone_geometry, zone_rays
from springskin.sensing.tof import tof_spec

JITS = pytest.mark.parametrize("jit", [False, True], ids=["numpy", "kernel"])


def one_zone_memory(jit: bool, half_deg: float = 5.0, reach: float = 2.0, **kw) -> SkinMemory:
    """One sensor, one zone along its normal (clearing cone = spread = ``half_deg``)."""
    axes = np.array([[[0.0, 0.0, 1.0]]])
    ang = np.full((1, 1), math.radians(half_deg))
    return SkinMemory(axes, ang, ang, np.array([reach]), MemoryParams(**kw), jit=jit)


def frame(counter: int, ts: float, d: float) -> ZoneFrames:
    return ZoneFrames(np.array([counter], np.int64), np.array([ts]), np.array([[d]]))


def live(mem: SkinMemory) -> np.ndarray:
    return mem.pos[mem.alive]


def test_the_basis_is_the_simulated_sensors_frame():
    rng = np.random.default_rng(1)
    for n in [*rng.normal(size=(50, 3)), np.array([0, 0, 1.0]), np.array([0.01, 0, -1.0])]:
        np.testing.assert_allclose(sensor_basis(n), sensor_frame(n), atol=1e-15)


@JITS
@settings(max_examples=30, deadline=None)
@given(
    latency_ticks=st.integers(0, 80),
    speed=st.floats(0.0, 1.5),
    yaw_rate=st.floats(-2.0, 2.0),
    target=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(0.2, 1.0)),
)
def test_a_standing_obstacle_is_placed_exactly_whatever_the_latency(
    jit, latency_ticks, speed, yaw_rate, target
):
    """The sensor drives and turns; its frame sampled at ts arrives ``latency`` later: the
    point lands on the obstacle, not where the sensor's current pose would put it."""
    mem = one_zone_memory(jit)
    dt = 0.001
    P = np.array(target)

    def pose(t: float) -> tuple[np.ndarray, np.ndarray]:
        s = np.array([speed * t, 0.1 * math.sin(3 * t), 0.0])
        yaw = yaw_rate * t
        n = np.array([math.cos(yaw), math.sin(yaw), 0.3])
        return s, n

    k_sample = 20
    ts = k_sample * dt
    s0, _ = pose(ts)
    # at the sample time the sensor looks straight at P (its normal along P - s)
    look = (P - s0) / np.linalg.norm(P - s0)
    d = float(np.linalg.norm(P - s0))
    for k in range(k_sample + latency_ticks + 1):
        t = k * dt
        s, n = pose(t)
        if k == k_sample:
            n = look  # the pose the frame was sampled with
        fr = frame(0, ts, d) if k == k_sample + latency_ticks else None
        mem.update(t, s[None], n[None], fr)
    pts = live(mem)
    assert pts.shape == (1, 3)
    np.testing.assert_allclose(pts[0], P, atol=1e-12)


@JITS
def test_a_sample_time_between_updates_is_interpolated(jit):
    """Poses at 0 and 10 ms, sample time 4 ms: the sensor's position at 4 ms (linear motion)."""
    mem = one_zone_memory(jit)
    n = np.array([[1.0, 0.0, 0.0]])
    mem.update(0.0, np.array([[0.0, 0.0, 0.0]]), n, None)
    mem.update(0.010, np.array([[0.0, 1.0, 0.0]]), n, None)
    mem.update(0.020, np.array([[0.0, 2.0, 0.0]]), n, frame(3, 0.004, 0.5))
    np.testing.assert_allclose(live(mem), [[0.5, 0.4, 0.0]], atol=1e-12)


@JITS
def test_a_frame_older_than_the_pose_history_is_dropped(jit):
    mem = one_zone_memory(jit, history=4)
    n = np.array([[1.0, 0.0, 0.0]])
    for k in range(10):
        mem.update(k * 0.001, np.zeros((1, 3)), n, None)
    mem.update(0.010, np.zeros((1, 3)), n, frame(0, 0.002, 0.5))
    assert mem.count == 0


@JITS
def test_a_point_is_cleared_by_a_ray_that_passes_through_it(jit):
    mem = one_zone_memory(jit, reach=1.0)
    s, n = np.zeros((1, 3)), np.array([[1.0, 0.0, 0.0]])
    mem.update(0.0, s, n, frame(0, 0.0, 0.5))
    assert mem.count == 1
    mem.update(0.01, s, n, frame(1, 0.01, 0.51))  # the same surface again: refreshed
    assert mem.count == 1
    mem.update(0.02, s, n, frame(2, 0.02, np.nan))  # a failed zone says nothing
    np.testing.assert_allclose(live(mem), [[0.51, 0, 0]])
    mem.update(0.03, s, n, frame(3, 0.03, 0.8))  # the ray now reaches beyond: cleared
    np.testing.assert_allclose(live(mem), [[0.8, 0, 0]])
    mem.update(0.04, s, n, frame(4, 0.04, np.inf))  # nothing seen within the reach: cleared
    assert mem.count == 0


@JITS
def test_a_no_target_zone_clears_up_to_the_free_distance_its_frame_reports(jit):
    """A self-masked sensor (``empty_reach`` 0): a no-target zone clears nothing unless its
    frame says how far its rays went free: a zone the self-mask discarded only up to its own
    link, a zone that saw nothing up to the reach (the trail of an obstacle that has gone)."""
    axes = np.array([[[0.0, 0.0, 1.0]]])
    ang = np.full((1, 1), math.radians(5.0))
    mem = SkinMemory(axes, ang, ang, np.array([1.0]), empty_reach=np.zeros(1), jit=jit)
    s, n = np.zeros((1, 3)), np.array([[1.0, 0.0, 0.0]])

    def empty(counter: int, free: float | None) -> ZoneFrames:
        f = frame(counter, 0.01 * counter, np.inf)
        return f if free is None else ZoneFrames(f.frame, f.sample_t, f.zones, np.array([[free]]))

    mem.update(0.0, s, n, frame(0, 0.0, 0.5))
    mem.update(0.01, s, n, empty(1, None))  # the frame does not say: nothing cleared
    assert mem.count == 1
    mem.update(0.02, s, n, empty(2, 0.45))  # masked: its rays stopped at the own link at 0.45
    assert mem.count == 1
    mem.update(0.03, s, n, empty(3, np.nan))  # unknown: nothing cleared
    assert mem.count == 1
    mem.update(0.04, s, n, empty(4, 0.6))  # the own link lies beyond the point: cleared
    assert mem.count == 0
    mem.update(0.05, s, n, frame(5, 0.05, 0.5))
    mem.update(0.06, s, n, empty(6, np.inf))  # nothing within the reach: cleared
    assert mem.count == 0
    with pytest.raises(InvalidParameter, match="frames.free"):
        f = frame(7, 0.07, np.inf)
        mem.update(0.07, s, n, ZoneFrames(f.frame, f.sample_t, f.zones, np.zeros((2, 1))))


@JITS
def test_clearing_takes_only_points_within_the_zone_and_its_reach(jit):
    mem = one_zone_memory(jit, half_deg=5.0, reach=0.6)
    s = np.zeros((1, 3))
    # three points seen along three directions, then a no-target frame along +x
    for i, (ang, d) in enumerate([(0.0, 0.59), (0.0, 0.3), (math.radians(8.0), 0.3)]):
        n = np.array([[math.cos(ang), math.sin(ang), 0.0]])
        mem.update(0.01 * i, s, n, frame(i, 0.01 * i, d))
    assert mem.count == 3
    mem.update(0.05, s, np.array([[1.0, 0, 0]]), frame(9, 0.05, np.inf))
    kept = live(mem)
    # the one 8 degrees off the axis is outside the 5 degree cone; the one at 0.59 m lies
    # within clear_margin of the 0.6 m reach
    assert kept.shape == (2, 3)
    np.testing.assert_allclose(np.sort(np.linalg.norm(kept, axis=1)), [0.3, 0.59], atol=1e-12)
    assert not any(np.allclose(p, [0.3, 0, 0]) for p in kept)


@JITS
def test_a_point_unseen_for_the_retention_time_is_forgotten(jit):
    mem = one_zone_memory(jit, retention_s=0.5)
    s, n = np.zeros((1, 3)), np.array([[1.0, 0.0, 0.0]])
    mem.update(0.0, s, n, frame(0, 0.0, 0.5))
    mem.update(0.5, s, n, None)
    assert mem.count == 1
    mem.update(0.5 + 1e-6, s, n, None)
    assert mem.count == 0


@JITS
def test_capacity_drops_the_oldest_and_merging_refreshes(jit):
    mem = one_zone_memory(jit, capacity=4, merge_radius=0.02)
    s = np.zeros((1, 3))
    n = np.array([[1.0, 0.0, 0.0]])
    for i in range(6):  # six returns 5 cm apart along y (the sensor slides): 4 slots
        mem.update(0.01 * i, s + [[0.0, 0.05 * i, 0.0]], n, frame(i, 0.01 * i, 0.5))
    ys = np.sort(live(mem)[:, 1])
    np.testing.assert_allclose(ys, [0.1, 0.15, 0.2, 0.25], atol=1e-12)
    # a return 1 cm from the newest point refreshes it: still 4 points, moved
    mem.update(0.1, s + [[0.0, 0.26, 0.0]], n, frame(10, 0.1, 0.5))
    ys = np.sort(live(mem)[:, 1])
    np.testing.assert_allclose(ys, [0.1, 0.15, 0.2, 0.26], atol=1e-12)
    assert mem.seen_t[mem.alive].max() == 0.1


@JITS
def test_a_frame_is_taken_once_and_points_grow_with_age(jit):
    mem = one_zone_memory(jit, half_deg=10.0, obstacle_speed=0.2, inflate_max=0.05, spread=True)
    s, n = np.zeros((1, 3)), np.array([[1.0, 0.0, 0.0]])
    fr = frame(0, 0.0, 0.5)
    mem.update(0.0, s, n, fr)
    mem.update(0.001, s, n, fr)  # the same frame again: nothing new
    assert mem.count == 1
    _, r0 = mem.points(0.0)
    _, r1 = mem.points(0.1)
    _, r2 = mem.points(10.0)
    spread = 0.5 * math.sin(math.radians(10.0))
    np.testing.assert_allclose([r0[0], r1[0], r2[0]], [spread, spread + 0.02, spread + 0.05])


TRACKING = {"speed_max": 1.0, "speed_window_s": 0.004, "speed_band": 0.0, "speed_band_rel": 0.0}


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), tracking=st.booleans())
def test_kernel_and_reference_agree(seed, tracking):
    """Random frames of three 4x4 sensors on a moving robot: the same points on both, and with
    the tracking of approaching obstacles on (a short window, no band) the same closing speeds
    and growth rates."""
    compare_backends(seed, tracking)


def test_the_backends_are_compared_on_approaches():
    """The random frames above do hold approaches (else the tracking went uncompared)."""
    assert sum(compare_backends(seed, True) for seed in range(5)) >= 3


def compare_backends(seed: int, tracking: bool) -> bool:
    """Run both backends on one random sequence; whether any point was seen approaching."""
    extra = TRACKING if tracking else {}
    seen_moving = False
    rng = np.random.default_rng(seed)
    axes, clear, spread = zone_geometry(tof_spec("vl53l5cx-4x4"))
    N = 3
    mems = [
        SkinMemory(
            np.repeat(axes[None], N, 0),
            np.repeat(clear[None], N, 0),
            np.repeat(spread[None], N, 0),
            np.full(N, 1.0),
            MemoryParams(capacity=40, retention_s=0.05, history=16, spread=True, **extra),
            jit=jit,
        )
        for jit in (False, True)
    ]
    counters = np.zeros(N, np.int64)
    sample = np.zeros(N)
    for k in range(60):
        t = k * 0.001
        pos = rng.normal(scale=0.2, size=(N, 3))
        nrm = rng.normal(size=(N, 3))
        new = rng.random(N) < 0.3
        counters[new] += 1
        sample[new] = t - rng.integers(0, 10, size=new.sum()) * 0.001
        zones = rng.uniform(0.02, 1.2, size=(N, 16))
        zones[rng.random((N, 16)) < 0.1] = np.nan
        zones[rng.random((N, 16)) < 0.1] = np.inf
        free = None  # half the frames say how far their no-target zones saw free
        if rng.random() < 0.5:
            free = np.where(rng.random((N, 16)) < 0.5, np.inf, rng.uniform(0, 1.2, (N, 16)))
        fr = ZoneFrames(counters.copy(), sample.copy(), zones, free)
        for m in mems:
            m.update(t, pos, nrm, fr)
        a, b = mems
        seen_moving |= bool(np.any(a.rate[a.alive] > 0))
        np.testing.assert_array_equal(a.alive, b.alive)
        np.testing.assert_allclose(a.pos[a.alive], b.pos[b.alive], atol=1e-12)
        np.testing.assert_allclose(a.radius[a.alive], b.radius[b.alive], atol=1e-12)
        np.testing.assert_allclose(a.speed, b.speed, atol=1e-9)
        np.testing.assert_allclose(a.rate[a.alive], b.rate[b.alive], atol=1e-9)
        np.testing.assert_array_equal(a.direct[a.alive], b.direct[b.alive])
        np.testing.assert_allclose(a.points(t + 0.01)[1], b.points(t + 0.01)[1], atol=1e-9)
    return seen_moving


def test_zone_geometry_nests_the_zone_between_its_cones():
    """Every ray of a zone lies within its spread; no ray of another zone in its clearing cone."""
    for kind in ("vl53l1x", "vl53l5cx-4x4", "vl53l5cx-8x8", "vl53l7cx-8x8"):
        spec = tof_spec(kind)
        axes, clear, spread = zone_geometry(spec)
        rays, ray_zone, _ = zone_rays(spec)
        assert axes.shape == (spec.n_zones, 3)
        assert np.all(clear > 0) and np.all(clear <= spread)
        ang = np.arccos(np.clip(rays @ axes.T, -1.0, 1.0))  # (R, Z)
        own = ray_zone[:, None] == np.arange(spec.n_zones)[None, :]
        assert np.all(ang[own] <= spread[ray_zone] + 1e-12)
        assert np.all(ang[~own] > np.broadcast_to(clear, ang.shape)[~own])
        if kind == "vl53l1x":  # one circular zone: both cones are the field of view
            np.testing.assert_allclose([clear[0], spread[0]], [math.radians(13.5)] * 2, atol=1e-9)


def test_bad_parameters_are_refused():
    with pytest.raises(InvalidParameter, match="memory.capacity"):
        MemoryParams(capacity=1)
    with pytest.raises(InvalidParameter, match="memory.retention_s"):
        MemoryParams(retention_s=-1.0)
    mem = one_zone_memory(False)
    with pytest.raises(InvalidParameter, match="sensor_pos"):
        mem.update(0.0, np.zeros((2, 3)), np.zeros((2, 3)), None)
    with pytest.raises(InvalidParameter, match="zone_axes"):
        SkinMemory(np.zeros((2, 3)), np.zeros((2, 1)), np.zeros((2, 1)), np.zeros(2))


# -- approaching obstacles ----------------------------------------------------------------------


def approach(jit: bool, speed: float, drive: float = 0.0, **kw) -> SkinMemory:
    """One zone along +x at 15 Hz for 1 s: a surface that closes in at ``speed`` while the
    sensor drives towards it at ``drive`` (the zone sees the two together)."""
    params = {"speed_max": 1.0, "approach_speed": 0.3, "approach_max": 0.6, **kw}
    mem = one_zone_memory(jit, half_deg=3.0, **params)
    n = np.array([[1.0, 0.0, 0.0]])
    for j in range(16):
        t = j / 15.0
        s = np.array([[drive * t, 0.0, 0.0]])
        mem.update(t, s, n, frame(j, t, 1.0 - (speed + drive) * t))
    return mem


@JITS
def test_an_approaching_point_grows_at_its_closing_speed(jit):
    """A surface closing in at 0.5 m/s: the zone's closing speed is 0.5 m/s, the newest point
    grows with its age at it (up to approach_max); without the tracking it does not grow."""
    mem = approach(jit, 0.5)
    assert mem.speed[0, 0] == pytest.approx(0.5, abs=1e-9)
    t_last = 15 / 15.0
    newest = int(np.argmax(np.where(mem.alive, mem.seen_t, -np.inf)))
    assert mem.rate[newest] == pytest.approx(0.5, abs=1e-9)
    pos, rad = mem.points(t_last + 0.4)
    i = int(np.argmin(np.linalg.norm(pos - mem.pos[newest], axis=1)))
    assert rad[i] == pytest.approx(0.2, abs=1e-9)
    assert mem.points(t_last + 5.0)[1].max() == pytest.approx(0.6)  # approach_max
    off = approach(jit, 0.5, speed_max=0.0)
    assert np.all(off.rate == 0) and np.all(off.points(t_last + 0.4)[1] == 0)


@JITS
def test_a_slow_approach_grows_at_the_approach_speed(jit):
    """Closing at 0.1 m/s (3.3 cm a window, beyond the 1 cm band): at least approach_speed."""
    mem = approach(jit, 0.1, speed_band=0.01, speed_band_rel=0.0)
    assert mem.speed[0, 0] == pytest.approx(0.1, abs=1e-9)
    assert set(np.round(mem.rate[mem.alive & (mem.rate > 0)], 9)) == {0.3}


@JITS
def test_a_standing_obstacle_the_sensor_drives_at_is_not_approaching(jit):
    """The sensor drives at a standing surface at 0.5 m/s: its distance falls as fast as an
    approaching one's, but both frames are placed with their own poses: no closing speed,
    the point placed exactly where the surface stands and not grown."""
    mem = one_zone_memory(jit, half_deg=3.0, speed_max=1.0)
    n = np.array([[1.0, 0.0, 0.0]])
    for j in range(16):
        t = j / 15.0
        mem.update(t, np.array([[0.5 * t, 0.0, 0.0]]), n, frame(j, t, 1.0 - 0.5 * t))
    assert np.all(mem.speed == 0) and np.all(mem.rate == 0)
    pos, rad = mem.points(3.0)
    np.testing.assert_allclose(pos, [[1.0, 0.0, 0.0]], atol=1e-12)
    assert np.all(rad == 0)


@JITS
def test_the_points_around_an_approach_are_one_obstacle(jit):
    """Two other sensors saw standing points once: one 14 cm from where the surface is first
    seen approaching (within track_radius: the same obstacle, it grows with it), one 60 cm
    away (it does not)."""
    axes = np.array([[[0.0, 0.0, 1.0]]] * 3)
    ang = np.full((3, 1), math.radians(3.0))
    mem = SkinMemory(
        axes, ang, ang, np.full(3, 2.0), MemoryParams(speed_max=1.0, track_radius=0.3), jit=jit
    )
    s = np.array([[0.0, 0.0, 0.0], [0.8, -0.1, 0.0], [1.5, -0.1, 0.0]])
    n = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    for j in range(16):
        t = j / 15.0
        fr = ZoneFrames(
            np.array([j, 0, 0]), np.array([t, 0.0, 0.0]), np.array([[1.0 - 0.5 * t], [0.2], [0.2]])
        )
        mem.update(t, s, n, fr)
    pos, rate = mem.pos[mem.alive], mem.rate[mem.alive]

    def rate_at(p):
        i = np.flatnonzero(np.linalg.norm(pos - p, axis=1) < 1e-9)
        assert i.size == 1
        return rate[i[0]]

    assert rate_at([0.8, 0.1, 0.0]) == pytest.approx(0.5, abs=1e-9)
    assert rate_at([1.5, 0.1, 0.0]) == 0.0


def test_tracking_parameters_are_checked_and_off_by_default():
    assert MemoryParams().speed_max == 0.0
    for name in ("speed_max", "speed_band", "approach_max", "track_radius"):
        with pytest.raises(InvalidParameter, match=f"memory.{name}"):
            MemoryParams(**{name: -0.1})
