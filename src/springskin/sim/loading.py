"""Loading a scenario file: every problem of it at once, in the file's order.

A scenario is checked in two stages. The file's own checks (:func:`springskin.sim.scenario.
check_file`) need nothing but the file: its fields, the names it refers to (controllers,
skins, robot models) and its paths' times. The model's checks (:func:`model_problems`) need the
robots built: the length of ``initial_q`` and its joint limits, the joint speed limits, the
skin and its overrides, the controller's parameters, the sensor switches, an ``initial_ik``
that cannot reach the path's first point, and the obstacles a robot overlaps at the start.

:func:`scenario_problems` runs both in one pass; :func:`load_checked` (what ``springskin run``
and ``view`` use) raises them as one :class:`~springskin.errors.FileErrors`, a line each. When
some fields of a file are wrong, the model's checks run on its valid part: the obstacles and
tables whose fields are all valid, and each robot without its wrong fields, a check that would
read one of them at its default left out (a robot whose ``initial_q`` is wrong is not judged at
the zero pose). Each check collects its problems rather than raising at the first. The
problems are then sorted as their fields appear in the file
(:func:`springskin.errors.in_file_order`), each with the field path the user wrote.

A :class:`~springskin.sim.runner.Simulation` of a scenario that passed the file's own checks
only (:func:`springskin.sim.scenario.load_scenario`) lists the model's problems the same way
(:func:`run_problems`) when one of them stops its build.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

import mujoco
import numpy as np
from pydantic import ValidationError

from springskin.control import Limits, controller_names, make_controller
from springskin.control.params import ControllerParams
from springskin.errors import (
    FileErrors,
    InvalidFile,
    InvalidName,
    SpringskinError,
    file_error,
    in_file_order,
)
from springskin.robot.ik import arm_start
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.resolve import RobotModel
from springskin.robot.skin import Sensor, Skin, read_toml
from springskin.robot.skin_schema import SensorSpec, schema_problems
from springskin.robot.skin_source import resolve_skin
from springskin.sim.assembly import ik_miss
from springskin.sim.checks import param_error, start_problems
from springskin.sim.robots import resolve_one
from springskin.sim.scenario import (
    FileCheck,
    RobotSpec,
    Scenario,
    check_file,
    shipped_scenarios,
)
from springskin.sim.sensors import make_sensors
from springskin.sim.world import build_world

__all__ = [
    "START_FIELDS",
    "RobotCheck",
    "load_checked",
    "model_problems",
    "parse_checked",
    "problems_of",
    "robot_problems",
    "run_problems",
    "scenario_problems",
]

Problems = list[tuple[str, str]]


def problems_of(err: SpringskinError, source: str, field: str) -> Problems:
    """An error raised by a check as ``(field path, message)`` pairs.

    Args:
        err: the error.
        source: the scenario file: an :class:`InvalidFile` of it keeps its own field paths.
        field: the field path for any other error (an error of another file, a skin file,
            keeps that file's name in its message).
    """
    if isinstance(err, FileErrors) and err.path == source:
        return list(err.problems)
    if isinstance(err, InvalidFile) and err.path == source:
        return [(err.field, err.expected)]
    text, name = str(err), getattr(err, "name", None)
    if isinstance(name, str) and text.startswith(f"{name}: "):  # InvalidParameter names itself
        text = text.removeprefix(f"{name}: ")
    return [(field, text)]


def _override_problems(where: str, r: RobotSpec, skin: Skin) -> Problems:
    """Spring overrides (``skin_params``, ``skin_per_link``) that do not fit the skin.

    A link of ``skin_per_link`` must carry sensors; every sensor must keep f_k <= r_k <= f_s
    and positive lengths with the overrides applied. One problem per overriding field, naming
    the first sensor that breaks and how many more do.
    """
    out: Problems = []
    links = set(skin.links)
    for link in r.skin_per_link:
        if link not in links:
            msg = str(InvalidName("link with sensors", link, links))
            out.append((f"{where}.skin_per_link.{link}", msg))
    broken: dict[str, list[str]] = {}
    for s in skin.sensors:
        fields = s.as_dict() | dict(r.skin_params) | dict(r.skin_per_link.get(s.link, {}))
        try:
            SensorSpec(**fields)
        except ValidationError as err:
            field, msg = schema_problems(err, fields, SensorSpec)[0]
            at = "skin_params" if _breaks(s, r.skin_params) else f"skin_per_link.{s.link}"
            what = msg if field == "(top level)" else f"{field} {msg}"
            broken.setdefault(f"{where}.{at}", []).append(f"sensor {s.name!r} ({s.link}): {what}")
    for at, found in broken.items():
        more = f" (and {len(found) - 1} more sensor(s))" if len(found) > 1 else ""
        out.append((at, f"with these overrides, {found[0]}{more}"))
    return out


def _breaks(sensor: Sensor, overrides: Mapping[str, Any]) -> bool:
    """Whether ``overrides`` alone make ``sensor`` invalid."""
    try:
        SensorSpec(**(sensor.as_dict() | dict(overrides)))
    except ValidationError:
        return True
    return False


class RobotCheck(NamedTuple):
    """One robot's problems, and what its checks built for the checks of the world."""

    problems: Problems
    start: np.ndarray | None  # its joint values when ``initial_ik`` moved the arm
    skin: Skin | None  # its skin with the overrides, when they apply


def robot_problems(
    scn: Scenario,
    i: int,
    rm: RobotModel,
    controller: str | None = None,
    unsure: frozenset[str] = frozenset(),
) -> RobotCheck:
    """Every problem of one robot that needs its model; each check runs whatever the others find.

    Args:
        scn: the scenario (or its valid part).
        i: the robot's index in ``scn.robot``.
        rm: the robot, resolved.
        controller: the controller that will drive it, when not the file's.
        unsure: fields at their defaults because the file's values are wrong: a check that
            reads one of them is left out (it would judge a value the user did not write).

    Returns:
        The problems, the robot's start when ``initial_ik`` moved its arm, and its skin.
    """
    r = scn.robot[i]
    where = f"robot[{i}] ({r.name!r})"
    info = rm.info
    out: Problems = []
    q0: np.ndarray | None = np.zeros(info.n)  # None: the start is not known
    if r.initial_q is not None:
        if len(r.initial_q) != info.n:
            joints = ", ".join(info.joint_names)
            out.append(
                (
                    f"{where}.initial_q",
                    f"expected {info.n} joint values ({joints}), got {len(r.initial_q)}",
                )
            )
            q0 = None
        else:
            q0 = np.asarray(r.initial_q, float)
    qdot_max = r.limits.qdot_max
    if qdot_max is not None and len(qdot_max) != info.n:
        out.append(
            (
                f"{where}.limits.qdot_max",
                f"expected {info.n} values, one per joint ({', '.join(info.joint_names)}), got "
                f"{len(qdot_max)}",
            )
        )
        qdot_max = None
    sure_skin: Skin | None = None
    if "skin" not in unsure:
        try:
            skin = resolve_skin(
                r.skin, rm.model, info.link_names, base_dir=scn.base_dir, seed=scn.seed * 1009 + i
            )
        except SpringskinError as err:
            out += problems_of(err, scn.source, f"{where}.skin")
        else:
            overrides = _override_problems(where, r, skin)
            out += overrides
            if not overrides:
                sure_skin = skin.with_params(per_link=r.skin_per_link, **r.skin_params)
            for j, sw in enumerate(r.sensor_switch):
                if sw.sensor not in skin.names:
                    msg = str(InvalidName("sensor", sw.sensor, skin.names))
                    out.append((f"{where}.sensor_switch[{j}].sensor", msg))
    name = controller or r.controller
    if name in controller_names():  # an unknown one is the file's names' problem
        limits = Limits(
            qdot_max=rm.qdot_max if qdot_max is None else np.asarray(qdot_max, float),
            q_min=info.q_min,
            q_max=info.q_max,
        )
        try:  # the parameters as SkinController reads them (they need no skin)
            params = ControllerParams.from_flat(name, r.params).for_controller(name)
            make_controller(name, n=info.n, limits=limits, dt=scn.t_s, task=r.task, params=params)
        except SpringskinError as err:
            bad = param_error(scn.source, f"{where}.params", err)
            out.append((bad.field, bad.expected))
    start = None
    ik_reads = {"initial_q", "path", "task", "goal_tolerance"}
    if r.initial_ik and r.task != "planar" and q0 is not None and not unsure & ik_reads:
        kin = MujocoKinematics(rm)
        point = np.asarray(r.path.points[0], float)
        start, miss = arm_start(kin, q0, point, info.ee_site)
        missed = ik_miss(where, point, miss, scn.goal_tolerance)
        if missed is not None:
            out.append(missed)
    return RobotCheck(out, start, sure_skin)


#: A robot's fields that decide where it stands at t = 0.
START_FIELDS = frozenset({"model", "frame", "initial_q", "initial_ik", "task", "path"})


def model_problems(
    scn: Scenario,
    controller: str | None = None,
    *,
    unsure: Mapping[int, frozenset[str]] | None = None,
) -> Problems:
    """Every problem of a scenario that needs its robots built (see the module's docstring).

    The start (joint limits, overlaps) is checked when every robot resolves and has an
    ``initial_q`` of the right length, after ``initial_ik`` has moved the arms.

    Args:
        scn: the scenario, or the valid part of a wrong file.
        controller: the controller that will drive every robot, when not the file's.
        unsure: per robot index, the fields at their defaults because the file's values are
            wrong (:attr:`springskin.sim.scenario.FileCheck.dropped`, with the top-level
            fields that are wrong); the checks that read them are left out.
    """
    unsure = unsure or {}
    out: Problems = []
    robots: list[RobotModel | None] = []
    for i, r in enumerate(scn.robot):
        if unsure.get(i, frozenset()) & {"model", "frame"}:
            robots.append(None)
            continue
        try:
            robots.append(resolve_one(scn, i, r))
        except SpringskinError as err:
            out += problems_of(err, scn.source, f"robot[{i}] ({r.name!r}).model")
            robots.append(None)
    starts: dict[int, np.ndarray] = {}
    skins: dict[int, Skin] = {}
    known: list[int] = []  # the robots whose start is known
    for i, rm in enumerate(robots):
        if rm is None:
            continue
        found, start, skin = robot_problems(scn, i, rm, controller, unsure.get(i, frozenset()))
        out += found
        if start is not None:
            starts[i] = start
        if skin is not None:
            skins[i] = skin
        if not any(f.endswith(".initial_q") for f, _ in found) and not (
            unsure.get(i, frozenset()) & START_FIELDS
        ):
            known.append(i)
    if not known:
        return out
    # the start of the robots whose start is known, their problems renumbered as in scn
    part = scn if len(known) == len(scn.robot) else _with_robots(scn, known)
    try:
        world = build_world(part, [robots[i] for i in known])
    except SpringskinError as err:
        return out + problems_of(err, scn.source, "(world)")
    for k, i in enumerate(known):
        if i in starts:
            world.data.qpos[world.robots[k].qpos_adr] = starts[i]
    if starts:
        mujoco.mj_forward(world.model, world.data)
    found = start_problems(part, world)
    for k, i in enumerate(known):  # the simulated sensors of each skin ([sensor_model])
        if i in skins:
            try:
                make_sensors(part, world, world.robots[k], skins[i])
            except SpringskinError as err:
                found += problems_of(err, scn.source, "sensor_model")
    renumber = FileCheck([], None, part, {"robot": tuple(known)})
    return out + renumber.in_file(found)


def _with_robots(scn: Scenario, keep: list[int]) -> Scenario:
    """The scenario with only the robots ``keep`` (its file and folder kept)."""
    return scn.model_copy(update={"robot": [scn.robot[i] for i in keep]})


def run_problems(scn: Scenario, controller: str | None = None) -> Problems:
    """:func:`model_problems` in the order of the scenario's file (read again from its source).

    A scenario not read from a file keeps the order of its fields.
    """
    problems = model_problems(scn, controller)
    order: dict[str, Any] = {}
    source = Path(scn.source)
    if problems and source.suffix == ".toml" and source.is_file():
        try:
            order = read_toml(source)
        except SpringskinError:
            order = {}
    return in_file_order(problems, order or scn.model_dump(exclude_unset=True))


def scenario_problems(data: dict[str, Any], source: str, base_dir: Path | None = None) -> Problems:
    """Every problem of a scenario file, in the file's order: its own and its model's.

    Args:
        data: the document.
        source: the file, for messages.
        base_dir: the folder its relative paths are resolved against.
    """
    return _checked(data, source, base_dir)[1]


def _checked(
    data: dict[str, Any], source: str, base_dir: Path | None
) -> tuple[Scenario | None, Problems]:
    check = check_file(data, source, base_dir)
    found = list(check.problems)
    if check.part is not None:
        unsure = {
            i: check.dropped.get(i, frozenset()) | check.invalid
            for i in range(len(check.part.robot))
        }
        seen = {f for f, _ in found}  # a field the file's checks refuse is theirs alone
        model = check.in_file(model_problems(check.part, unsure=unsure))
        found += [(f, e) for f, e in model if f not in seen]
    return check.scenario, in_file_order(found, data)


def parse_checked(data: dict[str, Any], source: str, base_dir: Path | None = None) -> Scenario:
    """A scenario that passed every check, the model's too.

    Raises:
        InvalidFile: the file has problems; :class:`~springskin.errors.FileErrors` lists
            every one, a line each, in the file's order.
    """
    scn, found = _checked(data, source, base_dir)
    if scn is None or found:  # no scenario comes with its problems
        raise file_error(source, found)
    return scn


def load_checked(name_or_path: str | Path) -> Scenario:
    """A shipped scenario by name, or a scenario file, that passed every check.

    Raises:
        InvalidName: neither a shipped name nor an existing file (lists the shipped names).
        InvalidFile: the file has problems (every one, in the file's order).
    """
    shipped = shipped_scenarios()
    if str(name_or_path) in shipped:
        p = shipped[str(name_or_path)]
    else:
        p = Path(name_or_path)
        if not p.exists():
            if p.suffix == ".toml":
                raise InvalidFile(p, "(file)", "no such file")
            raise InvalidName("scenario", str(name_or_path), shipped)
    return parse_checked(read_toml(p), str(p), p.parent)
