r"""The protective separation distance of speed and separation monitoring (ISO/TS 15066).

ISO/TS 15066 (5.5.4) asks that a robot working near people keeps them farther than

.. math::

    S_p = S_h + S_r + S_s + C + Z_d + Z_r

at every instant, where

* :math:`S_h = v_h (T_r + T_s)`: how far the person walks while the robot reacts and stops,
  at the human approach speed :math:`v_h` (1.6 m/s, the figure ISO/TS 15066 takes from
  ISO 13855 when nothing better is known);
* :math:`S_r = v_r T_r`: how far the robot moves towards the person during its reaction
  time, at its largest speed :math:`v_r`;
* :math:`S_s`: the robot's stopping distance;
* :math:`C`: the intrusion distance, how far a part of the body can reach into the sensing
  field before it is detected;
* :math:`Z_d`, :math:`Z_r`: the position uncertainties of the person (the sensors') and of
  the robot.

For a sensor skin the terms come from springskin's own models, each with its source:

* the reaction time :math:`T_r` is the bound on the age of the reading the controller holds
  (:func:`springskin.sensing.schedule.max_age`: a person entering just after a frame started
  waits up to a frame period, at the slowest clock, to be sampled; then the measurement, the
  wait for the bus and the read) plus one control period, plus the controller's own
  *processing* :math:`T_p` when it is measured (:func:`measure_reaction`): ISO/TS 15066's
  :math:`T_r` includes the processing of the detection until the robot acts, and a spring
  controller does not act on the first reading of a person: it acts when a spring (grown by
  the closing speed, with ``closing_gain``) is compressed past its threshold, after its
  closing-speed observer has converged; with the VL53L5CX's 8x8 zones that took 0.3-0.4 s
  after the first reading in SkinBench's person family, more than the sensing's 0.24 s;
* :math:`v_r` is the largest speed of any point of the robot's collision geometry under the
  joint speed limits, over sampled poses (:func:`max_point_speed`);
* :math:`T_s` and :math:`S_s` are *measured* in the simulator (:func:`measure_stop`): every
  joint driven at its speed limit, then a zero command; the time until every joint is under
  1 % of its limit, and the farthest any point of the robot travels meanwhile;
* :math:`Z_d` is three standard deviations of the sensor's range noise at :math:`S_p` plus its
  range bias there on the darkest target (reading long is the unsafe side), solved as a
  fixed point, since both grow with distance;
* :math:`C` is an input (0 by default: the skin senses the body itself; a hand reaching
  through a blind sector of the skin is not covered by this figure);
* :math:`Z_r` is an input (0 by default: the controller places its sensors from the measured
  joint positions, exact in simulation; on a real robot, its kinematic calibration error).
  How far the servos lag the command at full speed is measured and printed beside it, for a
  reviewer who wants to count it.

What this does not cover: the blind sectors between sensors, the controller's own
deceleration (the command is assumed to drop to zero when the controller reacts), and a
person faster than :math:`v_h`. :math:`S_p` is a *stopping* distance: a robot that stops in
time is at rest when a person who walks on reaches it; keeping such a person out needs the
robot to move out of the way (the spring controller flees), which no term bounds.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import mujoco
import numpy as np

from springskin.control import Command, Diagnostics, TickInput
from springskin.controller import SkinController
from springskin.errors import InvalidParameter
from springskin.sensing.schedule import max_age
from springskin.sensing.tof import SENSOR_KINDS, TOF_KINDS, tof_spec
from springskin.sim.runner import Simulation
from springskin.sim.scenario import parse_scenario

__all__ = [
    "HUMAN_SPEED",
    "STOP_SPEED_SHARE",
    "ReactionMeasurement",
    "SeparationDistance",
    "StopMeasurement",
    "Term",
    "max_point_speed",
    "measure_reaction",
    "measure_stop",
    "reaction_time",
    "sensed_range",
    "separation_distance",
]

#: ISO/TS 15066's default human approach speed (ISO 13855's walking speed) [m/s].
HUMAN_SPEED = 1.6
#: A joint counts as stopped under this share of its speed limit.
STOP_SPEED_SHARE = 0.01
#: Joint counts above which :func:`max_point_speed` bounds the speed instead of solving it.
_EXACT_JOINTS = 12


@dataclass(frozen=True)
class Term:
    """One term of :math:`S_p`.

    Attributes:
        symbol: its name in ISO/TS 15066 (``S_h``, ``S_r``, ...).
        value: its value [m].
        formula: how it was computed, with the numbers.
        source: where each number comes from.
    """

    symbol: str
    value: float
    formula: str
    source: str


@dataclass(frozen=True)
class StopMeasurement:
    """The robot's stop, measured in the simulator (:func:`measure_stop`).

    Attributes:
        time_s: from the zero command until every joint is under
            :data:`STOP_SPEED_SHARE` of its speed limit [s].
        distance_m: the farthest any point of the robot's collision geometry travels in that
            time [m].
        speed_m_s: the fastest point's speed when the zero command is given [m/s].
        tracking_m: how far the servos lag the command at that moment: the largest distance
            between a point where the integrated command puts it and where it is [m].
        mode: ``dynamic`` or ``kinematic``.
    """

    time_s: float
    distance_m: float
    speed_m_s: float
    tracking_m: float
    mode: str


@dataclass(frozen=True)
class ReactionMeasurement:
    r"""How long the controller takes to act on a person it reads (:func:`measure_reaction`).

    Attributes:
        processing_s: :math:`T_p`, from the first tick with a reading of the person to the
            first tick the controller acts on it (:math:`\lambda > 0`) [s]; ``inf`` when it
            never acted before the person reached the robot.
        seen_m: the nearest reading of the person at its first reading [m].
        acted_m: the nearest reading when the controller acted [m] (``nan``: never).
        sensor_model: the sensor model.
        human_speed_m_s: the person's speed [m/s].
        mode: ``dynamic`` or ``kinematic``.
    """

    processing_s: float
    seen_m: float
    acted_m: float
    sensor_model: str
    human_speed_m_s: float
    mode: str

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form (``inf`` and ``nan`` as None)."""
        return {
            k: (None if isinstance(v, float) and not np.isfinite(v) else v)
            for k, v in self.__dict__.items()
        }


@dataclass(frozen=True)
class SeparationDistance:
    """:math:`S_p` for one robot, skin and sensor model, term by term.

    Attributes:
        robot: the robot.
        sensor_model: the sensor model's name.
        reaction_time_s: :math:`T_r` [s].
        robot_speed_m_s: :math:`v_r` [m/s].
        human_speed_m_s: :math:`v_h` [m/s].
        stop: the measured stop.
        terms: the six terms, in the standard's order.
        sensor_range_m: the sensors' range [m]: the skin must see a person at :math:`S_p`.
        reaction: the controller's measured reaction (its :math:`T_p` is part of
            :math:`T_r`), or None when not measured (:math:`T_p` = 0).
    """

    robot: str
    sensor_model: str
    reaction_time_s: float
    robot_speed_m_s: float
    human_speed_m_s: float
    stop: StopMeasurement
    terms: tuple[Term, ...]
    sensor_range_m: float
    reaction: ReactionMeasurement | None = None

    @property
    def total(self) -> float:
        """:math:`S_p` [m]."""
        return float(sum(t.value for t in self.terms))

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "robot": self.robot,
            "sensor_model": self.sensor_model,
            "S_p_m": self.total,
            "reaction_time_s": self.reaction_time_s,
            "robot_speed_m_s": self.robot_speed_m_s,
            "human_speed_m_s": self.human_speed_m_s,
            "sensor_range_m": self.sensor_range_m,
            "stop": {
                "time_s": self.stop.time_s,
                "distance_m": self.stop.distance_m,
                "speed_m_s": self.stop.speed_m_s,
                "tracking_m": self.stop.tracking_m,
                "mode": self.stop.mode,
            },
            "terms": [
                {"symbol": t.symbol, "value_m": t.value, "formula": t.formula, "source": t.source}
                for t in self.terms
            ],
            "reaction": None if self.reaction is None else self.reaction.as_dict(),
        }


def _collision_points(m: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """The corners of every collision geom's bounding box: (P, 3) in its body's frame, bodies."""
    pts, bodies = [], []
    for g in range(m.ngeom):
        if m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0:
            continue
        c, h = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
        R = m.geom_quat[g]
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, R)
        mat = mat.reshape(3, 3)
        for s in itertools.product((-1.0, 1.0), repeat=3):
            pts.append(m.geom_pos[g] + mat @ (c + np.array(s) * h))
            bodies.append(int(m.geom_bodyid[g]))
    return np.array(pts).reshape(-1, 3), np.array(bodies, int)


def _world_points(m: mujoco.MjModel, d: mujoco.MjData, local: np.ndarray, bodies: np.ndarray):
    return np.einsum("pij,pj->pi", d.xmat[bodies].reshape(-1, 3, 3), local) + d.xpos[bodies]


def max_point_speed(
    robot: SkinController, qdot_max: np.ndarray, *, samples: int = 64, seed: int = 0
) -> float:
    r"""The largest speed of any point of the robot under the joint speed limits [m/s].

    For a point with translational Jacobian :math:`J`, the speed :math:`\|J \dot q\|` is
    convex in :math:`\dot q`, so over the box :math:`|\dot q_j| \le \dot q_{max,j}` it is
    largest at a corner: the maximum over the :math:`2^n` sign patterns is exact. (Above 12
    joints the bound :math:`\sum_j \|J_j\| \dot q_{max,j}` is used.) The points are the
    corners of the collision geoms' bounding boxes, at ``samples`` poses drawn uniformly
    within the joint limits (unlimited joints at 0: a base's position and heading do not
    change the speeds).
    """
    m = robot.kin.model
    d = mujoco.MjData(m)
    local, bodies = _collision_points(m)
    lo, hi = robot.kin.info.q_min, robot.kin.info.q_max
    n = m.nv
    rng = np.random.default_rng(seed)
    signs = None
    if n <= _EXACT_JOINTS:
        signs = np.array(list(itertools.product((-1.0, 1.0), repeat=n))) * qdot_max  # (2^n, n)
    jacp = np.zeros((3, n))
    best = 0.0
    finite = np.isfinite(lo) & np.isfinite(hi)
    for _ in range(samples):
        q = np.zeros(m.nq)
        q[finite] = rng.uniform(lo[finite], hi[finite])
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        for p, b in zip(_world_points(m, d, local, bodies), bodies, strict=True):
            mujoco.mj_jac(m, d, jacp, None, p, int(b))
            if signs is None:
                v = float(np.linalg.norm(jacp, axis=0) @ qdot_max)
            else:
                v = float(np.sqrt(((signs @ jacp.T) ** 2).sum(axis=1).max()))
            best = max(best, v)
    return best


class _StopTest:
    """A control law that drives every joint at ``qdot`` until ``t_stop``, then commands 0."""

    name = "stop-test"

    def __init__(self, qdot: np.ndarray, t_stop: float, N: int) -> None:
        self.qdot = np.asarray(qdot, float)
        self.t_stop = float(t_stop)
        n = len(self.qdot)
        self._quiet = dict(
            sigma=0.0,
            energy=np.zeros(N),
            J_o=np.zeros(n),
            lam=0.0,
            d_min=np.inf,
            active=np.zeros(N, bool),
            failed=np.zeros(N, bool),
            task_error=np.zeros(3),
            limited=None,
        )

    def step(self, inp: TickInput) -> Command:
        qdot = self.qdot.copy() if inp.t < self.t_stop - 1e-12 else np.zeros_like(self.qdot)
        return Command(qdot, Diagnostics(qdot_o=qdot, qdot_g=qdot, **self._quiet))

    def reset(self) -> None:
        """Nothing is kept between ticks."""


def measure_stop(
    robot: str = "youbot",
    *,
    skin: str = "base8",
    t_s: float = 0.001,
    full_speed_s: float = 0.4,
    settle_s: float = 1.5,
    mode: str = "dynamic",
) -> StopMeasurement:
    """Drive every joint at its speed limit, command zero, and measure the stop.

    Each joint runs towards the side of its range with more room (a base's joints forwards),
    for ``full_speed_s`` seconds, at its speed limit or slower when its range is too short
    for that; then the command drops to zero and the simulator runs ``settle_s`` more.

    Args:
        robot: a shipped robot or a robot file.
        skin: its skin (the stop does not read the sensors; the simulator needs one).
        t_s: the control period [s].
        full_speed_s: how long the joints run at speed before the stop [s].
        settle_s: how long the stop is watched [s].
        mode: ``dynamic`` (joint servos and physics, the default) or ``kinematic``.

    Returns:
        The stop's time, distance, the speed at the stop and the servos' tracking lag.

    Raises:
        InvalidParameter: the robot does not come to rest within ``settle_s``.
    """
    probe = SkinController(robot, skin, task="position", dt=t_s)
    info = probe.kin.info
    lo, hi = info.q_min, info.q_max
    bounded = np.isfinite(lo) & np.isfinite(hi)
    q0 = np.where(bounded, 0.5 * (np.where(bounded, lo, 0.0) + np.where(bounded, hi, 0.0)), 0.0)
    q0 = np.where((lo <= 0) & (hi >= 0), 0.0, q0)
    room_up, room_down = hi - q0, q0 - lo
    sign = np.where(room_up >= room_down, 1.0, -1.0)
    room = np.where(sign > 0, room_up, room_down)
    qmax = np.asarray(probe.limits.qdot_max, float)
    speed = np.minimum(qmax, 0.8 * room / (full_speed_s + settle_s))  # never reach a limit
    fp = probe.kin.frame_pose(q0, probe.frame)
    scn = parse_scenario(
        {
            "name": "stop-test",
            "t_s": t_s,
            "duration": full_speed_s + settle_s,
            "mode": mode,
            "figures": [],
            "sensor_model": {"fov_deg": 360.0, "self_sensing": False},
            "robot": [
                {
                    "model": robot,
                    "skin": skin,
                    "task": "position",
                    "initial_q": q0.tolist(),
                    "path": {"points": [fp.pos.tolist()]},
                }
            ],
        },
        "(stop test)",
    )
    sim = Simulation(scn)
    run = sim.runs[0]
    run.controller = _StopTest(sign * speed, full_speed_s, len(run.skin))
    rec = sim.run().robots[0].rec
    q, qdot_meas, qdot_cmd = rec["q"], rec["qdot"], rec["qdot_cmd"]
    k0 = int(round(full_speed_s / t_s))
    moving = np.any(np.abs(qdot_meas[k0:]) > STOP_SPEED_SHARE * qmax, axis=1)
    if moving[-1]:
        raise InvalidParameter(
            "settle_s", f"a time in which the robot comes to rest; {settle_s} s was too short"
        )
    last = np.flatnonzero(moving)
    k_rest = k0 + (int(last[-1]) + 1 if len(last) else 0)
    m = probe.kin.model
    d = mujoco.MjData(m)
    local, bodies = _collision_points(m)

    def points(qv: np.ndarray) -> np.ndarray:
        d.qpos[:] = qv
        mujoco.mj_kinematics(m, d)
        return _world_points(m, d, local, bodies)

    at_stop, rest = points(q[k0]), points(q[k_rest])
    before = points(q[k0 - 1])
    commanded = points(q[0] + qdot_cmd[:k0].sum(axis=0) * t_s)
    return StopMeasurement(
        time_s=float((k_rest - k0) * t_s),
        distance_m=float(np.linalg.norm(rest - at_stop, axis=1).max()),
        speed_m_s=float(np.linalg.norm(at_stop - before, axis=1).max() / t_s),
        tracking_m=float(np.linalg.norm(commanded - at_stop, axis=1).max()),
        mode=scn.mode,
    )


def measure_reaction(
    robot: str = "youbot",
    *,
    skin: str = "base8",
    sensor_model: str = "vl53l5cx-8x8",
    human_speed: float = HUMAN_SPEED,
    t_s: float = 0.005,
    controller: str = "nsb-linear",
    params: dict[str, float] | None = None,
    skin_params: dict[str, float] | None = None,
    initial_q: list[float] | None = None,
    mode: str = "dynamic",
) -> ReactionMeasurement:
    r"""Walk a person head-on at the still robot and measure when its controller acts.

    The person (a cylinder of radius 0.25 m, 1.7 m tall, SkinBench's) walks along
    :math:`-x` at ``human_speed`` at the robot's base, from beyond the skin's sensed range;
    the robot holds its controlled point (a position task) with ``controller`` and
    ``params``, the skin's springs ``skin_params`` (rest length, threshold, range), reading
    ``sensor_model`` at its real timing (the memory as by default). :math:`T_p` is the time
    from the first tick that holds a reading of the person to the first tick with
    :math:`\lambda > 0`, when the avoidance starts to act. A spring controller acts once a
    spring is compressed past its threshold: without ``closing_gain`` that is
    :math:`f + \epsilon` from a sensor, whatever the range; with it the threshold grows by
    ``closing_gain`` times the closing speed its observer has estimated by then.

    Args:
        robot: a shipped robot or a robot file.
        skin: its skin.
        sensor_model: ``ideal`` or a time-of-flight model.
        human_speed: the person's speed [m/s].
        t_s: the control period [s].
        controller: the control law's name.
        params: its parameters (``closing_gain``, ``escape_gain``, ...).
        skin_params: the springs of every sensor (``rest_length``, ``threshold``, ``range``).
        initial_q: the robot's pose (None: each joint at 0, or mid-range when 0 is outside).
        mode: ``dynamic`` (the default) or ``kinematic``.

    Raises:
        InvalidName: an unknown sensor model.
        InvalidParameter: a speed that is not positive.
    """
    if sensor_model not in SENSOR_KINDS:
        from springskin.errors import InvalidName

        raise InvalidName("sensor model", sensor_model, SENSOR_KINDS)
    if not (np.isfinite(human_speed) and human_speed > 0):
        raise InvalidParameter("human_speed", f"a finite speed > 0 [m/s], got {human_speed}")
    probe = SkinController(robot, skin, task="position", dt=t_s)
    info = probe.kin.info
    if initial_q is None:
        lo, hi = info.q_min, info.q_max
        mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)
        q0 = np.where((lo <= 0) & (hi >= 0), 0.0, mid)
    else:
        q0 = np.asarray(initial_q, float)
    springs = dict(skin_params or {})
    reach = float(springs.get("range", np.max(probe.skin.range)))
    start = max(4.0, sensed_range(sensor_model, reach) + 1.5)  # out of sight at first
    fp = probe.kin.frame_pose(q0, probe.frame)
    person = {
        "name": "person",
        "type": "cylinder",
        "size": [0.25, 0.85],
        "pos": [start, 0.0, 0.85],
        "kind": "person",
        "motion": {"waypoints": [[-2.0, 0.0, 0.85]], "speed": float(human_speed)},
    }
    data = {
        "name": "reaction-test",
        "t_s": t_s,
        "duration": round((start - 0.35) / human_speed, 3),
        "physics_dt": 0.001,
        "seed": 1,
        "mode": mode,
        "figures": [],
        "sensor_model": {"kind": sensor_model, "fov_deg": 360.0, "self_sensing": False},
        "robot": [
            {
                "model": robot,
                "skin": skin,
                "skin_params": springs,
                "controller": controller,
                "params": dict(params or {}),
                "task": "position",
                "initial_q": q0.tolist(),
                "path": {"points": [fp.pos.tolist()]},
            }
        ],
        "obstacle": [person],
    }
    if sensor_model == "ideal":
        data["sensor_model"].pop("kind")
    scn = parse_scenario(data, "(reaction test)")
    sim = Simulation(scn, controller=controller, kinematic=mode == "kinematic")
    rec = sim.run()
    r = rec.robots[0].rec
    dist = np.where(np.isfinite(r["distance"]), r["distance"], np.inf)
    nearest = dist.min(axis=1)
    read = np.flatnonzero(np.isfinite(nearest))
    acted = np.flatnonzero(r["lam"] > 0.0)
    if read.size == 0 or acted.size == 0:
        return ReactionMeasurement(
            float("inf"), float("nan"), float("nan"), sensor_model, float(human_speed), mode
        )
    k0, k1 = int(read[0]), int(acted[0])
    return ReactionMeasurement(
        processing_s=float(max(k1 - k0, 0) * t_s),
        seen_m=float(nearest[k0]),
        acted_m=float(nearest[k1]),
        sensor_model=sensor_model,
        human_speed_m_s=float(human_speed),
        mode=scn.mode,
    )


def reaction_time(sensor_model: str, t_s: float) -> float:
    """:math:`T_r` [s]: the bound on the held reading's age plus one control period ``t_s``.

    ``ideal`` sensors are read every tick (the held reading is at most ``t_s`` old); a
    time-of-flight model's bound is :func:`springskin.sensing.schedule.max_age` of its
    datasheet timing (:func:`springskin.sensing.tof.tof_spec`).

    Raises:
        InvalidName: an unknown sensor model.
    """
    if sensor_model not in SENSOR_KINDS:
        from springskin.errors import InvalidName

        raise InvalidName("sensor model", sensor_model, SENSOR_KINDS)
    held = max_age(tof_spec(sensor_model)) if sensor_model in TOF_KINDS else t_s
    return float(held + t_s)


def sensed_range(sensor_model: str, skin_range: float) -> float:
    """How far the skin sees [m]: its range, cut to a time-of-flight model's own range.

    Raises:
        InvalidName: an unknown sensor model.
    """
    if sensor_model not in SENSOR_KINDS:
        from springskin.errors import InvalidName

        raise InvalidName("sensor model", sensor_model, SENSOR_KINDS)
    if sensor_model in TOF_KINDS:
        return float(min(tof_spec(sensor_model).range, skin_range))
    return float(skin_range)


def separation_distance(
    robot: str = "youbot",
    *,
    skin: str = "base8",
    sensor_model: str = "vl53l5cx-8x8",
    t_s: float = 0.001,
    human_speed: float = HUMAN_SPEED,
    intrusion: float = 0.0,
    robot_uncertainty: float = 0.0,
    mode: str = "dynamic",
    stop: StopMeasurement | None = None,
    reaction: ReactionMeasurement | None = None,
) -> SeparationDistance:
    """:math:`S_p` of ISO/TS 15066 for a robot with a skin of ``sensor_model`` sensors.

    Args:
        robot: a shipped robot or a robot file.
        skin: the skin (its ranges bound what the sensors can see).
        sensor_model: ``ideal`` or a time-of-flight model (:data:`TOF_KINDS`).
        t_s: the control period [s].
        human_speed: :math:`v_h` [m/s].
        intrusion: :math:`C` [m].
        robot_uncertainty: :math:`Z_r` [m].
        mode: the simulator's mode for the stop.
        stop: a stop measured before (:func:`measure_stop`); measured here when None.
        reaction: the controller's reaction measured before (:func:`measure_reaction`, for
            the same sensor model): its processing time :math:`T_p` is added to
            :math:`T_r`; None: :math:`T_p` = 0 (only the sensing's delay counted).

    Raises:
        InvalidName: an unknown sensor model.
        InvalidParameter: a negative speed or intrusion, or a reaction measured with
            another sensor model.
    """
    if sensor_model not in SENSOR_KINDS:
        from springskin.errors import InvalidName

        raise InvalidName("sensor model", sensor_model, SENSOR_KINDS)
    checked = (
        ("human_speed", human_speed),
        ("intrusion", intrusion),
        ("robot_uncertainty", robot_uncertainty),
        ("t_s", t_s),
    )
    for name, v in checked:
        if not np.isfinite(v) or v < 0 or (name == "t_s" and v == 0):
            raise InvalidParameter(name, f"a finite value >= 0 [m/s, m or s], got {v}")
    if reaction is not None and reaction.sensor_model != sensor_model:
        raise InvalidParameter(
            "reaction", f"one measured with {sensor_model!r}, got one of {reaction.sensor_model!r}"
        )
    ctl = SkinController(robot, skin, task="position", dt=t_s)
    stop = stop or measure_stop(robot, skin=skin, t_s=t_s, mode=mode)
    v_r = max_point_speed(ctl, np.asarray(ctl.limits.qdot_max, float))
    rng = sensed_range(sensor_model, float(np.max(ctl.skin.range)))
    if sensor_model in TOF_KINDS:
        spec = tof_spec(sensor_model)
        held = max_age(spec)
        sensing = (
            f"the held reading's age ≤ {held * 1e3:.1f} ms (frame period "
            f"{spec.period_s * 1e3:.1f} ms at the slowest clock, measurement "
            f"{spec.budget_s * 1e3:.1f} ms, bus wait and read {spec.read_s * 1e3:.1f} ms, "
            f"{spec.bus_size} sensor(s) a bus)"
        )
        slope = spec.bias_rel + spec.bias_dark  # the darkest target

        def sigma(dist: float) -> float:
            return spec.noise + spec.noise_rel * dist + max(0.0, spec.bias + slope * dist) / 3

        noise_src = (
            f"{sensor_model}: σ(d) = {spec.noise * 1e3:g} mm + {spec.noise_rel:g} d, bias "
            f"{spec.bias * 1e3:g} mm + {slope:g} d on a black target"
        )
    else:
        sensing = f"ideal sensors read every tick ({t_s * 1e3:g} ms), no latency"

        def sigma(dist: float) -> float:
            return 0.0

        noise_src = "ideal sensors: no noise"
    T_p = 0.0 if reaction is None else float(reaction.processing_s)
    T_r = reaction_time(sensor_model, t_s) + T_p
    if reaction is None:
        processing = "; processing: not measured (0)"
    elif np.isfinite(T_p):
        processing = (
            f" + processing {T_p * 1e3:.0f} ms (measured, {reaction.mode}: the controller "
            f"acted {T_p * 1e3:.0f} ms after its first reading of a person at "
            f"{reaction.human_speed_m_s:g} m/s, read at {reaction.seen_m:.2f} m, acting at "
            f"{reaction.acted_m:.2f} m)"
        )
    else:
        processing = (
            f" + processing: the controller never acted on a person at "
            f"{reaction.human_speed_m_s:g} m/s before it reached the robot (measured)"
        )
    T_s = stop.time_s
    S_h = human_speed * (T_r + T_s)
    S_r = v_r * T_r
    S_s = stop.distance_m
    Z_r = float(robot_uncertainty)
    fixed = S_h + S_r + S_s + intrusion + Z_r
    Z_d = 0.0
    for _ in range(50):  # Z_d = 3 σ(S_p): a contraction, since 3 σ_1 < 1
        Z_d = 3.0 * sigma(fixed + Z_d)
    terms = (
        Term(
            "S_h",
            S_h,
            f"v_h (T_r + T_s) = {human_speed:g} m/s × ({T_r:.3f} + {T_s:.3f}) s",
            "v_h: ISO/TS 15066 default (ISO 13855); T_r: " + sensing + f" + control "
            f"period {t_s * 1e3:g} ms" + processing + f"; T_s: measured stop ({stop.mode})",
        ),
        Term(
            "S_r",
            S_r,
            f"v_r T_r = {v_r:.3f} m/s × {T_r:.3f} s",
            "v_r: the fastest point of the collision geometry under the joint speed limits",
        ),
        Term(
            "S_s",
            S_s,
            f"measured: {S_s:.3f} m in {T_s:.3f} s from {stop.speed_m_s:.2f} m/s",
            f"simulator ({stop.mode}): every joint at its limit, then a zero command",
        ),
        Term("C", float(intrusion), f"{intrusion:g} m", "input (default 0: the body is sensed)"),
        Term("Z_d", Z_d, f"3 σ(S_p) + bias(S_p) = {Z_d * 1e3:.1f} mm", noise_src),
        Term(
            "Z_r",
            Z_r,
            f"{Z_r * 1e3:.1f} mm (the servos lag the command by {stop.tracking_m * 1e3:.0f} mm "
            "at full speed: not counted, the sensors are placed from the measured pose)",
            "input (default 0: joint positions are measured exactly in simulation)",
        ),
    )
    return SeparationDistance(
        robot=str(robot),
        sensor_model=sensor_model,
        reaction_time_s=T_r,
        robot_speed_m_s=v_r,
        human_speed_m_s=float(human_speed),
        stop=stop,
        terms=terms,
        sensor_range_m=rng,
        reaction=reaction,
    )
