"""The recorder: a run turned into a :class:`Recording` of plain typed data, saved and loaded.

During a run each robot appends one tuple per tick to its log (references to that tick's fresh
arrays, nothing copied twice); :func:`assemble` turns the log into one array per signal at the
end. Replay frames (every geom's pose) are kept at :data:`REPLAY_FPS`; with a skin memory, its
remembered points every :data:`MEMORY_EVERY` replay frames, at most :data:`MEMORY_POINTS` of
them (the most recently seen), as ``memory_t`` (Fm,) [s], ``memory_pos`` (Fm, M, 3) and
``memory_radius`` (Fm, M) [m], NaN past a frame's points (:func:`memory_frames`).
:func:`record` then builds the :class:`Recording` once, at the end of the run: numpy arrays
and small frozen dataclasses only (:class:`RobotRecording`, :class:`SkinRecord`,
:class:`WorldRecord`, :class:`CollisionEvent`), with no controller, kinematics, MjData or world
in it. The compiled world model travels as MJB bytes, so figures, replay and video draw the
scene from a run's folder alone.

A run's folder (:meth:`Recording.save`, :meth:`Recording.load`) holds:

* ``trajectory.npz``: every signal as ``<robot>/<signal>``, ``t``, ``obstacle_pos``, the
  skins (``<robot>/sensor_names``, ``rest_length``, ``threshold``, ``range``,
  ``skin_enabled``), the joint limits (``<robot>/q_min``, ``q_max``), the replay frames
  (``replay/...``) and the compiled world (``world/mjb``, uint8);
* ``recording.json``: the format version (:data:`FORMAT`), the mode, the wall time, each
  robot's description (controller, task, joints, skin, typed parameters, collision events,
  the names of its signals) and the world's (obstacle and target names by geom id, the
  movers' body ids);
* ``scenario.json``: the validated scenario as JSON text (what :attr:`Recording.scenario_text`
  holds; :class:`springskin.sim.scenario.Scenario` parses it back).

Loading is lossless: every array comes back bit-equal, every field equal.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from springskin.errors import NotARun
from springskin.sim.scenario import Scenario

__all__ = [
    "FORMAT",
    "MEMORY_EVERY",
    "MEMORY_POINTS",
    "RECORDING_NAME",
    "REPLAY_FPS",
    "SCENARIO_NAME",
    "TRAJECTORY_NAME",
    "CollisionEvent",
    "Recording",
    "RobotRecording",
    "SkinRecord",
    "WorldRecord",
    "assemble",
    "memory_frames",
    "plain",
    "record",
    "replay_frames",
]

#: Replay frames per second recorded for the 3D replay.
REPLAY_FPS = 30.0
#: The skin memory's points are recorded every this many replay frames (10 per second).
MEMORY_EVERY = 3
#: The most remembered points recorded per memory frame (the most recently seen first).
MEMORY_POINTS = 256
#: Version of a run folder's format (``recording.json``'s ``format`` field).
FORMAT = 1
#: File names inside a run's folder.
TRAJECTORY_NAME = "trajectory.npz"
RECORDING_NAME = "recording.json"
SCENARIO_NAME = "scenario.json"

#: Per-robot arrays of ``trajectory.npz`` that describe the skin and the joints, not signals.
_SKIN_KEYS = ("sensor_names", "rest_length", "threshold", "range", "skin_enabled")
_JOINT_KEYS = ("q_min", "q_max")


def replay_frames(T: int, t_s: float) -> tuple[int, np.ndarray]:
    """``(every, frames)``: a replay frame every ``every`` ticks, at ticks ``frames``."""
    every = max(1, int(round(1.0 / (REPLAY_FPS * t_s))))
    return every, np.arange(0, T, every)


def memory_frames(n_frames: int) -> int:
    """How many memory frames a run of ``n_frames`` replay frames records."""
    return (n_frames + MEMORY_EVERY - 1) // MEMORY_EVERY


@dataclass(frozen=True)
class CollisionEvent:
    """The start of a contact between two geoms.

    Attributes:
        t: time [s].
        robot: the robot involved (the first one for robot-robot contacts).
        kind: "obstacle", "robot" (another robot) or "self".
        geom1: the robot's geom; geom2: the other one.
    """

    t: float
    robot: str
    kind: str
    geom1: str
    geom2: str


@dataclass(frozen=True, eq=False)
class SkinRecord:
    """A robot's sensor skin as it ran.

    Attributes:
        name: the skin's name (preset, file stem or ``auto:N``).
        names: the N sensor names.
        links: the link each sensor sits on.
        rest_length: (N,) spring rest lengths r_k [m].
        threshold: (N,) supervisor thresholds f_k [m].
        range: (N,) sensor ranges f_s [m].
        enabled: (N,) the sensors enabled at the start (switches may turn some off during
            the run: the ``enabled`` signal).
        positions: (N, 3) each sensor's position in its link's frame [m].
        normals: (N, 3) each sensor's axis in its link's frame.
    """

    name: str
    names: tuple[str, ...]
    links: tuple[str, ...]
    rest_length: np.ndarray
    threshold: np.ndarray
    range: np.ndarray
    enabled: np.ndarray
    positions: np.ndarray
    normals: np.ndarray

    def __len__(self) -> int:
        return len(self.names)


@dataclass(frozen=True, eq=False)
class RobotRecording:
    """One robot of a run: what it was and what it did.

    Attributes:
        name: the robot's name.
        index: its position in the scenario's robot list.
        controller: the controller that drove it.
        task: ``planar`` or ``full`` (the path task).
        frame: the controlled frame.
        model: the robot model (shipped name or file, as the scenario gives it).
        joint_names: the n joint names.
        joint_types: the n joint types (``slide``, ``hinge``).
        q_min: (n,) lower joint limits [m or rad]; q_max: (n,) upper ones.
        link_names: the links with geometry (what ``/tf`` of ``run.mcap`` publishes).
        bodies: each of its bodies' name (without the world's prefix) -> world body id.
        qpos_adr: (n,) where its joints sit in the world's ``qpos``.
        skin: the sensor skin.
        params: the controller's typed parameters as plain data
            (:func:`springskin.sim.params_record.controller_params`).
        rec: the recorded signals by name (``q``, ``x``, ``distance``, ``lam``, ...).
        events: the collision events of this robot, in time order.
        zone_axes: (Z, 3) the zone axes of its time-of-flight sensors in the sensor frame
            (the replay draws each zone's ray), None for ideal or mixed sensors.
        reach_gap_m: how far the goal (the path's last point) lies outside the robot's reach:
            the smallest distance from the controlled point to the goal that joint motion
            within the limits reaches from the final pose, obstacles ignored
            (:func:`springskin.robot.ik.reach_gap`) [m]; None when not computed (the
            goal was reached).
        health: the skin's health at the end of the run, one dict per sensor (``name``,
            ``state``, counts of ticks ``failed_ticks``, ``stuck_ticks``, ``empty_ticks``
            (stuck at "nothing seen"), ``blind_ticks``, ``stale_ticks`` and ``ghost_frames``
            held back); None without the health checks.
    """

    name: str
    index: int
    controller: str
    task: str
    frame: str
    model: str
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]
    q_min: np.ndarray
    q_max: np.ndarray
    link_names: tuple[str, ...]
    bodies: dict[str, int]
    qpos_adr: np.ndarray
    skin: SkinRecord
    params: Mapping[str, Any]
    rec: dict[str, np.ndarray]
    events: tuple[CollisionEvent, ...] = ()
    zone_axes: np.ndarray | None = None
    reach_gap_m: float | None = None
    health: tuple[dict[str, Any], ...] | None = None


@dataclass(frozen=True, eq=False)
class WorldRecord:
    """The simulated world as data: its compiled model (MJB bytes) and what its geoms are.

    Attributes:
        mjb: the compiled MjModel saved with ``mujoco.mj_saveModel``.
        obstacle_names: obstacle geom id -> obstacle name.
        obstacle_kinds: obstacle geom id -> kind.
        target_names: target geom id (drawn, not sensed) -> name.
        mover_bodies: the body id of every moving obstacle, in the order of ``obstacle_pos``.
    """

    mjb: bytes
    obstacle_names: dict[int, str] = field(default_factory=dict)
    obstacle_kinds: dict[int, str] = field(default_factory=dict)
    target_names: dict[int, str] = field(default_factory=dict)
    mover_bodies: tuple[int, ...] = ()

    @cached_property
    def model(self) -> mujoco.MjModel:
        """The compiled world model, loaded from :attr:`mjb` once (a fresh copy of the run's)."""
        return mujoco.MjModel.from_binary_path("world.mjb", {"world.mjb": self.mjb})

    def geom_name(self, g: int) -> str:
        """A readable name of a world geom."""
        return self.model.geom(int(g)).name or f"geom{int(g)}"


@dataclass(frozen=True, eq=False)
class Recording:
    """Everything a run recorded, as plain data (its arrays read-only).

    Attributes:
        scenario: the scenario that ran.
        scenario_text: the same, as JSON text (``scenario.json`` in the run's folder).
        controller_names: the controller of each robot.
        t: (T,) tick times [s].
        robots: what each robot was and did.
        obstacle_pos: (T, M, 3) positions of the moving obstacles [m].
        replay: geometry frames for the 3D replay (times, every geom's pose per frame, types,
            sizes, colours and owners).
        wall_time_s: wall-clock time of the loop [s].
        world: the world's description and compiled model.
        mode: "dynamic" or "kinematic", as run.
        metrics_extra: metrics measured outside the recorded loop (``ros2-sim``: the node's
            step times and the exchanges), which
            :func:`springskin.analysis.metrics.run_metrics` puts over its own (JSON data).
    """

    scenario: Scenario
    scenario_text: str
    controller_names: tuple[str, ...]
    t: np.ndarray
    robots: tuple[RobotRecording, ...]
    obstacle_pos: np.ndarray
    replay: dict[str, np.ndarray]
    wall_time_s: float
    world: WorldRecord
    mode: str = "dynamic"
    metrics_extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # what was recorded stays as recorded: every array read-only (no copy)
        arrays = [self.t, self.obstacle_pos, *self.replay.values()]
        for r in self.robots:
            arrays += [*r.rec.values(), r.q_min, r.q_max, r.qpos_adr, r.zone_axes]
            sk = r.skin
            arrays += [sk.rest_length, sk.threshold, sk.range, sk.enabled, sk.positions, sk.normals]
        for a in arrays:
            if isinstance(a, np.ndarray):
                a.flags.writeable = False

    def arrays(self) -> dict[str, np.ndarray]:
        """All arrays by name (``<robot>/<signal>``, ...), as ``trajectory.npz`` holds them."""
        out: dict[str, np.ndarray] = {"t": self.t, "obstacle_pos": self.obstacle_pos}
        for r in self.robots:
            for k, v in r.rec.items():
                out[f"{r.name}/{k}"] = v
            out[f"{r.name}/sensor_names"] = np.array(r.skin.names, dtype=str)
            out[f"{r.name}/rest_length"] = r.skin.rest_length
            out[f"{r.name}/threshold"] = r.skin.threshold
            out[f"{r.name}/range"] = r.skin.range
            out[f"{r.name}/skin_enabled"] = r.skin.enabled
            out[f"{r.name}/q_min"] = r.q_min
            out[f"{r.name}/q_max"] = r.q_max
            out[f"{r.name}/qpos_adr"] = r.qpos_adr
            out[f"{r.name}/sensor_positions"] = r.skin.positions
            out[f"{r.name}/sensor_normals"] = r.skin.normals
            if r.zone_axes is not None:
                out[f"{r.name}/zone_axes"] = r.zone_axes
        for k, v in self.replay.items():
            out[f"replay/{k}"] = v
        out["world/mjb"] = np.frombuffer(self.world.mjb, np.uint8)
        return out

    def description(self) -> dict[str, Any]:
        """Everything but the arrays and the scenario, as ``recording.json`` holds it."""
        from springskin import __version__

        w = self.world
        return {
            "format": FORMAT,
            "springskin": __version__,
            "mode": self.mode,
            "wall_time_s": self.wall_time_s,
            "controller_names": list(self.controller_names),
            "metrics_extra": self.metrics_extra,
            "scenario_source": self.scenario.source,
            "scenario_base_dir": str(self.scenario.base_dir),
            "world": {
                "obstacle_names": {str(g): n for g, n in w.obstacle_names.items()},
                "obstacle_kinds": {str(g): n for g, n in w.obstacle_kinds.items()},
                "target_names": {str(g): n for g, n in w.target_names.items()},
                "mover_bodies": list(w.mover_bodies),
            },
            "robots": [
                {
                    "name": r.name,
                    "index": r.index,
                    "controller": r.controller,
                    "task": r.task,
                    "frame": r.frame,
                    "model": r.model,
                    "joint_names": list(r.joint_names),
                    "joint_types": list(r.joint_types),
                    "link_names": list(r.link_names),
                    "bodies": dict(r.bodies),
                    "skin": r.skin.name,
                    "sensor_links": list(r.skin.links),
                    "params": r.params,
                    "signals": list(r.rec),
                    "zone_axes": r.zone_axes is not None,
                    "reach_gap_m": r.reach_gap_m,
                    "health": None if r.health is None else list(r.health),
                    "events": [
                        {
                            "t": e.t,
                            "robot": e.robot,
                            "kind": e.kind,
                            "geom1": e.geom1,
                            "geom2": e.geom2,
                        }
                        for e in r.events
                    ],  # fmt: skip
                }
                for r in self.robots
            ],
        }

    def save(self, out: Path) -> list[Path]:
        """Write ``trajectory.npz``, ``recording.json`` and ``scenario.json`` into ``out``.

        Returns:
            The three files written.
        """
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(out / TRAJECTORY_NAME, **self.arrays())
        text = json.dumps(self.description(), indent=2)
        (out / RECORDING_NAME).write_text(text + "\n", encoding="utf-8")
        (out / SCENARIO_NAME).write_text(self.scenario_text, encoding="utf-8")
        return [out / TRAJECTORY_NAME, out / RECORDING_NAME, out / SCENARIO_NAME]

    @classmethod
    def load(cls, folder: Path) -> Recording:
        """Read a run's folder written by :meth:`save`.

        Raises:
            NotARun: the folder is missing, is not a run's folder, is from an unknown format
                version, or lacks a file, field or array (the message names which).
        """
        folder = Path(folder)
        if not folder.is_dir():
            raise NotARun(folder, "no such folder")
        meta_path = folder / RECORDING_NAME
        if not meta_path.is_file():
            if (folder / TRAJECTORY_NAME).is_file():
                raise NotARun(
                    folder,
                    f"{TRAJECTORY_NAME} but no {RECORDING_NAME}: written by an older springskin; "
                    "run the scenario again",
                )
            raise NotARun(folder, f"no {RECORDING_NAME}")
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:
            raise NotARun(meta_path, f"not readable JSON: {err}") from None
        if not isinstance(meta, dict) or "format" not in meta:
            raise NotARun(meta_path, "no 'format' field")
        if meta["format"] != FORMAT:
            raise NotARun(
                meta_path, f"format {meta['format']!r}; this springskin reads format {FORMAT}"
            )
        return _from_parts(folder, meta)


def _need(d: Mapping[str, Any], key: str, where: Path, what: str = "") -> Any:
    if key not in d:
        raise NotARun(where, f"no {what}{key!r}")
    return d[key]


def _from_parts(folder: Path, meta: dict[str, Any]) -> Recording:
    meta_path = folder / RECORDING_NAME
    scn_path = folder / SCENARIO_NAME
    if not scn_path.is_file():
        raise NotARun(folder, f"no {SCENARIO_NAME}")
    text = scn_path.read_text(encoding="utf-8")
    try:
        scn = Scenario.model_validate_json(text)
    except ValueError as err:
        first = str(err).splitlines()[0]
        raise NotARun(scn_path, f"not a valid scenario: {first}") from None
    scn._source = str(meta.get("scenario_source", scn_path))
    scn._base_dir = Path(meta.get("scenario_base_dir", "."))
    npz_path = folder / TRAJECTORY_NAME
    if not npz_path.is_file():
        raise NotARun(folder, f"no {TRAJECTORY_NAME}")
    try:
        with np.load(npz_path) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError) as err:
        raise NotARun(npz_path, f"not a readable npz: {err}") from None

    def arr(key: str) -> np.ndarray:
        return _need(arrays, key, npz_path, "array ")

    w = _need(meta, "world", meta_path)
    world = WorldRecord(
        mjb=arr("world/mjb").tobytes(),
        obstacle_names={int(g): n for g, n in _need(w, "obstacle_names", meta_path).items()},
        obstacle_kinds={int(g): n for g, n in _need(w, "obstacle_kinds", meta_path).items()},
        target_names={int(g): n for g, n in _need(w, "target_names", meta_path).items()},
        mover_bodies=tuple(int(b) for b in _need(w, "mover_bodies", meta_path)),
    )
    robots = []
    for i, r in enumerate(_need(meta, "robots", meta_path)):
        name = _need(r, "name", meta_path, f"robots[{i}].")

        def field_(key: str, r: dict = r, i: int = i) -> Any:
            return _need(r, key, meta_path, f"robots[{i}].")

        skin = SkinRecord(
            name=field_("skin"),
            names=tuple(str(s) for s in arr(f"{name}/sensor_names")),
            links=tuple(field_("sensor_links")),
            rest_length=arr(f"{name}/rest_length"),
            threshold=arr(f"{name}/threshold"),
            range=arr(f"{name}/range"),
            enabled=arr(f"{name}/skin_enabled"),
            positions=arr(f"{name}/sensor_positions"),
            normals=arr(f"{name}/sensor_normals"),
        )
        robots.append(
            RobotRecording(
                name=name,
                index=int(field_("index")),
                controller=field_("controller"),
                task=field_("task"),
                frame=field_("frame"),
                model=field_("model"),
                joint_names=tuple(field_("joint_names")),
                joint_types=tuple(field_("joint_types")),
                q_min=arr(f"{name}/q_min"),
                q_max=arr(f"{name}/q_max"),
                link_names=tuple(field_("link_names")),
                bodies={str(k): int(v) for k, v in field_("bodies").items()},
                qpos_adr=arr(f"{name}/qpos_adr"),
                skin=skin,
                params=field_("params"),
                rec={k: arr(f"{name}/{k}") for k in field_("signals")},
                events=tuple(CollisionEvent(**e) for e in field_("events")),
                zone_axes=arr(f"{name}/zone_axes") if field_("zone_axes") else None,
                reach_gap_m=r.get("reach_gap_m"),  # absent in folders written before it
                health=None if r.get("health") is None else tuple(r["health"]),
            )
        )
    prefix = "replay/"
    replay = {k[len(prefix) :]: v for k, v in arrays.items() if k.startswith(prefix)}
    return Recording(
        scenario=scn,
        scenario_text=text,
        controller_names=tuple(_need(meta, "controller_names", meta_path)),
        t=arr("t"),
        robots=tuple(robots),
        obstacle_pos=arr("obstacle_pos"),
        replay=replay,
        wall_time_s=float(_need(meta, "wall_time_s", meta_path)),
        world=world,
        mode=str(_need(meta, "mode", meta_path)),
        metrics_extra=dict(_need(meta, "metrics_extra", meta_path)),
    )


def plain(value: Any) -> Any:
    """A parameter value as JSON data (numbers, strings, lists, dicts; anything else its repr)."""
    if isinstance(value, bool | str) or value is None:
        return value
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if math.isfinite(v) else repr(v)
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return repr(value)


def record(
    *,
    scenario: Scenario,
    robots: list[RobotRecording],
    model: mujoco.MjModel,
    obstacle_names: Mapping[int, str],
    obstacle_kinds: Mapping[int, str],
    target_names: Mapping[int, str],
    mover_bodies: list[int],
    t: np.ndarray,
    obstacle_pos: np.ndarray,
    replay: dict[str, np.ndarray],
    wall_time_s: float,
    mode: str,
) -> Recording:
    """The :class:`Recording` of a finished run: plain data only, built once at its end.

    Args:
        scenario: the scenario that ran.
        robots: each robot's recording (:meth:`springskin.sim.assembly.RobotRun.recording`).
        model: the world's compiled model, saved as MJB bytes.
        obstacle_names: obstacle geom id -> name.
        obstacle_kinds: obstacle geom id -> kind.
        target_names: target geom id -> name.
        mover_bodies: the body id of every moving obstacle.
        t: (T,) tick times [s].
        obstacle_pos: (T, M, 3) the moving obstacles' positions [m].
        replay: the replay frames.
        wall_time_s: wall-clock time of the loop [s].
        mode: "dynamic" or "kinematic".
    """
    buf = np.zeros(mujoco.mj_sizeModel(model), np.uint8)
    mujoco.mj_saveModel(model, None, buf)
    world = WorldRecord(
        mjb=buf.tobytes(),
        obstacle_names={int(g): str(n) for g, n in obstacle_names.items()},
        obstacle_kinds={int(g): str(n) for g, n in obstacle_kinds.items()},
        target_names={int(g): str(n) for g, n in target_names.items()},
        mover_bodies=tuple(int(b) for b in mover_bodies),
    )
    return Recording(
        scenario=scenario,
        # a scenario changed with model_copy(update=...) may hold tuples for lists: the JSON
        # is the same, so no warning
        scenario_text=scenario.model_dump_json(indent=2, warnings=False),
        controller_names=tuple(r.controller for r in robots),
        t=t,
        robots=tuple(robots),
        obstacle_pos=obstacle_pos,
        replay=replay,
        wall_time_s=float(wall_time_s),
        world=world,
        mode=mode,
    )


def assemble(log: list[tuple], N: int, n: int) -> dict[str, np.ndarray]:
    """Turn the per-tick log of a run into the recorded signals (one array each)."""
    T = len(log)
    if T == 0:
        empty = {"q": (0, n), "qdot_cmd": (0, n), "qdot": (0, n), "x": (0, 3), "x_d": (0, 3)}
        out = {key: np.zeros(shape) for key, shape in empty.items()}
        for key in ("distance", "energy"):
            out[key] = np.zeros((0, N))
        for key in ("active", "failed", "enabled"):
            out[key] = np.zeros((0, N), bool)
        for key in ("sigma", "lam", "d_min", "ctrl_us"):
            out[key] = np.zeros(0)
        out["limited"] = np.zeros(0, bool)
        return out
    q, qdot_cmd, qdot, x, x_d, dist, diags, enabled, elapsed = zip(*log, strict=True)
    distance = np.array(dist, float).reshape(T, N)
    distance[~np.isfinite(distance)] = np.nan
    d_min = np.array([g.d_min for g in diags], float)
    d_min[~np.isfinite(d_min)] = np.nan
    return {
        "q": np.array(q, float),
        "qdot_cmd": np.array(qdot_cmd, float),
        "qdot": np.array(qdot, float),
        "x": np.array(x, float),
        "x_d": np.array(x_d, float),
        "distance": distance,
        "energy": np.array([g.energy for g in diags], float).reshape(T, N),
        "sigma": np.array([g.sigma for g in diags], float),
        "lam": np.array([g.lam for g in diags], float),
        "d_min": d_min,
        "active": np.array([g.active for g in diags], bool).reshape(T, N),
        "failed": np.array([g.failed for g in diags], bool).reshape(T, N),
        "enabled": np.array(enabled, bool).reshape(T, N),
        "limited": np.array([g.limited is not None for g in diags], bool),
        "ctrl_us": np.array(elapsed, float) / 1e3,
    }
