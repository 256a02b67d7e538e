r"""SkinBench's person family against the protective separation distance of ISO/TS 15066.

:mod:`springskin.safety` computes :math:`S_p = S_h + S_r + S_s + C + Z_d + Z_r` for a robot,
its skin and a sensor model. The claim it supports: **with the skin's range at least**
:math:`S_p`, **a person approaching at** :math:`v_h` **never comes closer than** :math:`C`
(the intrusion distance). :func:`person_check` checks it on one ``person-approach`` scene
(:mod:`springskin.scenes.families`: a person walking at the holding base, its skin's range
:data:`~springskin.scenes.families.PERSON_RANGE`): it computes :math:`S_p` for the youBot on
its shipped real-sensor skin ``tof87`` (by default; the family's springs on it) with the
sensor model at the scene's control period and the person's own speed as :math:`v_h`, the
controller's processing time :math:`T_p` part of :math:`T_r`
(:func:`springskin.safety.measure_reaction`: a person walking head-on at the same robot,
skin, springs, contestant and sensor model; measured once per speed and sensor model), runs
the scene (a contestant of SkinBench, by default nsb-linear with the escape and the closing
springs; with a time-of-flight model the skin's memory is on, as by default), and compares
the smallest exact distance between the robot and the person over the run with :math:`C`.

The claim *covers* a scene when the sensed range (the skin's, cut to the sensor model's
own) is at least :math:`S_p` at the person's speed; it *holds* when the smallest distance
is at least :math:`C`. :math:`S_p` is a stopping argument (the robot is taken to stop when
the person is seen); the skin's controller moves away instead, which the check measures.
"""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

from springskin.errors import SpringskinError
from springskin.scenes.families import PERSON_RANGE, SCENE_T_S

if TYPE_CHECKING:
    from springskin.safety import ReactionMeasurement, StopMeasurement

__all__ = ["PersonCheck", "person_check"]

FAMILY = "person-approach"
#: The skin the check runs on by default: the youBot's shipped real-sensor skin.
SKIN = "tof87"
#: The family's pose of the robot (the arm stowed) and its base's springs.
_STOWED_Q = (0.0, 0.0, 0.0, 0.0, 1.4, 1.0, 0.5, 0.0)
_SPRINGS = (("rest_length", 0.9), ("threshold", 0.4), ("range", PERSON_RANGE))


@functools.lru_cache(maxsize=32)
def reaction(
    skin: str,
    sensor_model: str,
    speed: float,
    contestant: str,
    mode: str,
    extra: tuple[tuple[str, float], ...] = (),
    skin_range: float = PERSON_RANGE,
) -> ReactionMeasurement:
    """The controller's reaction to a person walking head-on at ``speed`` (cached).

    :func:`springskin.safety.measure_reaction` with the family's robot: the pose with the arm
    stowed, the base's springs (range ``skin_range``, the family's
    :data:`~springskin.scenes.families.PERSON_RANGE` by default) on every sensor of ``skin``,
    the contestant's controller and parameters (``extra`` over them), the scene's control
    period.
    """
    from springskin.bench.skinbench import CONTESTANTS
    from springskin.safety import measure_reaction

    controller, params = CONTESTANTS[contestant]
    params = {**params, **dict(extra)}
    springs = {**dict(_SPRINGS), "range": float(skin_range)}
    return measure_reaction(
        "youbot",
        skin=skin,
        sensor_model=sensor_model,
        human_speed=speed,
        t_s=SCENE_T_S,
        controller=controller,
        params={"gamma_o": 1.0, "gamma_g": 2.0, "eps": 0.08, **params},
        skin_params=springs,
        initial_q=list(_STOWED_Q),
        mode=mode,
    )


@dataclass(frozen=True)
class PersonCheck:
    """One ``person-approach`` scene against :math:`S_p`.

    Attributes:
        index: the scene's index.
        speed_m_s: the person's walking speed, taken as :math:`v_h` [m/s].
        sensor_model: the sensor model.
        contestant: the SkinBench contestant that ran.
        mode: the simulator's mode.
        skin: the skin the robot wore.
        processing_s: the controller's measured processing time :math:`T_p`, part of
            :math:`T_r` [s].
        S_p_m: :math:`S_p` at the person's speed [m].
        range_m: the skin's sensed range [m].
        intrusion_m: :math:`C` [m].
        min_distance_m: the smallest exact distance between robot and person [m]
            (negative: they overlapped).
        collisions: contact events.
    """

    index: int
    speed_m_s: float
    sensor_model: str
    contestant: str
    mode: str
    skin: str
    processing_s: float
    S_p_m: float
    range_m: float
    intrusion_m: float
    min_distance_m: float
    collisions: int

    @property
    def covered(self) -> bool:
        """The skin sees at least as far as :math:`S_p`."""
        return self.range_m >= self.S_p_m

    @property
    def holds(self) -> bool:
        """The person never came closer than :math:`C`."""
        return self.collisions == 0 and self.min_distance_m >= self.intrusion_m

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {**asdict(self), "covered": self.covered, "holds": self.holds}


def person_check(
    index: int,
    sensor_model: str,
    *,
    contestant: str = "nsb-linear+escape+closing",
    mode: str = "dynamic",
    intrusion: float = 0.0,
    stop: StopMeasurement | None = None,
    skin: str = SKIN,
    params: dict[str, float] | None = None,
    skin_range: float | None = None,
) -> PersonCheck:
    """Run ``person-approach`` scene ``index`` and compare it with :math:`S_p`.

    Args:
        index: the scene's index (>= 0).
        sensor_model: ``ideal`` or a time-of-flight model.
        contestant: a SkinBench contestant that reads the sensors.
        mode: ``dynamic`` (the default) or ``kinematic``.
        intrusion: :math:`C` [m].
        stop: the youBot's stop (:func:`springskin.safety.measure_stop`); measured here
            (dynamic mode) when None.
        skin: the robot's skin (the family's springs on its sensors; ``base8``: the
            family's own).
        params: controller parameters over the contestant's (``closing_gain``, ...).
        skin_range: the base's springs' range [m] (None: the family's
            :data:`~springskin.scenes.families.PERSON_RANGE`).

    Raises:
        SpringskinError: a bad index, sensor model, contestant, mode or skin.
    """
    from springskin.analysis.metrics import run_metrics
    from springskin.bench.skinbench import CONTESTANTS, MODES, scene_draw, skinbench_scene
    from springskin.safety import measure_stop, sensed_range, separation_distance
    from springskin.sim.runner import simulate

    if contestant not in CONTESTANTS or CONTESTANTS[contestant][0] == "mink":
        sensing = ", ".join(c for c in CONTESTANTS if CONTESTANTS[c][0] != "mink")
        raise SpringskinError(f"contestant: expected one of {sensing}, got {contestant!r}")
    if mode not in MODES:
        raise SpringskinError(f"mode: expected {' or '.join(map(repr, MODES))}, got {mode!r}")
    draw = scene_draw(FAMILY, index)
    speed = float(draw.obstacles[0]["motion"]["speed"])
    stop = stop or measure_stop("youbot", skin="base8", t_s=0.001)
    extra = tuple(sorted((params or {}).items()))
    reach = PERSON_RANGE if skin_range is None else float(skin_range)
    if not (reach > 0 and reach < float("inf")):
        raise SpringskinError(f"skin_range: expected a finite range > 0 [m], got {skin_range!r}")
    merged = {**CONTESTANTS[contestant][1], **dict(extra)}
    scn = skinbench_scene(FAMILY, index, merged, mode=mode, sensor_model=sensor_model, skin=skin)
    if skin_range is not None:
        robots = [
            r.model_copy(update={"skin_params": {**(r.skin_params or {}), "range": reach}})
            for r in scn.robot
        ]
        scn = scn.model_copy(update={"robot": robots})
    react = reaction(skin, sensor_model, speed, contestant, mode, extra, reach)
    sp = separation_distance(
        "youbot",
        skin=skin,
        sensor_model=sensor_model,
        t_s=SCENE_T_S,
        human_speed=speed,
        intrusion=intrusion,
        stop=stop,
        reaction=react,
    )
    controller = CONTESTANTS[contestant][0]
    m = run_metrics(simulate(scn, controller=controller, kinematic=mode == "kinematic"))
    return PersonCheck(
        index=index,
        speed_m_s=speed,
        sensor_model=sensor_model,
        contestant=contestant,
        mode=mode,
        skin=skin,
        processing_s=float(react.processing_s),
        S_p_m=sp.total,
        range_m=sensed_range(sensor_model, reach),
        intrusion_m=float(intrusion),
        min_distance_m=float(m["min_clearance_m"]),
        collisions=int(m["collisions"]),
    )
