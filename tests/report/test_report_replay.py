"""The 3D replay: its small pieces, and the viser recording it writes."""

from __future__ import annotations

import base64
from collections import Counter

import msgspec
import numpy as np
import pytest
import zstandard
from hypothesis import given, settings
from hypothesis import strategies as st
from report_runs import scripted_recording

from springskin.errors import SpringskinError
from springskin.report.html import split_viser_html
from springskin.report.replay import (
    COMPRESSED_RGB,
    IDLE_RGB,
    ReplayOptions,
    capsule_mesh,
    compression,
    compression_rgb,
    initial_view,
    mat_to_wxyz,
    replay_frames,
    replay_html,
    replay_scene_bytes,
    spring_alpha,
)


def decode_scene(data: bytes) -> dict:
    """A viser recording's metadata: ``durationSeconds`` and ``messages`` (time, message)."""
    inner_size = int.from_bytes(data[:8], "little")
    inner = zstandard.ZstdDecompressor().decompress(data[8:], max_output_size=inner_size)
    n = int.from_bytes(inner[:8], "little")
    return msgspec.msgpack.decode(inner[8 : 8 + n])


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@pytest.fixture(scope="module")
def recording():
    return scripted_recording()


@pytest.fixture(scope="module")
def scene(recording):
    return decode_scene(replay_scene_bytes(recording))


# -- pieces ------------------------------------------------------------------------------------
def test_compression_is_zero_when_idle_and_one_when_touching():
    r = np.array([0.5, 0.5, 0.5, 0.5, 0.5])
    d = np.array([np.nan, np.inf, 0.5, 0.25, 0.0])
    np.testing.assert_allclose(compression(d, r), [0, 0, 0, 0.5, 1])
    assert compression(np.array([-0.1]), np.array([0.5]))[0] == 1.0
    assert compression(np.array([3.0]), np.array([0.5]))[0] == 0.0


@given(st.lists(st.floats(0, 1), min_size=2, max_size=20))
def test_spring_opacity_rises_with_compression(cs):
    c = np.sort(np.array(cs))
    a = spring_alpha(c, 0.06)
    assert np.all(np.diff(a) >= 0)
    assert a[0] >= 0.06 - 1e-9 and a[-1] <= 0.3 + 1e-9


def test_compression_colours_run_from_idle_to_compressed():
    rgb = compression_rgb(np.array([0.0, 0.5, 1.0]))
    assert rgb.dtype == np.uint8
    assert tuple(rgb[0]) == IDLE_RGB
    assert tuple(rgb[-1]) == COMPRESSED_RGB
    assert rgb[1, 0] > rgb[0, 0]  # redder half way


@pytest.mark.parametrize("n, cap", [(0, 10), (5, 10), (10, 10), (11, 10), (961, 480), (1000, 7)])
def test_replay_frames_keep_ends_and_respect_the_cap(n, cap):
    idx = replay_frames(n, cap)
    if n == 0:
        assert len(idx) == 0
        return
    assert idx[0] == 0 and idx[-1] == n - 1
    assert np.all(np.diff(idx) > 0)
    assert len(idx) <= cap + 1
    if n <= cap:
        assert len(idx) == n


@settings(max_examples=60)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 0.1))
def test_mat_to_wxyz_inverts_the_rotation_matrix(v):
    q = np.array(v) / np.linalg.norm(v)
    R = quat_to_mat(q)
    got = mat_to_wxyz(R.reshape(9))
    assert got[0] >= 0
    np.testing.assert_allclose(quat_to_mat(got), R, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(got), 1.0)


def test_mat_to_wxyz_works_on_stacks():
    mats = np.stack([np.eye(3).ravel(), np.diag([1.0, -1.0, -1.0]).ravel()])
    q = mat_to_wxyz(mats[None])
    assert q.shape == (1, 2, 4)
    np.testing.assert_allclose(q[0, 0], [1, 0, 0, 0])
    np.testing.assert_allclose(np.abs(q[0, 1]), [0, 1, 0, 0], atol=1e-12)


def test_capsule_mesh_is_closed_and_in_bounds():
    r, h = 0.05, 0.2
    v, f = capsule_mesh(r, h, n=16)
    assert f.max() < len(v)
    edges = Counter()
    for a, b, c in f:
        for e in ((a, b), (b, c), (c, a)):
            edges[tuple(sorted(e))] += 1
    assert set(edges.values()) == {2}, "every edge must be shared by exactly two triangles"
    radial = np.linalg.norm(v[:, :2], axis=1)
    assert radial.max() <= r + 1e-6
    assert np.abs(v[:, 2]).max() == pytest.approx(h + r, rel=1e-6)
    # Outward faces: the normals point away from the axis.
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    centre = v[f].mean(axis=1)
    nearest_axis = np.stack([np.zeros(len(f)), np.zeros(len(f)), np.clip(centre[:, 2], -h, h)], 1)
    assert np.all(np.einsum("ij,ij->i", n, centre - nearest_axis) > 0)


def test_initial_view_looks_across_a_path_from_above():
    path = np.stack([np.linspace(0, 4, 50), np.linspace(0, 4, 50), np.full(50, 0.1)], 1)
    pos, look = initial_view(path, margin=0.5)
    np.testing.assert_allclose(look[:2], [2, 2], atol=1e-9)
    side = (pos - look)[:2]
    assert abs(np.dot(side, [1, 1])) < 1e-6, "the camera looks across the path"
    assert pos[2] > look[2]
    far, _ = initial_view(path * 3, margin=0.5)
    assert np.linalg.norm(far - 3 * look) > np.linalg.norm(pos - look)


def test_initial_view_of_a_single_point():
    pos, look = initial_view(np.array([[1.0, 2.0, 0.0]]), margin=0.3)
    np.testing.assert_allclose(look, [1, 2, 0])
    assert np.linalg.norm(pos - look) >= 1.5


@pytest.mark.parametrize("kw", [{"max_frames": 0}, {"spring_opacity": 0.0}, {"spring_opacity": 2}])
def test_replay_options_are_validated(kw):
    with pytest.raises(SpringskinError):
        ReplayOptions(**kw)


# -- the recording -----------------------------------------------------------------------------
def names_of(scene, kind):
    return {m.get("name") for _, m in scene["messages"] if m["type"] == kind}


def test_scene_holds_robot_obstacles_floor_springs_and_paths(scene):
    created = {m.get("name") for _, m in scene["messages"]}
    for name in (
        "/floor",
        "/obstacles/ball",
        "/obstacles/crate",
        "/robots/bot0/chassis0",
        "/robots/bot0/wheel0",
        "/robots/bot0/link0",
        "/robots/bot0/tip0",
        "/robots/bot0/springs/front",
        "/robots/bot0/springs/tip",
        "/robots/bot0/planned_path",
        "/robots/bot0/executed_path",
        "/robots/bot0/controlled_point",
    ):
        assert name in created, f"{name} missing from the scene"
    assert "/floor" in names_of(scene, "GridMessage")
    assert "/robots/bot0/link0" in names_of(scene, "MeshMessage")  # the capsule


def test_spring_spheres_have_the_rest_length_as_radius(scene, recording):
    radii = {
        m["name"]: m["props"]["radius"]
        for _, m in scene["messages"]
        if m["type"] == "IcosphereMessage" and "/springs/" in m["name"]
    }
    np.testing.assert_allclose(
        [radii["/robots/bot0/springs/front"], radii["/robots/bot0/springs/tip"]],
        recording.robots[0].skin.rest_length,
    )


def test_moving_parts_move_and_standing_ones_do_not(scene):
    moved = Counter(
        m["name"] for t, m in scene["messages"] if m["type"] == "SetPositionMessage" and t > 0
    )
    assert moved["/obstacles/crate"] > 10, "the moving obstacle must move"
    assert moved["/robots/bot0/chassis0"] > 10
    assert moved["/robots/bot0/springs/front"] > 10
    assert moved["/obstacles/ball"] == 0
    assert moved["/floor"] == 0
    rotated = {
        m["name"] for t, m in scene["messages"] if m["type"] == "SetOrientationMessage" and t > 0
    }
    assert "/robots/bot0/link0" in rotated  # the arm swings
    assert "/robots/bot0/chassis0" not in rotated  # the base only slides


def test_spring_colour_follows_compression(scene, recording):
    name = "/robots/bot0/springs/front"
    initial = next(
        m["props"]["color"]
        for _, m in scene["messages"]
        if m["type"] == "IcosphereMessage" and m["name"] == name
    )
    changes = [
        (t, m["updates"]["color"])
        for t, m in scene["messages"]
        if m["type"] == "SceneNodeUpdateMessage" and m["name"] == name and "color" in m["updates"]
    ]
    assert changes, "the spring's colour never changes"
    run = recording.robots[0]
    c = compression(run.rec["distance"][:, 0], run.skin.rest_length[0])
    k = int(np.argmax(c))  # the most compressed tick
    assert c[k] > 0.5
    t_k = recording.t[k]
    shown = initial
    for t, colour in changes:
        if t <= t_k + 1e-9:
            shown = colour
    expected = compression_rgb(np.round(c[k] * 20) / 20)
    assert np.abs(np.array(shown, float) - expected).max() <= 40
    assert tuple(initial) == IDLE_RGB


def test_timeline_spans_the_recording(scene, recording):
    end = recording.replay["t"][-1]
    assert scene["durationSeconds"] == pytest.approx(end + 0.5, abs=1e-6)
    times = [t for t, _ in scene["messages"]]
    assert times == sorted(times)


def test_long_recordings_are_subsampled(recording):
    full = decode_scene(replay_scene_bytes(recording))
    few = decode_scene(replay_scene_bytes(recording, ReplayOptions(max_frames=10)))
    assert len(few["messages"]) < len(full["messages"]) / 3
    assert few["durationSeconds"] == pytest.approx(full["durationSeconds"])


def test_two_robots_share_one_scene():
    rec = scripted_recording(n_robots=2, duration=1.0)
    scene = decode_scene(replay_scene_bytes(rec))
    created = {m.get("name") for _, m in scene["messages"]}
    for i in (0, 1):
        assert f"/robots/bot{i}/chassis{i}" in created
        assert f"/robots/bot{i}/springs/front" in created
        assert f"/robots/bot{i}/planned_path" in created


def test_replay_html_is_a_whole_page_with_the_scene_inside(recording):
    page = replay_html(recording, ReplayOptions(max_frames=20))
    assert page.lstrip().lower().startswith("<!doctype html")
    parts = split_viser_html(page)
    assert parts is not None
    client, data = parts
    scene = decode_scene(base64.b64decode(data))
    assert "/robots/bot0/springs/front" in {m.get("name") for _, m in scene["messages"]}
    assert "__SPRINGSKIN_REPLAY_DATA__" in client


def test_recording_without_frames_is_an_error(recording):
    empty = scripted_recording(duration=0.05)
    for k in ("t", "geom_pos", "geom_mat"):
        empty.replay[k] = empty.replay[k][:0]
    with pytest.raises(SpringskinError, match="no replay frame"):
        replay_scene_bytes(empty)
