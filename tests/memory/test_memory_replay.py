"""The memory's points in a run's recording and in its 3-D replay.

Case 1 with the VL53L5CX 4x4 zones: with the memory (on by default) the recording holds its
remembered points ten times a second, bounded per frame, on the sphere the zones saw; the
replay draws them as a point cloud that changes over time. With ``memory=False`` the
recording holds no memory signal and the replay no cloud.
"""

from __future__ import annotations

from functools import cache

import msgspec
import numpy as np
import pytest
import zstandard

from springskin.report.replay import memory_clouds, replay_scene_bytes
from springskin.sim.recorder import MEMORY_EVERY, MEMORY_POINTS, Recording
from springskin.sim.runner import simulate
from springskin.sim.scenario import resolve_scenario
from springskin.sim.variants import with_sensor_model

DURATION = 14.0  # [s] the sphere is seen, and remembered, from about 8 s on


@cache
def _run(mode: str, memory: bool | None) -> Recording:
    scn = with_sensor_model(resolve_scenario("case1"), "vl53l5cx-4x4")
    return simulate(scn, kinematic=mode == "kinematic", duration=DURATION, memory=memory)


def _decode(data: bytes) -> dict:
    """A viser recording's metadata (as tests/report/test_report_replay.py decodes it)."""
    inner_size = int.from_bytes(data[:8], "little")
    inner = zstandard.ZstdDecompressor().decompress(data[8:], max_output_size=inner_size)
    n = int.from_bytes(inner[:8], "little")
    return msgspec.msgpack.decode(inner[8 : 8 + n])


def _sphere(rec: Recording) -> tuple[np.ndarray, float]:
    obs = next(o for o in rec.scenario.obstacle if o.type == "sphere")
    return np.asarray(obs.pos, float), float(obs.size[0])


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_run_with_the_memory_records_its_points_on_the_obstacle(mode):
    rec = _run(mode, None)
    r = rec.robots[0].rec
    n_frames = len(rec.replay["t"])
    t, pos, radius = r["memory_t"], r["memory_pos"], r["memory_radius"]
    assert len(t) == -(-n_frames // MEMORY_EVERY)
    np.testing.assert_allclose(t, rec.replay["t"][::MEMORY_EVERY])
    assert pos.shape == (len(t), MEMORY_POINTS, 3) and radius.shape == (len(t), MEMORY_POINTS)
    held = np.all(np.isfinite(pos), axis=2)
    assert np.array_equal(held, np.isfinite(radius))
    counts = held.sum(axis=1)
    assert counts[0] == 0, "nothing is remembered before the first tick"
    assert counts.max() > 5, "the sphere, seen by the zones, is remembered"
    # the points are where the sphere's surface is (within the zones' spread and noise)
    centre, size = _sphere(rec)
    gap = np.abs(np.linalg.norm(pos[held] - centre, axis=1) - size)
    assert np.median(gap) < 0.05
    # recorded frame by frame: the cloud changes over the run
    assert len({int(c) for c in counts}) > 2


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_run_without_the_memory_records_no_points(mode):
    r = _run(mode, False).robots[0].rec
    assert not any(key.startswith("memory_") for key in r)


def test_the_replay_draws_the_remembered_points_over_time():
    rec = _run("dynamic", None)
    scene = _decode(replay_scene_bytes(rec))
    name = "/robots/youbot/memory"
    clouds = [m for _, m in scene["messages"] if m.get("name") == name]
    assert clouds and clouds[0]["type"] == "PointCloudMessage"
    updates = [
        (t, m["updates"])
        for t, m in scene["messages"]
        if m["type"] == "SceneNodeUpdateMessage" and m["name"] == name
    ]
    shown = [u["points"] for _, u in updates if "points" in u]
    assert len(shown) > 3, "the cloud is updated as the memory changes"
    r = rec.robots[0].rec
    expected = memory_clouds(r["memory_t"], r["memory_pos"], rec.replay["t"])
    sizes = {len(p) for p in expected if len(p)}
    # a cloud's points travel as a float32 buffer after the metadata: 12 bytes a point
    lengths = scene["binaryBufferLengths"]
    got = {lengths[p["__binary_index"]] // 12 for p in shown}
    assert got <= sizes | {1}  # one hidden point stands for an empty memory
    assert max(got) == max(sizes)


def test_the_replay_of_a_run_without_the_memory_has_no_cloud():
    scene = _decode(replay_scene_bytes(_run("dynamic", False)))
    assert not [m for _, m in scene["messages"] if m["type"] == "PointCloudMessage"]


def test_memory_clouds_show_the_newest_memory_frame_not_after_each_frame():
    t = np.array([0.0, 0.1, 0.2])
    pos = np.full((3, 4, 3), np.nan)
    pos[1, :2] = [[1, 0, 0], [2, 0, 0]]
    pos[2, :1] = [[3, 0, 0]]
    out = memory_clouds(t, pos, np.array([-0.05, 0.0, 0.05, 0.1, 0.15, 0.25]))
    assert [len(p) for p in out] == [0, 0, 0, 2, 2, 1]
    assert out[3] is out[4]
    np.testing.assert_array_equal(out[5], [[3, 0, 0]])


def test_the_memory_points_survive_the_run_folder(tmp_path):
    rec = _run("kinematic", None)
    rec.save(tmp_path)
    back = Recording.load(tmp_path).robots[0].rec
    for key in ("memory_t", "memory_pos", "memory_radius"):
        np.testing.assert_array_equal(back[key], rec.robots[0].rec[key])
