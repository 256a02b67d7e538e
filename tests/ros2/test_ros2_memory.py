"""The skin's memory in the node: the same points as the simulator's memory from the same frames.

A scene (case 1's robot driving past obstacles around its path, an 8x8 time-of-flight model
at its own rates and latency, kinematic mode, t_s = 10 ms) is simulated with the memory on;
every tick's joint positions and the zone frames the simulator's memory took are recorded.
They are then handed to a :class:`springskin.ros2.node.SkinNode` as a robot's drivers publish
them (a ``JointState`` per tick, a ``16UC1`` zone image or a ``PointCloud2`` per frame, stamped
with its sample time) and the node ticks at the same times: its memory must hold the points
the simulator's held (to the image's millimetre; float32 for the cloud), and must have
taken every frame exactly once. Against the simulator's memory fed the same millimetres the
points are the same, slot for slot.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from ros2_helpers import BASE_SCENE, rclpy_context

pytest.importorskip("rclpy", reason="rclpy is not installed (extra 'ros2', Python 3.11)")

from springskin.control.memory import ZoneFrames
from springskin.ros2.config import SensorInput, parse_config  # noqa: E402
from springskin.ros2.demo import config_from_scenario  # noqa: E402
from springskin.ros2.memory import NodeMemory  # noqa: E402
from springskin.ros2.zones import ZoneFrame, ZoneLayout  # noqa: E402
from springskin.sim.runner import Simulation  # noqa: E402
from springskin.sim.scenario import MemorySpec, parse_scenario  # noqa: E402

KIND = "vl53l5cx-8x8"
OBSTACLES = [  # beside and ahead of the path (0, 0) -> (1.5, 0)
    {"name": "ahead", "type": "sphere", "size": [0.15], "pos": [1.3, 0.55, 0.15]},
    {"name": "left", "type": "box", "size": [0.3, 0.05, 0.2], "pos": [0.5, 0.7, 0.2]},
    {"name": "right", "type": "cylinder", "size": [0.1, 0.2], "pos": [0.8, -0.7, 0.2]},
]


def _scene() -> dict:
    scene = copy.deepcopy(BASE_SCENE)
    scene.update(t_s=0.01, duration=1.5)
    scene["robot"][0]["allow_unfinished_path"] = True
    scene["sensor_model"] = {"kind": KIND, "self_sensing": False}
    scene["obstacle"] = OBSTACLES
    return scene


@pytest.fixture(scope="module")
def recorded():
    """The simulated run's ticks (t, q, frames) as its memory took them, and its memory."""
    scn = parse_scenario(_scene(), "memory-scene")
    sim = Simulation(scn, kinematic=True)
    run = sim.runs[0]
    ctl, mem = run.ctl, run.ctl.memory
    assert mem is not None  # on by default with a time-of-flight model
    log: list[tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    last_q: list[np.ndarray] = []
    prepare, update, reset = ctl.prepare, mem.update, mem.reset

    def rec_prepare(q):
        last_q[:] = [np.array(q, float)]
        return prepare(q)

    def rec_update(t, pos, nrm, frames):
        f = frames
        log.append((t, last_q[0], f.frame.copy(), f.sample_t.copy(), f.zones.copy(), pos, nrm))
        # as the zone images carry the frames: zones only, no free distances (a masked zone's
        # self-distance has no place in them), so both memories clear by the same rule
        return update(t, pos, nrm, ZoneFrames(f.frame, f.sample_t, f.zones))

    def rec_reset():
        log.clear()  # the simulator starts afresh after its dry tick
        return reset()

    ctl.prepare, mem.update, mem.reset = rec_prepare, rec_update, rec_reset
    sim.run()
    return scn, run, log


@pytest.fixture(scope="module")
def ctx():
    with rclpy_context(11) as c:
        yield c


def _time(t: float):
    from builtin_interfaces.msg import Time

    ns = int(round(t * 1e9))
    return Time(sec=ns // 10**9, nanosec=ns % 10**9)


def _image(zones: np.ndarray, t: float):
    from springskin.ros2.sim import zone_image

    return zone_image(zones, 8, 8, _time(t), "")


def _cloud(zones: np.ndarray, t: float):
    from springskin.ros2.sim import zone_cloud

    return zone_cloud(zones, ZoneLayout.from_model(KIND).axes, _time(t), "")


def _replay(ctx, scn, log, inputs: str):
    """A node fed the recorded ticks as drivers publish them; it ticks at the same times."""
    from rclpy.time import Time
    from sensor_msgs.msg import JointState

    from springskin.ros2.node import SkinNode

    data = config_from_scenario(scn, 100.0, inputs=inputs)
    node = SkinNode(parse_config(data, "memory-node"), context=ctx, timer=False)
    sent = np.full(node.N, -1, np.int64)
    frames = 0
    for t, q, frame, sample_t, zones, _, _ in log:
        for k in np.flatnonzero(frame != sent):
            sent[k] = frame[k]
            if inputs == "zones-image":
                node._on_image(int(k), _image(zones[k], float(sample_t[k])))
            else:
                node._on_cloud(int(k), _cloud(zones[k], float(sample_t[k])))
            frames += 1
        js = JointState()
        js.header.stamp = _time(t)
        js.name = list(node.tick.joint_names)
        js.position = [float(v) for v in q]
        node._on_joint_state(js)
        node.control(Time(nanoseconds=int(round(t * 1e9))))
    return node, frames


def _in_process_memory(run, log, mm: bool):
    """A memory of the simulator's kind fed the recorded updates (zones rounded to mm)."""
    from springskin.control.memory import SkinMemory, ZoneFrames

    geo = run.sensors.memory_geometry()
    ref = SkinMemory(*geo[:4], run.ctl.memory.params, empty_reach=geo[4])
    for t, _, frame, sample_t, zones, pos, nrm in log:
        if mm:  # as the image carries them: whole millimetres
            seen = np.isfinite(zones)
            zones = zones.copy()
            zones[seen] = np.rint(zones[seen] * 1e3) * 1e-3
        ref.update(t, pos, nrm, ZoneFrames(frame, sample_t, zones))
    return ref


def _gaps(ours: np.ndarray, theirs: np.ndarray) -> np.ndarray:
    """Each point's distance to the nearest point of the other set [m]."""
    gap = np.linalg.norm(ours[:, None, :] - theirs[None, :, :], axis=2)
    return np.concatenate([gap.min(axis=1), gap.min(axis=0)])


def test_the_nodes_memory_gets_the_simulators_points_from_zone_images(ctx, recorded) -> None:
    scn, run, log = recorded
    assert log[0][0] == 0.0 and len(log) == 150
    node, frames = _replay(ctx, scn, log, "zones-image")
    try:
        assert node.memory is not None and node.zero_ticks == 0
        assert frames >= 8 * 20  # 15 Hz for 1.5 s on every sensor
        assert node.memory.taken == frames and node.memory.dropped == 0  # each frame once
        t = node.last_now - node.t0
        ours, theirs = node.memory.memory.points(t)[0], run.ctl.memory.points(t)[0]
        assert len(theirs) >= 20  # the obstacles were seen and remembered
        assert len(ours) == len(theirs)
        # the simulator's own (unrounded distances): a millimetre moves a few returns across
        # the merge radius (2 cm), so a few points lie up to 2 cm apart; the rest within 0.5 mm
        gaps = _gaps(ours, theirs)
        assert np.mean(gaps < 0.0005) > 0.95 and gaps.max() < 0.025
        # the simulator's memory fed the same millimetres: the same points, slot for slot
        ref = _in_process_memory(run, log, mm=True)
        np.testing.assert_array_equal(node.memory.memory.alive, ref.alive)
        np.testing.assert_allclose(node.memory.memory.pos, ref.pos, atol=1e-9)
        np.testing.assert_allclose(node.memory.memory.seen_t, ref.seen_t, atol=1e-9)  # stamps
    finally:
        node.destroy_node()


def test_the_nodes_memory_takes_a_point_clouds_own_directions(ctx, recorded) -> None:
    scn, run, log = recorded
    node, frames = _replay(ctx, scn, log, "pointcloud")
    try:
        assert node.memory.taken == frames
        t = node.last_now - node.t0
        ours, theirs = node.memory.memory.points(t)[0], run.ctl.memory.points(t)[0]
        assert len(theirs) >= 20 and len(ours) == len(theirs)
        assert _gaps(ours, theirs).max() < 1e-5  # float32 points
    finally:
        node.destroy_node()


def test_frames_between_two_ticks_are_each_taken_once_oldest_first() -> None:
    inputs = [SensorInput(kind="zones-image", model=KIND), SensorInput(kind="range")]
    mem = NodeMemory(inputs, np.ones(2), MemorySpec(), jit=False)
    axes = ZoneLayout.from_model(KIND).axes
    d, ok = np.full(64, 0.5), np.ones(64, bool)
    mem.push(0, ZoneFrame(1.10, d, axes, ok))
    mem.push(0, ZoneFrame(1.16, d * 2, axes, ok))
    mem.push(1, ZoneFrame(1.15, np.array([0.3]), np.array([[0, 0, 1.0]]), np.array([True])))
    rounds = mem.rounds(1.0)
    assert [r.frames.frame.tolist() for r in rounds] == [[1, -1], [2, -1]]  # a range: no zones
    assert [r.frames.sample_t[0] for r in rounds] == pytest.approx([0.10, 0.16])
    np.testing.assert_array_equal(rounds[1].frames.zones[0], d * 2)
    assert rounds[0].axes == [] and mem.rounds(1.0) == []  # the model's axes; taken, gone
    assert mem.memory.reach.tolist() == [1.0, 0.0]  # the range input has nothing to remember


def test_a_point_clouds_points_go_to_their_nearest_zone_the_nearer_one_kept() -> None:
    mem = NodeMemory([SensorInput(kind="pointcloud", model=KIND)], np.ones(1), MemorySpec())
    axes = ZoneLayout.from_model(KIND).axes
    tilt = axes[9] + np.array([0.01, 0.0, 0.0])
    dirs = np.array([axes[9], tilt / np.linalg.norm(tilt), axes[40], axes[3]])
    f = ZoneFrame(0.0, np.array([0.6, 0.4, math.nan, 0.7]), dirs, np.array([1, 1, 0, 1], bool))
    zones, ax = mem.zones_of(0, f)
    assert zones[9] == 0.4 and zones[3] == 0.7 and math.isnan(zones[40])
    np.testing.assert_allclose(ax[9], dirs[1])  # the message's direction, not the zone's axis
    assert np.isnan(np.delete(zones, [3, 9, 40])).all()  # zones without a point clear nothing


def test_the_memory_is_on_with_zone_inputs_and_off_with_ranges_or_when_switched_off(ctx) -> None:
    from springskin.ros2.node import SkinNode

    scn = parse_scenario(_scene(), "memory-scene")
    data = config_from_scenario(scn, 100.0)
    cases = [(None, "zones-image", True), (False, "zones-image", False), (None, "range", False)]
    for enabled, kind, on in cases:
        d = copy.deepcopy(data)
        d["inputs"]["kind"] = kind
        d["robot"]["memory"] = {} if enabled is None else {"enabled": enabled}
        node = SkinNode(parse_config(d, "memory-node"), context=ctx, timer=False)
        try:
            assert (node.memory is not None) == on, (enabled, kind)
            assert (node.tick.ctl.memory is not None) == on
        finally:
            node.destroy_node()


def test_a_bad_memory_field_in_the_nodes_configuration_names_it() -> None:
    from springskin.errors import InvalidFile

    scn = parse_scenario(_scene(), "memory-scene")
    data = config_from_scenario(scn, 100.0)
    data["robot"]["memory"] = {"retention_s": -1.0}
    with pytest.raises(InvalidFile, match=r"node\.toml.*robot\.memory\.retention_s"):
        parse_config(data, "node.toml")
