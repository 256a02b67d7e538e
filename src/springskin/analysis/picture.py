"""A picture of a robot with its sensor skin, and its joints (for ``springskin model``).

The picture shows the robot at a configuration q from two views side by side, a perspective
view and an orthographic side view (the x-z plane), with every sensor point and its outward
normal; the perspective view names each sensor. Sensors facing away from a view are drawn
faded so that the visible side reads clearly. Rendering uses matplotlib's Agg canvas
directly, never pyplot's global state.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from matplotlib.figure import Figure

from springskin.analysis.draw3d import (
    draw_geoms,
    draw_model,
    draw_sensors,
    geom_colours,
    geom_mesh,
    set_equal_aspect,
)
from springskin.errors import SpringskinError
from springskin.robot.coupled import kinematics_for
from springskin.robot.resolve import RobotModel, resolve_robot
from springskin.robot.skin import Skin

__all__ = ["model_picture", "joint_table", "joint_limits", "VIEWS"]

#: The two views: (title, elevation [deg], azimuth [deg], projection).
VIEWS: tuple[tuple[str, float, float, str], ...] = (
    ("perspective", 24.0, -58.0, "persp"),
    ("side (x-z)", 0.0, -90.0, "ortho"),
)

_FRONT = np.array([0.12, 0.44, 0.86, 1.0])  # sensors facing the viewer
_BACK = np.array([0.12, 0.44, 0.86, 0.3])  # sensors facing away
_FLOOR_RGBA = np.array([0.86, 0.86, 0.84, 1.0])
_SIZE_PX = (1000, 800)
_DPI = 100


def joint_table(robot: str | Path | RobotModel = "youbot") -> list[tuple[str, str, float, float]]:
    """The robot's joints as read from its model.

    Args:
        robot: a shipped model name, an MJCF/URDF path or a resolved robot.

    Returns:
        One row ``(name, type, lower, upper)`` per joint in q order; limits in degrees for
        hinges and metres for slides, ``-inf``/``inf`` where the joint is unlimited.
    """
    info = resolve_robot(robot).info
    rows = []
    for name, kind, lo, hi in zip(
        info.joint_names, info.joint_types, info.q_min, info.q_max, strict=True
    ):
        if kind == "hinge":
            lo, hi = np.rad2deg(lo), np.rad2deg(hi)
        rows.append((name, kind, float(lo), float(hi)))
    return rows


def joint_limits(robot: str = "youbot") -> list[tuple[str, str, float, float, float]]:
    """The robot's joints with their limits in SI units and their default speed limits.

    Args:
        robot: a shipped model name or a robot file.

    Returns:
        One row ``(name, type, lower, upper, speed limit)`` per joint in q order: position
        limits in rad for hinges and m for slides (``-inf``/``inf`` where unlimited), speed
        limits in rad/s or m/s (the model's, as :func:`springskin.robot.resolve.resolve_robot`
        reads them).
    """
    rm = resolve_robot(robot)
    info, speeds = rm.info, rm.qdot_max
    return [
        (name, kind, float(lo), float(hi), float(v))
        for name, kind, lo, hi, v in zip(
            info.joint_names, info.joint_types, info.q_min, info.q_max, speeds, strict=True
        )
    ]


def _view_direction(elev: float, azim: float) -> np.ndarray:
    """Unit vector from the scene towards a matplotlib 3D camera."""
    e, a = np.deg2rad(elev), np.deg2rad(azim)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def model_picture(
    robot: str | Path | RobotModel = "youbot",
    skin: Skin | None = None,
    q: np.ndarray | None = None,
    *,
    out: Path | str,
    tof: Any = None,
    cone_length: float = 0.25,
) -> Path:
    """Write a PNG (1000 x 800 px) of the robot at q with its sensors and their normals.

    With a time-of-flight model (``tof``) each sensor's zones are drawn as cones: the zone
    grid's edges from the sensor out to ``cone_length`` (:func:`springskin.sensing.system.
    zone_cones`).

    Args:
        robot: a shipped model name, an MJCF/URDF path or a resolved robot.
        skin: the sensor skin to draw; None draws the robot alone.
        q: joint values (n,) [m, rad]; default zeros (moved into the joint limits).
        out: the PNG file to write (its folder is created).
        tof: a :class:`springskin.sensing.tof.ToFSpec`, or None for no cones.
        cone_length: length of the drawn cones [m].

    Returns:
        The path written.

    Raises:
        SpringskinError: q has the wrong length or is not finite.
        InvalidName: the robot or a skin link is unknown.
    """
    rm = resolve_robot(robot)
    model, info = rm.model, rm.info
    q = np.clip(np.zeros(info.n), info.q_min, info.q_max) if q is None else np.asarray(q, float)
    if q.shape != (info.n,) or not np.all(np.isfinite(q)):
        raise SpringskinError(
            f"expected q as {info.n} finite joint values for {info.name}, "
            f"got {np.asarray(q).tolist()}"
        )
    data = mujoco.MjData(model)
    data.qpos[:] = rm.full_q(q)  # mimic followers placed
    mujoco.mj_kinematics(model, data)
    if skin is not None and len(skin) > 0:
        pts = kinematics_for(rm).sensor_points(q, skin)
        sensor_pos, sensor_n = pts.pos, pts.normal
    else:
        sensor_pos, sensor_n = np.zeros((0, 3)), np.zeros((0, 3))

    visible = np.flatnonzero(geom_colours(model)[:, 3] > 0)
    robot_pts = [
        geom_mesh(
            int(model.geom_type[g]), model.geom_size[g], data.geom_xpos[g], data.geom_xmat[g]
        )[0].reshape(-1, 3)
        for g in visible
    ]
    reach = cone_length if tof is not None else 0.06
    extent = np.vstack([*robot_pts, sensor_pos, sensor_pos + reach * sensor_n])
    # A floor patch a little larger than the robot's footprint.
    lo, hi = extent[:, :2].min(axis=0) - 0.08, extent[:, :2].max(axis=0) + 0.08
    floor_pos = np.array([[(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.0]])
    floor_size = [[(hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2, 0.0]]
    floor_corners = np.array([[lo[0], lo[1], 0.0], [hi[0], hi[1], 0.0]])

    fig = Figure(figsize=(_SIZE_PX[0] / _DPI, _SIZE_PX[1] / _DPI), dpi=_DPI)
    for i, (title, elev, azim, proj) in enumerate(VIEWS):
        ax = fig.add_subplot(1, len(VIEWS), i + 1, projection="3d")
        ax.computed_zorder = False  # floor, then the robot (depth-sorted), then the sensors
        if elev > 0:
            draw_geoms(ax, [0], floor_size, floor_pos, [np.eye(3)], [_FLOOR_RGBA])
        draw_model(ax, model, data, visible)
        if len(sensor_pos):
            facing = sensor_n @ _view_direction(elev, azim) >= 0
            colours = np.where(facing[:, None], _FRONT, _BACK)
            draw_sensors(ax, sensor_pos, sensor_n, length=0.06, colors=colours)
            if tof is not None:
                from mpl_toolkits.mplot3d.art3d import Line3DCollection

                from springskin.sensing.system import zone_cones

                segs = zone_cones(sensor_pos, sensor_n, tof, cone_length)
                ax.add_collection3d(
                    Line3DCollection(segs, colors=[(0.12, 0.44, 0.86, 0.35)], linewidths=0.5)
                )
            if i == 0 and skin is not None:  # the sensors' names, at the tips of their normals
                for k, nm in enumerate(skin.names):
                    tip = sensor_pos[k] + 0.075 * sensor_n[k]
                    ax.text(
                        *tip,
                        nm,
                        fontsize=6.5,
                        color="0.05" if facing[k] else "0.45",
                        ha="center",
                        va="center",
                        zorder=10,
                        bbox={
                            "boxstyle": "round,pad=0.12",
                            "fc": "white",
                            "ec": "none",
                            "alpha": 0.75,
                        },
                    )
        set_equal_aspect(ax, np.vstack([extent, floor_corners]), margin=0.03, zoom=0.88)
        ax.view_init(elev=elev, azim=azim)
        ax.set_proj_type(proj)
        ax.set_title(title, fontsize=11)
        ax.set_xlabel("x [m]", fontsize=8, labelpad=6)
        ax.set_ylabel("y [m]", fontsize=8)
        ax.set_zlabel("z [m]", fontsize=8, labelpad=6)
        ax.tick_params(labelsize=7)
        if elev == 0.0 and azim == -90.0:  # y points into the page: its ticks only clutter
            ax.set_yticks([])
            ax.set_ylabel("")
            ax.xaxis.labelpad = 14
    name = "no skin" if skin is None else f"skin {skin.name}"
    if tof is not None:
        r, c = tof.zones
        name += f", {tof.kind} zones ({r}x{c}, {tof.fov_deg:g}°) to {cone_length:g} m"
    n_sensors = 0 if skin is None else len(skin)
    fig.suptitle(f"{info.name}: {name}, N = {n_sensors}", fontsize=14)
    fig.text(
        0.5,
        0.03,
        "q = [" + ", ".join(f"{v:.3g}" for v in q) + "]  (slides in m, hinges in rad)",
        ha="center",
        fontsize=9,
        color="0.3",
    )
    fig.subplots_adjust(left=0.02, right=0.98, top=0.95, bottom=0.06, wspace=0.05)
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=_DPI)
    return path
