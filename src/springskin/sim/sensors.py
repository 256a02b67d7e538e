"""A robot's simulated sensors in its world, and the self-sensing mask: what they do not see.

A sensor sees the obstacles, the other robots and, with ``[sensor_model] self_sensing``, its
own robot's links farther than :data:`SELF_SENSING_SKIP` jointed links along the chain (and
not a pair the robot's file allows to touch).
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from springskin.controller import SkinController
from springskin.errors import InvalidFile, SpringskinError
from springskin.robot.resolve import RobotFileWarning
from springskin.robot.skin import Skin
from springskin.sensing import SensorModel
from springskin.sim.scenario import Scenario
from springskin.sim.world import RobotInWorld, World

if TYPE_CHECKING:
    from springskin.sensing.faults import FaultySensors
    from springskin.sensing.system import IdealSensors, MixedSensors, ToFSensors

    #: A robot's simulated sensors, as :func:`make_sensors` builds them.
    SensorSystem = IdealSensors | ToFSensors | MixedSensors | FaultySensors

__all__ = ["SELF_SENSING_SKIP", "make_sensors", "warn_self_seen_at_rest"]

#: Chain distance (in jointed links) up to which a sensor does not see its own robot's links.
SELF_SENSING_SKIP = 2


def warn_self_seen_at_rest(
    world: World,
    rw: RobotInWorld,
    ctl: SkinController,
    sensors: SensorSystem,
    skin: Skin,
    q0: np.ndarray,
) -> None:
    """Warn when sensors see the robot's own body within their rest length at the start.

    Their springs are then compressed with nothing near: the robot pushes against itself.
    """
    try:
        sp = ctl.prepare(q0)
        reading = sensors.read(world.data, sp.pos, sp.normal, 0.0)
    except SpringskinError:
        return
    if reading.geom is None:  # time-of-flight sensors report no geoms
        ctl.reset()
        return
    own = {int(g) for g in rw.geoms}
    seen = []
    for k, (d, g) in enumerate(zip(reading.distance, reading.geom, strict=True)):
        if int(g) in own and np.isfinite(d) and d < skin.rest_length[k]:
            seen.append(f"{skin.names[k]} sees {world.geom_name(int(g))} at {d:.3f} m")
    ctl.reset()
    if seen:
        warnings.warn(
            f"robot {rw.spec.name!r}: at its initial pose {len(seen)} sensors see its own body "
            f"within their rest length r_k ({'; '.join(seen[:5])}"
            + ("; ..." if len(seen) > 5 else "")
            + "): their springs start compressed with nothing near; set [sensor_model] "
            "self_sensing = false, move those sensors, or start from another pose",
            RobotFileWarning,
            stacklevel=3,
        )


def _allowed(m: mujoco.MjModel, body: int, geom: int) -> bool:
    """Whether the robot's allowed-collision matrix hides a geom from a sensor's body.

    A pair excluded from contacts (touching by construction) is not an obstacle either.
    """
    if m.nexclude == 0:
        return False
    b2 = int(m.geom_bodyid[geom])
    sig = (min(body, b2) << 16) + max(body, b2)
    return bool(np.any(m.exclude_signature == sig))


def make_sensors(scn: Scenario, world: World, rw: RobotInWorld, skin: Skin) -> SensorSystem:
    """The simulated proximity sensors of one robot: what they see, and what they do not.

    A sensor sees the obstacles, the other robots and, with ``self_sensing``, its own robot's
    links farther than :data:`SELF_SENSING_SKIP` jointed links along the chain.
    """
    m = world.model
    own = set(int(g) for g in rw.geoms)
    others = [int(g) for o in world.robots if o is not rw for g in o.geoms]
    seen = list(world.obstacle_geoms) + others
    if scn.sensor_model.self_sensing:
        seen += sorted(own)
    seen_arr = np.array(seen, int)
    bodies = np.array([rw.bodies[link] for link in skin.links], int)

    def rigid(b: int) -> int:
        while m.body_jntnum[b] == 0 and m.body_parentid[b] != 0:
            b = int(m.body_parentid[b])
        return b

    def chain(b: int) -> list[int]:
        # the jointed bodies up to the world, and a robot's root welded to the world
        out = []
        while b > 0:
            if m.body_jntnum[b] > 0 or m.body_parentid[b] == 0:
                out.append(b)
            b = int(m.body_parentid[b])
        return out

    exclude = np.zeros((len(skin), len(seen_arr)), bool)
    for k, b in enumerate(bodies):
        rb = rigid(int(b))
        up = chain(rb)
        for j, g in enumerate(seen_arr):
            if int(g) not in own:
                continue
            rg = rw.rigid_of_geom[int(g)]
            up_g = chain(rg)
            if rg in up:
                dist = up.index(rg)
            elif rb in up_g:
                dist = up_g.index(rb)
            else:
                dist = SELF_SENSING_SKIP + 1
            exclude[k, j] = dist <= SELF_SENSING_SKIP or _allowed(m, int(b), int(g))
    sm = scn.sensor_model
    model = SensorModel(
        range=float(np.max(skin.range)),
        fov_deg=sm.fov_deg,
        noise_std=sm.noise_std,
        dropout=sm.dropout,
        seed=scn.seed * 1009 + rw.index,
    )
    # [sensor-model hook] ideal (ProximitySensors) or time-of-flight, per group
    from springskin.sensing.system import make_sensor_system

    try:
        system = make_sensor_system(
            m, seen_arr, exclude, sorted(own), skin.links, skin.names,
            float(np.max(skin.range)), sm, model, scn.seed * 1009 + rw.index,
        )  # fmt: skip
    except SpringskinError as err:
        raise InvalidFile(scn.source, "sensor_model", str(err)) from None
    if not sm.faults:
        return system
    # [sensor-model hook] faults put into the readings
    from springskin.sensing.faults import FaultySensors, faults_of

    faults = faults_of(sm.faults, skin.links, skin.names, scn.source)
    return FaultySensors(system, faults, seed=scn.seed * 1013 + rw.index)
