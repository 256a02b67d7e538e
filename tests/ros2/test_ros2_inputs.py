"""Each input kind against the in-process sensor model for the same scene.

A scene (case 1's robot, obstacles around its base) is simulated with a time-of-flight model;
its frames are turned into the messages a driver publishes, built here by hand as the drivers
build them (a ``16UC1`` image in millimetres, 0 an invalid zone; a ``PointCloud2`` of float32
x, y, z, intensity, no-target zones dropped; a ``Range`` per REP 117), handed to the node's
callbacks, and the node's readings compared with the model's: the same distance (to the
millimetre of the image; float32 for the others), the same validity and the same direction in
the world (the nearest valid zone's axis at the sensor's pose).
"""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np
import pytest
from ros2_helpers import BASE_SCENE, rclpy_context

pytest.importorskip("rclpy", reason="rclpy is not installed (extra 'ros2', Python 3.11)")

from springskin.ros2.config import parse_config  # noqa: E402
from springskin.ros2.demo import config_from_scenario  # noqa: E402
from springskin.ros2.zones import ZoneLayout, sensor_frames, world_directions  # noqa: E402
from springskin.sensing.system import sensor_frame, zone_rays  # noqa: E402
from springskin.sensing.tof import tof_spec  # noqa: E402
from springskin.sim.runner import Simulation  # noqa: E402
from springskin.sim.scenario import parse_scenario  # noqa: E402

OBSTACLES = [  # around the base at (0, 0): in front, to the left, behind-right, far right
    {"name": "front", "type": "sphere", "size": [0.15], "pos": [0.75, 0.12, 0.15]},
    {"name": "left", "type": "box", "size": [0.3, 0.05, 0.2], "pos": [0.1, 0.65, 0.2]},
    {"name": "back", "type": "cylinder", "size": [0.1, 0.2], "pos": [-0.6, -0.45, 0.2]},
    {"name": "far", "type": "sphere", "size": [0.1], "pos": [0.0, -3.0, 0.1]},  # beyond 1 m
]


def _scene(kind: str) -> dict:
    scene = copy.deepcopy(BASE_SCENE)
    scene["sensor_model"] = {"kind": kind, "noise": 0.0, "noise_rel": 0.0, "self_sensing": False}
    scene["robot"][0]["initial_q"] = [0, 0, 0.3, 0, 1.4, 1.0, 0.5, 0]
    scene["obstacle"] = OBSTACLES
    return scene


def _in_process(kind: str):
    """The model's readings once every sensor holds a frame, and the frames themselves."""
    scn = parse_scenario(_scene(kind), "inputs-scene")
    sim = Simulation(scn, kinematic=True)
    run = sim.runs[0]
    d = sim.world.data
    mujoco.mj_forward(sim.world.model, d)
    q = d.qpos[run.world.qpos_adr].copy()
    sp = run.ctl.prepare(q)
    sens = run.sensors
    sens.reset()
    t = 0.0
    while True:
        reading = sens.read(d, sp.pos, sp.normal, t)
        if (sens.held_frame >= 0).all():
            break
        t += scn.t_s
    return scn, q, sp, sens, reading, t


@pytest.fixture(scope="module")
def ctx():
    with rclpy_context(7) as c:
        yield c


def _node(ctx, scn, inputs: dict):
    from springskin.ros2.node import SkinNode

    data = config_from_scenario(scn, 100.0)
    data["inputs"] = inputs
    return SkinNode(parse_config(data, "inputs-node"), context=ctx, timer=False)


def _stamp(t: float):
    from builtin_interfaces.msg import Time

    ns = int(round(t * 1e9))
    return Time(sec=ns // 10**9, nanosec=ns % 10**9)


def _driver_image(zones_m: np.ndarray, rows: int, cols: int, t: float, frame: str):
    """A zone image as a VL53L5CX/L7CX driver publishes it: uint16 mm, 0 = invalid zone."""
    from sensor_msgs.msg import Image

    mm = np.zeros(rows * cols, np.uint16)
    seen = np.isfinite(zones_m)
    mm[seen] = np.round(zones_m[seen] * 1000.0).astype(np.uint16)
    mm[zones_m == np.inf] = 65535  # no target: the sensor's saturation
    img = Image()
    img.header.stamp = _stamp(t)
    img.header.frame_id = frame
    img.height, img.width = rows, cols
    img.encoding = "16UC1"
    img.is_bigendian = 0
    img.step = 2 * cols
    img.data = mm.reshape(rows, cols).tobytes()
    return img


def _driver_cloud(zones_m: np.ndarray, axes: np.ndarray, t: float, frame: str):
    """A point cloud as a ToF driver publishes it: float32 x, y, z, intensity per zone."""
    from sensor_msgs.msg import PointCloud2, PointField

    dt = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("intensity", "<f4")])
    keep = zones_m != np.inf  # zones with no target are dropped
    pts = np.zeros(int(keep.sum()), dt)
    p = zones_m[keep, None] * axes[keep]
    pts["x"], pts["y"], pts["z"] = p[:, 0], p[:, 1], p[:, 2]
    pts["intensity"] = np.where(np.isnan(zones_m[keep]), 0.0, 250.0)
    pc = PointCloud2()
    pc.header.stamp = _stamp(t)
    pc.header.frame_id = frame
    pc.height, pc.width = 1, len(pts)
    pc.fields = [
        PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
        for i, n in enumerate(dt.names)
    ]
    pc.is_bigendian = False
    pc.point_step, pc.row_step = dt.itemsize, dt.itemsize * len(pts)
    pc.is_dense = False
    pc.data = pts.tobytes()
    return pc


def _driver_range(d: float, t: float, frame: str, spec):
    """A single-zone sensor's Range (REP 117): +inf no target, NaN invalid."""
    from sensor_msgs.msg import Range

    r = Range()
    r.header.stamp = _stamp(t)
    r.header.frame_id = frame
    r.radiation_type = Range.INFRARED
    r.field_of_view = math.radians(spec.fov_deg)
    r.min_range, r.max_range = spec.min_range, spec.range
    r.range = d  # NaN: failed; +inf: nothing within range
    return r


def _assert_same_readings(node, sp, reading, tol_m: float) -> None:
    world = np.einsum("ni,nij->nj", node.dirs, sensor_frames(sp.normal))
    np.testing.assert_array_equal(node.valid, reading.valid)
    for k in range(node.N):
        d_node, d_sim = node.dist[k], reading.distance[k]
        if not reading.valid[k] or not math.isfinite(d_sim):
            assert (math.isnan(d_node) and math.isnan(d_sim)) or d_node == d_sim, k
            continue
        assert d_node == pytest.approx(d_sim, abs=tol_m), k
        np.testing.assert_allclose(world[k], reading.direction[k], atol=1e-6, err_msg=str(k))


@pytest.fixture(scope="module")
def scene_8x8():
    return _in_process("vl53l5cx-8x8")


def test_zone_images_give_the_models_readings_and_rays(ctx, scene_8x8) -> None:
    scn, q, sp, sens, reading, t = scene_8x8
    seen = np.isfinite(reading.distance) & reading.valid
    assert seen.sum() >= 3 and (~seen).sum() >= 1  # obstacles near some sensors, not all
    assert np.isnan(sens.held_zones).any()  # the model's dropout: some invalid zones
    node = _node(ctx, scn, {"kind": "zones-image", "model": "vl53l5cx-8x8", "frame": "tof/{name}"})
    try:
        node.q[:] = q
        for k, name in enumerate(node.tick.skin.names):
            img = _driver_image(sens.held_zones[k], 8, 8, float(sens.held[k, 0]), f"tof/{name}")
            node._on_image(k, img)
        _assert_same_readings(node, sp, reading, 0.0005)  # the image's millimetres
        for k, fr in enumerate(node.frames):  # every zone a ray, as the model's zones
            assert fr.stamp == pytest.approx(sens.held[k, 0], abs=1e-9)
            np.testing.assert_allclose(fr.direction, sens.axes, atol=1e-12)
            np.testing.assert_array_equal(fr.valid, ~np.isnan(sens.held_zones[k]))
            ok = fr.valid & np.isfinite(sens.held_zones[k])
            np.testing.assert_allclose(fr.distance[ok], sens.held_zones[k][ok], atol=0.0005)
            assert np.all(fr.distance[fr.valid & ~ok] == np.inf)
    finally:
        node.destroy_node()


def test_point_clouds_give_the_models_readings(ctx, scene_8x8) -> None:
    scn, q, sp, sens, reading, t = scene_8x8
    node = _node(ctx, scn, {"kind": "pointcloud", "model": "vl53l5cx-8x8"})
    try:
        for k, name in enumerate(node.tick.skin.names):
            pc = _driver_cloud(sens.held_zones[k], sens.axes, float(sens.held[k, 0]), name)
            node._on_cloud(k, pc)
        _assert_same_readings(node, sp, reading, 1e-6)  # float32 points
    finally:
        node.destroy_node()


def test_ranges_give_the_single_zone_models_readings(ctx) -> None:
    scn, q, sp, sens, reading, t = _in_process("vl53l1x")
    assert (np.isfinite(reading.distance) & reading.valid).sum() >= 2
    spec = tof_spec("vl53l1x")
    node = _node(ctx, scn, {"kind": "range"})
    try:
        for k, name in enumerate(node.tick.skin.names):
            d = float(sens.held_zones[k][0])
            node._on_range(k, _driver_range(d, float(sens.held[k, 0]), name, spec))
        _assert_same_readings(node, sp, reading, 1e-6)  # float32 range
    finally:
        node.destroy_node()


def test_a_camera_info_gives_the_models_zone_axes() -> None:
    from sensor_msgs.msg import CameraInfo

    for kind in ("vl53l5cx-8x8", "vl53l7cx-8x8", "vl53l5cx-4x4"):
        spec = tof_spec(kind)
        model = ZoneLayout.from_model(kind)
        ci = CameraInfo()
        ci.height, ci.width = spec.zones
        ci.k = model.camera_k(spec.fov_deg)
        cam = ZoneLayout.from_camera_info(ci)
        assert (cam.rows, cam.cols) == spec.zones
        np.testing.assert_allclose(cam.axes, zone_rays(spec)[2], atol=1e-12)


def test_sensor_frames_are_the_models_sensor_frame() -> None:
    rng = np.random.default_rng(3)
    normals = np.vstack([rng.normal(size=(50, 3)), [[0, 0, 1.0], [0.01, 0, -1.0], [1, 0, 0]]])
    frames = sensor_frames(normals)
    for n, f in zip(normals, frames, strict=True):
        np.testing.assert_allclose(f, sensor_frame(n), atol=1e-12)
    dirs = rng.normal(size=normals.shape)  # what the tick turns with them: the same numbers
    np.testing.assert_allclose(
        world_directions(dirs, normals), np.einsum("ni,nij->nj", dirs, frames), atol=1e-12
    )


def test_zone_images_with_a_camera_info_layout_give_the_models_readings(ctx, scene_8x8) -> None:
    from sensor_msgs.msg import CameraInfo

    scn, q, sp, sens, reading, t = scene_8x8
    node = _node(ctx, scn, {"kind": "zones-image", "layout": "camera_info"})
    try:
        assert node.sensors[0].layout is None  # until the CameraInfo comes
        name = node.tick.skin.names[0]
        node._on_image(0, _driver_image(sens.held_zones[0], 8, 8, float(sens.held[0, 0]), name))
        assert node.sensors[0].frame is None and node.sensors[0].error == "no CameraInfo yet"
        spec = tof_spec("vl53l5cx-8x8")
        ci = CameraInfo()
        ci.height, ci.width = spec.zones
        ci.k = ZoneLayout.from_model("vl53l5cx-8x8").camera_k(spec.fov_deg)
        for k, name in enumerate(node.tick.skin.names):
            node._on_camera_info(k, ci)
            node._on_image(k, _driver_image(sens.held_zones[k], 8, 8, float(sens.held[k, 0]), name))
        _assert_same_readings(node, sp, reading, 0.0005)
    finally:
        node.destroy_node()
