r"""``run.mcap``: a run as ROS 2 messages in an MCAP file, for Foxglove, RViz and rosbag2.

The file is written from a run's :class:`~springskin.sim.recorder.Recording` alone (its
signals, skins, scenario and the world's compiled model, through which the recorded joint
positions give every link's and sensor's pose), never from live simulator objects, so a run can
be converted again from its folder (:func:`write_mcap_from_dir`). Messages use the ``cdr``
encoding with ``ros2msg`` schemas (the definitions of ROS 2 Kilted, embedded in
:mod:`springskin.report._msgdefs`; schema names as rosbag2 writes them,
``sensor_msgs/msg/JointState``), so writing needs the ``mcap`` and ``mcap-ros2-support``
packages only, no ROS 2 installation.

Topics, per robot ``R`` (times are the simulated time, from 0 s), every ``1/rate_hz``:

* ``/R/joint_states`` (``sensor_msgs/JointState``): measured positions and velocities.
* ``/R/commands`` (``std_msgs/Float64MultiArray``, what ros2_control's forward velocity
  controller takes): the commanded joint velocities.
* ``/R/skin/<sensor>`` (``sensor_msgs/Range``), one per sensor, in frame ``R/skin/<sensor>``
  whose x axis is the sensor's axis. ``range`` follows REP 117: ``+inf`` when nothing is seen,
  ``NaN`` for a failed reading.
* ``/R/diagnostics`` (``diagnostic_msgs/DiagnosticArray``): σ [m²], λ, the closest reading
  [m], the active (compressed) sensors; level WARN while a spring is compressed.

And for the whole scene:

* ``/tf`` (``tf2_msgs/TFMessage``): ``world`` to every link of every robot (``R/<link>``,
  from the recorded joint positions through the robot's kinematics) and to every sensor frame.
* ``/markers`` (``visualization_msgs/MarkerArray``): the obstacles (namespace ``obstacles``,
  moving ones where they were), each sensor's spring as a sphere of radius :math:`r_k`
  (namespace ``springs``, green when idle to red when fully compressed), and, in the first
  message, each robot's planned path (namespace ``path``, a line strip).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from springskin.errors import McapUnavailable, SpringskinError
from springskin.report._msgdefs import MSGDEFS
from springskin.sim.recorder import Recording
from springskin.sim.scenario import Scenario

__all__ = [
    "DEFAULT_RATE_HZ",
    "McapUnavailable",
    "schema_name",
    "topics",
    "write_mcap",
    "write_mcap_from_dir",
]

#: Messages per second on every topic, by default [Hz].
DEFAULT_RATE_HZ = 50.0
WORLD = "world"


def _stamp(t: float) -> dict[str, int]:
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _header(t: float, frame: str) -> dict[str, Any]:
    return {"stamp": _stamp(t), "frame_id": frame}


def _quat_x_to(n: np.ndarray) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) turning the x axis onto the unit vector ``n``."""
    n = np.asarray(n, float)
    n = n / max(np.linalg.norm(n), 1e-12)
    w = 1.0 + n[0]
    if w < 1e-9:  # n = -x: half a turn about z
        return (0.0, 0.0, 0.0, 1.0)
    v = np.array([w, 0.0, -n[2], n[1]])  # [1 + x.n, x cross n]
    v /= np.linalg.norm(v)
    return tuple(float(c) for c in v)  # type: ignore[return-value]


def _pose(pos: np.ndarray, quat: tuple[float, ...] | np.ndarray) -> dict[str, Any]:
    return {
        "position": {"x": float(pos[0]), "y": float(pos[1]), "z": float(pos[2])},
        "orientation": {
            "w": float(quat[0]),
            "x": float(quat[1]),
            "y": float(quat[2]),
            "z": float(quat[3]),
        },
    }


def _euler_quat(euler_deg: tuple[float, float, float]) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_euler2Quat(q, np.deg2rad(np.asarray(euler_deg, float)), "xyz")
    return q


@dataclass
class _RobotFrames:
    """What a robot contributes to the file, read from the recording."""

    name: str
    joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    link_bodies: np.ndarray  # (L,) world body ids of the links
    sensor_names: tuple[str, ...]
    sensor_bodies: np.ndarray  # (N,) world body id of each sensor's link
    sensor_offset: np.ndarray  # (N, 3) in the link's frame
    sensor_normal: np.ndarray  # (N, 3) in the link's frame
    qpos_adr: np.ndarray  # (n,) in the world's qpos
    rest_length: np.ndarray
    threshold: np.ndarray
    max_range: np.ndarray
    fov: float


def _robots(recording: Recording) -> list[_RobotFrames]:
    scn = recording.scenario
    out = []
    for r in recording.robots:
        out.append(
            _RobotFrames(
                name=r.name,
                joint_names=r.joint_names,
                link_names=r.link_names,
                link_bodies=np.array([r.bodies[lk] for lk in r.link_names], int),
                sensor_names=r.skin.names,
                sensor_bodies=np.array([r.bodies[lk] for lk in r.skin.links], int),
                sensor_offset=np.asarray(r.skin.positions, float).reshape(-1, 3),
                sensor_normal=np.asarray(r.skin.normals, float).reshape(-1, 3),
                qpos_adr=np.asarray(r.qpos_adr, int),
                rest_length=np.asarray(r.skin.rest_length, float),
                threshold=np.asarray(r.skin.threshold, float),
                max_range=np.asarray(r.skin.range, float),
                fov=float(np.deg2rad(min(scn.sensor_model.fov_deg, 360.0))),
            )
        )
    return out


def topics(scn: Scenario, sensor_names: dict[str, tuple[str, ...]]) -> dict[str, str]:
    """Every topic the file holds and its message type.

    Args:
        scn: the scenario.
        sensor_names: robot name -> its sensors' names.
    """
    out = {"/tf": "tf2_msgs/TFMessage", "/markers": "visualization_msgs/MarkerArray"}
    for r in scn.robot:
        out[f"/{r.name}/joint_states"] = "sensor_msgs/JointState"
        out[f"/{r.name}/commands"] = "std_msgs/Float64MultiArray"
        out[f"/{r.name}/diagnostics"] = "diagnostic_msgs/DiagnosticArray"
        for s in sensor_names[r.name]:
            out[f"/{r.name}/skin/{s}"] = "sensor_msgs/Range"
    return out


def schema_name(typ: str) -> str:
    """The schema name rosbag2 and Foxglove use: ``pkg/msg/Type`` for ``pkg/Type``."""
    pkg, name = typ.split("/")
    return f"{pkg}/msg/{name}"


def _color(r: float, g: float, b: float, a: float) -> dict[str, float]:
    return {"r": float(r), "g": float(g), "b": float(b), "a": float(a)}


def _marker(
    t: float, ns: str, mid: int, kind: int, pose: dict[str, Any], scale: tuple, color: dict
) -> dict[str, Any]:
    return {
        "header": _header(t, WORLD),
        "ns": ns,
        "id": mid,
        "type": kind,
        "action": 0,
        "pose": pose,
        "scale": {"x": float(scale[0]), "y": float(scale[1]), "z": float(scale[2])},
        "color": color,
        "lifetime": {"sec": 0, "nanosec": 0},
        "frame_locked": False,
        "points": [],
        "colors": [],
        "texture_resource": "",
        "texture": {"header": _header(t, ""), "format": "", "data": b""},
        "uv_coordinates": [],
        "text": "",
        "mesh_resource": "",
        "mesh_file": {"filename": "", "data": b""},
        "mesh_use_embedded_materials": False,
    }


SPHERE, CUBE, CYLINDER, LINE_STRIP = 2, 1, 3, 4


def _obstacle_markers(scn: Scenario, t: float, moving_pos: np.ndarray) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    j = 0
    for o in scn.obstacle:
        pos = np.asarray(o.pos, float)
        if o.motion is not None:
            pos = moving_pos[j] if len(moving_pos) else pos
            j += 1
        s = o.size
        if o.type == "sphere":
            kind, scale = SPHERE, (2 * s[0],) * 3
        elif o.type == "box":
            kind, scale = CUBE, (2 * s[0], 2 * s[1], 2 * s[2])
        elif o.type in ("cylinder", "capsule"):
            kind, scale = CYLINDER, (2 * s[0], 2 * s[0], 2 * s[1])
        else:  # plane: a thin slab below its surface
            kind, scale = CUBE, (2 * s[0], 2 * s[1], 0.002)
        color = _color(*o.rgba)
        out.append(
            _marker(t, "obstacles", len(out), kind, _pose(pos, _euler_quat(o.euler)), scale, color)
        )
    for tb in scn.table:
        q = _euler_quat((0.0, 0.0, tb.yaw_deg))
        c, sn = np.cos(np.deg2rad(tb.yaw_deg)), np.sin(np.deg2rad(tb.yaw_deg))
        hx, hy = tb.top[0] / 2, tb.top[1] / 2
        top = np.array([tb.pos[0], tb.pos[1], tb.height - tb.thickness / 2])
        color = _color(*tb.rgba)
        out.append(
            _marker(
                t, "obstacles", len(out), CUBE, _pose(top, q), (2 * hx, 2 * hy, tb.thickness), color
            )
        )
        leg_h = tb.height - tb.thickness
        inset = 2 * tb.leg_radius
        for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            lx, ly = sx * (hx - inset), sy * (hy - inset)
            p = np.array([tb.pos[0] + c * lx - sn * ly, tb.pos[1] + sn * lx + c * ly, leg_h / 2])
            d = 2 * tb.leg_radius
            out.append(
                _marker(t, "obstacles", len(out), CYLINDER, _pose(p, q), (d, d, leg_h), color)
            )
    return out


def _frames(T: int, t_s: float, duration: float, rate_hz: float) -> np.ndarray:
    if rate_hz <= 0:
        raise SpringskinError(f"MCAP rate must be positive, got {rate_hz} Hz")
    every = max(1, int(round(1.0 / (rate_hz * t_s))))
    return np.arange(0, T, every)


def _messages(
    recording: Recording, rate_hz: float
) -> Iterator[tuple[str, str, float, dict[str, Any]]]:
    """(topic, type, time, message) in time order."""
    scn = recording.scenario
    arrays = recording.arrays()
    t_all = np.asarray(arrays["t"], float)
    robots = _robots(recording)
    # the links' poses: the recorded joint positions through the world's own model
    wm = mujoco.MjModel.from_binary_path("world.mjb", {"world.mjb": recording.world.mjb})
    wd = mujoco.MjData(wm)
    obstacle_pos = np.asarray(arrays.get("obstacle_pos", np.zeros((len(t_all), 0, 3))))
    ident = (1.0, 0.0, 0.0, 0.0)
    for fi, k in enumerate(_frames(len(t_all), scn.t_s, scn.duration, rate_hz)):
        t = float(t_all[k])
        transforms: list[dict[str, Any]] = []
        markers: list[dict[str, Any]] = _obstacle_markers(
            scn, t, obstacle_pos[k] if obstacle_pos.ndim == 3 and len(obstacle_pos) else []
        )
        for rb in robots:
            R = rb.name
            q = np.asarray(arrays[f"{R}/q"][k], float)
            qdot = np.asarray(arrays[f"{R}/qdot"][k], float)
            yield (
                f"/{R}/joint_states",
                "sensor_msgs/JointState",
                t,
                {
                    "header": _header(t, ""),
                    "name": list(rb.joint_names),
                    "position": q.tolist(),
                    "velocity": qdot.tolist(),
                    "effort": [],
                },
            )
            cmd = np.asarray(arrays[f"{R}/qdot_cmd"][k], float)
            yield (
                f"/{R}/commands",
                "std_msgs/Float64MultiArray",
                t,
                {"layout": {"dim": [], "data_offset": 0}, "data": cmd.tolist()},
            )
            dist = np.asarray(arrays[f"{R}/distance"][k], float)
            failed = np.asarray(arrays[f"{R}/failed"][k], bool)
            for j, s in enumerate(rb.sensor_names):
                d = dist[j]
                rng = float("nan") if failed[j] else (float(d) if np.isfinite(d) else float("inf"))
                yield (
                    f"/{R}/skin/{s}",
                    "sensor_msgs/Range",
                    t,
                    {
                        "header": _header(t, f"{R}/skin/{s}"),
                        "radiation_type": 1,
                        "field_of_view": rb.fov,
                        "min_range": 0.0,
                        "max_range": float(rb.max_range[j]),
                        "range": rng,
                        "variance": 0.0,
                    },
                )
            active = np.asarray(arrays[f"{R}/active"][k], bool)
            d_min = float(arrays[f"{R}/d_min"][k])
            values = {
                "sigma_m2": float(arrays[f"{R}/sigma"][k]),
                "lambda": float(arrays[f"{R}/lam"][k]),
                "closest_m": d_min if np.isfinite(d_min) else float("inf"),
                "active": [s for s, a in zip(rb.sensor_names, active, strict=True) if a],
            }
            yield (
                f"/{R}/diagnostics",
                "diagnostic_msgs/DiagnosticArray",
                t,
                {
                    "header": _header(t, ""),
                    "status": [
                        {
                            "level": 1 if active.any() else 0,
                            "name": f"springskin: {R}",
                            "message": "avoiding" if active.any() else "following the path",
                            "hardware_id": R,
                            "values": [
                                {"key": key, "value": json.dumps(v)} for key, v in values.items()
                            ],
                        }
                    ],
                },
            )
            # links and sensor frames, from the recorded joint positions
            wd.qpos[rb.qpos_adr] = q
            mujoco.mj_kinematics(wm, wd)
            for link, b in zip(rb.link_names, rb.link_bodies, strict=True):
                transforms.append(_transform(t, f"{R}/{link}", wd.xpos[b], wd.xquat[b]))
            rot = wd.xmat[rb.sensor_bodies].reshape(-1, 3, 3)
            sp_pos = np.einsum("kij,kj->ki", rot, rb.sensor_offset) + wd.xpos[rb.sensor_bodies]
            sp_normal = np.einsum("kij,kj->ki", rot, rb.sensor_normal)
            for j, s in enumerate(rb.sensor_names):
                transforms.append(
                    _transform(t, f"{R}/skin/{s}", sp_pos[j], _quat_x_to(sp_normal[j]))
                )
                r_k = float(rb.rest_length[j])
                dj = dist[j]
                squeeze = 0.0 if not np.isfinite(dj) else float(np.clip((r_k - dj) / r_k, 0, 1))
                markers.append(
                    _marker(
                        t,
                        "springs",
                        len(markers),
                        SPHERE,
                        _pose(sp_pos[j], ident),
                        (2 * r_k,) * 3,
                        _color(squeeze, 1.0 - squeeze, 0.1, 0.15 + 0.25 * squeeze),
                    )
                )
            if fi == 0:
                x_d = np.asarray(arrays[f"{R}/x_d"], float)
                pts = x_d[:: max(1, len(x_d) // 500)]
                line = _marker(
                    t,
                    "path",
                    len(markers),
                    LINE_STRIP,
                    _pose(np.zeros(3), ident),
                    (0.02, 0, 0),
                    _color(0.2, 0.4, 1.0, 1.0),
                )
                line["points"] = [
                    {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])} for p in pts
                ]
                markers.append(line)
        yield "/tf", "tf2_msgs/TFMessage", t, {"transforms": transforms}
        yield "/markers", "visualization_msgs/MarkerArray", t, {"markers": markers}


def _transform(t: float, child: str, pos: np.ndarray, quat: Any) -> dict[str, Any]:
    p = _pose(pos, quat)
    return {
        "header": _header(t, WORLD),
        "child_frame_id": child,
        "transform": {"translation": p["position"], "rotation": p["orientation"]},
    }


def write_mcap(
    path: Path, recording: Recording, *, rate_hz: float = DEFAULT_RATE_HZ
) -> dict[str, int]:
    """Write a run's recording as ``path`` (an MCAP file of ROS 2 messages).

    Args:
        path: the file to write.
        recording: the run's recording (:meth:`Recording.load` reads it from a run's folder).
        rate_hz: messages per second on every topic (the run's ticks are sampled) [Hz].

    Returns:
        Messages written per topic.

    Raises:
        McapUnavailable: the mcap libraries are not installed.
    """
    try:
        from mcap_ros2.writer import Writer
    except ImportError:
        raise McapUnavailable("mcap-ros2-support") from None
    counts: dict[str, int] = {}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        writer = Writer(f)
        schemas: dict[str, Any] = {}
        for topic, typ, t, msg in _messages(recording, rate_hz):
            schema = schemas.get(typ)
            if schema is None:
                schema = schemas[typ] = writer.register_msgdef(schema_name(typ), MSGDEFS[typ])
            ns = int(round(t * 1e9))
            writer.write_message(
                topic, schema, msg, log_time=ns, publish_time=ns, sequence=counts.get(topic, 0)
            )
            counts[topic] = counts.get(topic, 0) + 1
        writer.finish()
    return counts


def write_mcap_from_dir(run_dir: Path, **kwargs: Any) -> dict[str, int]:
    """Write ``run.mcap`` into a run's folder from its recording alone.

    Raises:
        NotARun: the folder is not a run's (see :meth:`Recording.load`).
    """
    return write_mcap(Path(run_dir) / "run.mcap", Recording.load(run_dir), **kwargs)
