"""An MP4 of a run, rendered with MuJoCo's offscreen renderer (optional ``video`` extra).

Every replay frame of the recording is drawn from the world model with the recorded geom poses
put straight into the scene (no physics is re-run), plus each sensor's spring as a translucent
sphere coloured by its compression, the planned and executed paths and the time. The camera
follows the robots. Frames go to ffmpeg through ``imageio-ffmpeg`` (which ships its own
ffmpeg binary) as H.264.

The OpenGL context is made offscreen: the backend named by ``MUJOCO_GL`` when it is set,
otherwise EGL then OSMesa (and GLFW first when a display is there). When none works,
:func:`write_video` raises a :class:`~springskin.errors.SpringskinError` that says what was
tried.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from springskin.errors import SpringskinError
from springskin.report.replay import (
    EXECUTED_RGB,
    PLANNED_RGB,
    compression,
    compression_rgb,
    spring_alpha,
)
from springskin.sim.recorder import Recording

if TYPE_CHECKING:
    from rich.console import Console

__all__ = ["write_video", "gl_context", "VIDEO_SIZE"]

#: Default frame size (width, height) [px]; both multiples of 16 for H.264.
VIDEO_SIZE = (1024, 576)
_PATH_SEGMENTS = 160
_IDLE_ALPHA = 0.035  # an idle spring: faint, so that many of them still let the robot show
_PLANE = int(mujoco.mjtGeom.mjGEOM_PLANE)


def _backend_names() -> list[str]:
    asked = os.environ.get("MUJOCO_GL", "").strip().lower()
    if asked in ("egl", "osmesa", "glfw", "glx"):
        return ["glfw" if asked == "glx" else asked]
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return ["glfw", "egl", "osmesa"]
    return ["egl", "osmesa"]


def _context_class(name: str) -> Callable[[int, int], Any]:
    if name == "egl":
        from mujoco.egl import GLContext
    elif name == "osmesa":
        from mujoco.osmesa import GLContext
    else:
        from mujoco.glfw import GLContext
    return GLContext  # type: ignore[no-any-return]


def gl_context(width: int, height: int) -> Any:
    """A current offscreen OpenGL context of the given size, from the first backend that works.

    Raises:
        SpringskinError: no backend could make a context.
    """
    tried = []
    for name in _backend_names():
        try:
            ctx = _context_class(name)(width, height)
            ctx.make_current()
            return ctx
        except Exception as err:  # noqa: BLE001 - every backend fails in its own way
            tried.append(f"{name}: {type(err).__name__}: {err}".strip())
    raise SpringskinError(
        "offscreen rendering is unavailable, so no video can be made ("
        + "; ".join(tried)
        + "). On a machine without a display set MUJOCO_GL=egl (or osmesa) and make sure "
        "libEGL (or libOSMesa) is installed."
    )


def _encoder(path: Path, size: tuple[int, int], fps: float) -> Any:
    try:
        import imageio_ffmpeg
    except ImportError as err:
        raise SpringskinError(
            "the video needs the 'video' extra: pip install 'springskin[video]' "
            "(it brings imageio-ffmpeg)"
        ) from err
    writer = imageio_ffmpeg.write_frames(
        str(path),
        size,
        fps=fps,
        codec="libx264",
        quality=7,
        pix_fmt_out="yuv420p",
        macro_block_size=16,
        ffmpeg_log_level="error",
    )
    writer.send(None)
    return writer


def _add_geom(scene: Any, gtype: int, size: Any, pos: Any, rgba: Any) -> Any | None:
    if scene.ngeom >= scene.maxgeom:
        return None
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        g,
        gtype,
        np.asarray(size, float),
        np.asarray(pos, float),
        np.eye(3).ravel(),
        np.asarray(rgba, np.float32),
    )
    g.category = int(mujoco.mjtCatBit.mjCAT_DECOR)
    scene.ngeom += 1
    return g


def _add_line(scene: Any, a: np.ndarray, b: np.ndarray, rgba: Any, width: float) -> None:
    g = _add_geom(scene, int(mujoco.mjtGeom.mjGEOM_LINE), np.zeros(3), np.zeros(3), rgba)
    if g is not None:
        mujoco.mjv_connector(g, int(mujoco.mjtGeom.mjGEOM_LINE), width, a, b)


def _path_points(p: np.ndarray) -> np.ndarray:
    p = np.asarray(p, float)
    p = p[np.all(np.isfinite(p), axis=1)]
    if len(p) > _PATH_SEGMENTS + 1:
        p = p[np.linspace(0, len(p) - 1, _PATH_SEGMENTS + 1).round().astype(int)]
    return p


def _rgba(rgb: tuple[int, int, int] | np.ndarray, alpha: float) -> np.ndarray:
    return np.array([*(np.asarray(rgb, float) / 255.0), alpha], np.float32)


def write_video(
    recording: Recording,
    path: str | Path,
    console: Console | None = None,
    *,
    size: tuple[int, int] = VIDEO_SIZE,
) -> Path:
    """Render a recording's replay frames to an MP4 file.

    Args:
        recording: a :class:`springskin.sim.recorder.Recording` (its ``world.model``, ``replay``
            frames and robots' ``rec`` signals are used).
        path: the ``.mp4`` file to write.
        console: a :class:`rich.console.Console` for a progress bar, or None.
        size: (width, height) [px], multiples of 16.

    Returns:
        The path written.

    Raises:
        SpringskinError: rendering or encoding is unavailable, or the recording holds no frame.
    """
    path = Path(path)
    width, height = (int(s) for s in size)
    if width % 16 or height % 16 or width <= 0 or height <= 0:
        raise SpringskinError(f"video size must be positive multiples of 16, got {size}")
    rep = recording.replay
    frame_t = np.asarray(rep["t"], float)
    if len(frame_t) == 0:
        raise SpringskinError("the recording holds no replay frame")
    fps = 30.0
    if len(frame_t) > 1:
        fps = float(np.clip(1.0 / np.median(np.diff(frame_t)), 1.0, 120.0))
    model = copy.deepcopy(recording.world.model)
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)

    ctx = gl_context(width, height)
    try:
        _render(recording, model, data, path, (width, height), fps, console)
    finally:
        ctx.free()
    return path


def _render(
    recording: Recording,
    model: mujoco.MjModel,
    data: mujoco.MjData,
    path: Path,
    size: tuple[int, int],
    fps: float,
    console: Console | None,
) -> None:
    width, height = size
    rep = recording.replay
    frame_t = np.asarray(rep["t"], float)
    gpos = np.asarray(rep["geom_pos"], float)
    gmat = np.asarray(rep["geom_mat"], float)
    owner = np.asarray(rep["geom_owner"]).astype(int)
    t_s = float(recording.scenario.t_s)
    ticks = np.clip(np.round(frame_t / t_s).astype(int), 0, len(recording.t) - 1)
    robot_geoms = owner >= 0
    if not robot_geoms.any():
        robot_geoms = np.asarray(rep["geom_type"]).astype(int) != _PLANE

    con = mujoco.MjrContext(model, int(mujoco.mjtFontScale.mjFONTSCALE_150))
    mujoco.mjr_setBuffer(int(mujoco.mjtFramebuffer.mjFB_OFFSCREEN), con)
    scene = mujoco.MjvScene(model, maxgeom=model.ngeom + 4000)
    # Shadows cost three quarters of the frame time of a software renderer: off.
    scene.flags[int(mujoco.mjtRndFlag.mjRND_SHADOW)] = 0
    opt = mujoco.MjvOption()
    cam = mujoco.MjvCamera()
    cam.type = int(mujoco.mjtCamera.mjCAMERA_FREE)
    cam.azimuth, cam.elevation = 120.0, -28.0
    rect = mujoco.MjrRect(0, 0, width, height)
    rgb = np.zeros((height, width, 3), np.uint8)

    robots = []
    for run in recording.robots:
        rec = run.rec
        r_k = np.asarray(run.skin.rest_length, float)
        c = compression(np.asarray(rec["distance"], float)[ticks], r_k)
        robots.append(
            (
                r_k,
                np.asarray(rec["sensor_pos"], float),
                compression_rgb(c),
                spring_alpha(c, _IDLE_ALPHA),
                _path_points(rec["x_d"]),
                _path_points(rec["x"]),
                np.asarray(rec["x_d"], float)[ticks],
                np.asarray(rec["x"], float)[ticks],
            )
        )
    name = recording.scenario.name
    controllers = ", ".join(dict.fromkeys(recording.controller_names))

    writer = _encoder(path, size, fps)
    progress = None
    if console is not None:
        from rich.progress import Progress

        progress = Progress(console=console, transient=True)
        task = progress.add_task("video", total=len(frame_t))
        progress.start()
    lookat = None
    try:
        for f in range(len(frame_t)):
            data.geom_xpos[:] = gpos[f]
            data.geom_xmat[:] = gmat[f]
            pts = gpos[f][robot_geoms]
            centre = pts.mean(axis=0)
            spread = float(np.max(np.linalg.norm(pts - centre, axis=1), initial=0.0))
            lookat = centre if lookat is None else 0.9 * lookat + 0.1 * centre
            cam.lookat[:] = lookat
            cam.distance = max(3.0, 2.5 * spread + 2.0)
            mujoco.mjv_updateScene(
                model, data, opt, None, cam, int(mujoco.mjtCatBit.mjCAT_ALL), scene
            )
            for r_k, spos, colours, alpha, plan, done, xd, x in robots:
                for k in range(len(r_k)):
                    _add_geom(
                        scene,
                        int(mujoco.mjtGeom.mjGEOM_SPHERE),
                        [r_k[k], 0, 0],
                        spos[f, k],
                        _rgba(colours[f, k], float(alpha[f, k])),
                    )
                for pts_, colour in ((plan, PLANNED_RGB), (done, EXECUTED_RGB)):
                    for a, b in zip(pts_[:-1], pts_[1:], strict=True):
                        _add_line(scene, a, b, _rgba(colour, 1.0), 3.0)
                for p, colour in ((xd, PLANNED_RGB), (x, EXECUTED_RGB)):
                    if np.all(np.isfinite(p[f])):
                        _add_geom(
                            scene,
                            int(mujoco.mjtGeom.mjGEOM_SPHERE),
                            [0.035, 0, 0],
                            p[f],
                            _rgba(colour, 1.0),
                        )
            mujoco.mjr_render(rect, scene, con)
            mujoco.mjr_overlay(
                int(mujoco.mjtFont.mjFONT_NORMAL),
                int(mujoco.mjtGridPos.mjGRID_TOPLEFT),
                rect,
                f"{name}  {controllers}",
                f"t = {frame_t[f]:.2f} s",
                con,
            )
            mujoco.mjr_readPixels(rgb, None, rect, con)
            writer.send(np.ascontiguousarray(rgb[::-1]).tobytes())
            if progress is not None:
                progress.update(task, advance=1)
    finally:
        writer.close()
        if progress is not None:
            progress.stop()
        con.free()
