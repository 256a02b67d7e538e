"""The MP4 of a run (the optional ``video`` extra), and its errors."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from report_runs import scripted_recording

from springskin.errors import SpringskinError
from springskin.report import video


def ffmpeg() -> str:
    imageio_ffmpeg = pytest.importorskip(
        "imageio_ffmpeg", reason="the video tests need the video extra (imageio-ffmpeg)"
    )
    return imageio_ffmpeg.get_ffmpeg_exe()


def decode(path, size):
    """All frames of a video as an array (F, H, W, 3)."""
    out = subprocess.run(
        [
            ffmpeg(),
            "-loglevel",
            "error",
            "-i",
            str(path),
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-",
        ],
        check=True,
        capture_output=True,
    ).stdout
    w, h = size
    return np.frombuffer(out, np.uint8).reshape(-1, h, w, 3)


def rendering_available() -> bool:
    try:
        video.gl_context(16, 16).free()
    except SpringskinError:
        return False
    return True


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    ffmpeg()
    if not rendering_available():
        pytest.skip("no offscreen OpenGL here (EGL or OSMesa); the error is tested below")
    rec = scripted_recording(duration=1.0)
    path = tmp_path_factory.mktemp("video") / "replay.mp4"
    size = (320, 176)
    assert video.write_video(rec, path, size=size) == path
    return rec, path, size


def test_video_has_one_frame_per_replay_frame(clip):
    rec, path, size = clip
    frames = decode(path, size)
    assert len(frames) == len(rec.replay["t"])


def test_video_frames_show_a_moving_scene(clip, tmp_path):
    _, path, size = clip
    frames = decode(path, size).astype(float)
    assert frames[0].std() > 10, "the first frame looks blank"
    assert np.abs(frames[-1] - frames[0]).mean() > 1.0, "nothing moves in the video"
    # Keep one frame for a person to look at.
    from PIL import Image
    from report_browser import SHOTS

    SHOTS.mkdir(parents=True, exist_ok=True)
    Image.fromarray(frames[len(frames) // 2].astype(np.uint8)).save(SHOTS / "video-frame.png")


def test_video_with_a_console_shows_progress(tmp_path):
    from rich.console import Console

    ffmpeg()
    if not rendering_available():
        pytest.skip("no offscreen OpenGL here")
    console = Console(file=open(tmp_path / "log.txt", "w"), force_terminal=False)  # noqa: SIM115
    path = video.write_video(
        scripted_recording(duration=0.2), tmp_path / "v.mp4", console, size=(160, 96)
    )
    console.file.close()
    assert path.stat().st_size > 0


def test_no_rendering_backend_gives_a_clear_error(monkeypatch, tmp_path):
    def broken(name):
        def make(w, h):
            raise RuntimeError(f"{name} cannot start here")

        return make

    monkeypatch.setattr(video, "_context_class", broken)
    monkeypatch.setenv("MUJOCO_GL", "egl")
    with pytest.raises(SpringskinError) as err:
        video.write_video(scripted_recording(duration=0.2), tmp_path / "v.mp4", size=(160, 96))
    msg = str(err.value)
    assert "offscreen rendering is unavailable" in msg
    assert "egl: RuntimeError: egl cannot start here" in msg
    assert "MUJOCO_GL" in msg
    assert not (tmp_path / "v.mp4").exists()


def test_backends_tried_follow_the_environment(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    assert video._backend_names() == ["egl", "osmesa"]
    monkeypatch.setenv("DISPLAY", ":0")
    assert video._backend_names()[0] == "glfw"
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert video._backend_names() == ["osmesa"]


def test_missing_encoder_gives_a_clear_error(monkeypatch, tmp_path):
    if not rendering_available():
        pytest.skip("no offscreen OpenGL here")
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    with pytest.raises(SpringskinError, match=r"springskin\[video\]"):
        video.write_video(scripted_recording(duration=0.2), tmp_path / "v.mp4", size=(160, 96))


@pytest.mark.parametrize("size", [(100, 96), (160, 0), (-16, 96)])
def test_bad_size_is_an_error(size, tmp_path):
    with pytest.raises(SpringskinError, match="multiples of 16"):
        video.write_video(scripted_recording(duration=0.2), tmp_path / "v.mp4", size=size)
