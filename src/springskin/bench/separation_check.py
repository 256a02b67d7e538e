r"""SkinBench's person family against the protective separation distance of ISO/TS 15066.

:mod:`springskin.safety` computes :math:`S_p = S_h + S_r + S_s + C + Z_d + Z_r` for a robot,
its skin and a sensor model. The claim it supports: **with the skin's range at least**
:math:`S_p`, **a person approaching at** :math:`v_h` **never comes closer than** :math:`C`
(the intrusion distance). :func:`person_check` checks it on one ``person-approach`` scene
(:mod:`springskin.scenes.families`: a person walking at the holding base, its skin's range
:data:`~springskin.scenes.families.PERSON_RANGE`): it computes :math:`S_p` for the youBot's
``base8`` skin with the sensor model at the scene's control period and the person's own
speed as :math:`v_h`, runs the scene (a contestant of SkinBench, by default nsb-linear with
the escape and the closing springs; with a time-of-flight model the skin's memory is on, as
by default), and compares the smallest exact distance between the robot and the person over
the run with :math:`C`.

The claim *covers* a scene when the sensed range (the skin's, cut to the sensor model's
own) is at least :math:`S_p` at the person's speed; it *holds* when the smallest distance
is at least :math:`C`. :math:`S_p` is a stopping argument (the robot is taken to stop when
the person is seen); the skin's controller moves away instead, which the check measures.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

from springskin.errors import SpringskinError
from springskin.scenes.families import PERSON_RANGE, SCENE_T_S

if TYPE_CHECKING:
    from springskin.safety import StopMeasurement

__all__ = ["PersonCheck", "person_check"]

FAMILY = "person-approach"


@dataclass(frozen=True)
class PersonCheck:
    """One ``person-approach`` scene against :math:`S_p`.

    Attributes:
        index: the scene's index.
        speed_m_s: the person's walking speed, taken as :math:`v_h` [m/s].
        sensor_model: the sensor model.
        contestant: the SkinBench contestant that ran.
        mode: the simulator's mode.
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

    Raises:
        SpringskinError: a bad index, sensor model, contestant or mode.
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
    sp = separation_distance(
        "youbot",
        skin="base8",
        sensor_model=sensor_model,
        t_s=SCENE_T_S,
        human_speed=speed,
        intrusion=intrusion,
        stop=stop,
    )
    controller, params = CONTESTANTS[contestant]
    scn = skinbench_scene(FAMILY, index, params, mode=mode, sensor_model=sensor_model)
    m = run_metrics(simulate(scn, controller=controller, kinematic=mode == "kinematic"))
    return PersonCheck(
        index=index,
        speed_m_s=speed,
        sensor_model=sensor_model,
        contestant=contestant,
        mode=mode,
        S_p_m=sp.total,
        range_m=sensed_range(sensor_model, PERSON_RANGE),
        intrusion_m=float(intrusion),
        min_distance_m=float(m["min_clearance_m"]),
        collisions=int(m["collisions"]),
    )
