r"""Robots in a simulated world: resolved from a scenario, given joint servos when they lack them.

The shipped robots carry their own servos (a position actuator ``<joint>_pos`` on a reference
the simulation integrates from the commanded velocity, and a velocity actuator ``<joint>_vel``
on the command itself). A user's MJCF or URDF file usually does not: :func:`servo_spec` then
replaces its actuators by such a pair per joint, tuned from the joint-space inertia
:math:`M_{jj}` at the model's reference pose as a critically damped second-order servo of
natural frequency :data:`SERVO_HZ`:

.. math::

    k_p = M_{jj} (2\pi f_n)^2, \qquad k_v = 2 \sqrt{k_p M_{jj}}

(:math:`M_{jj}` floored at :data:`MIN_INERTIA`), with gravity compensated on every body
(``gravcomp = 1``), so an arm holds its pose without a steady-state error.
"""

from __future__ import annotations

import math
import warnings

import mujoco
import numpy as np

from springskin.errors import InvalidFile, SpringskinError
from springskin.robot.resolve import RobotModel, resolve_robot
from springskin.sim.scenario import RobotSpec, Scenario

__all__ = ["MIN_INERTIA", "SERVO_HZ", "has_servos", "resolve_scenario_robots", "servo_spec"]

#: Natural frequency of the generated joint servos [Hz].
SERVO_HZ = 8.0
#: Smallest joint-space inertia used for tuning a generated servo [kg m² or kg].
MIN_INERTIA = 1e-3


def resolve_scenario_robots(scn: Scenario) -> list[RobotModel]:
    """Every robot of a scenario, resolved against the scenario's folder (at load time).

    Raises:
        InvalidFile: a robot's model or frame is wrong; the message names ``robot[i].model``
            or ``robot[i].frame``.
    """
    out = []
    for i, r in enumerate(scn.robot):
        out.append(resolve_one(scn, i, r))
    return out


def resolve_one(scn: Scenario, i: int, r: RobotSpec) -> RobotModel:
    """One robot of a scenario (see :func:`resolve_scenario_robots`)."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            rm = resolve_robot(
                r.model,
                base_dir=scn.base_dir,
                name=r.model,
                packages=_relative(scn, r.packages),
                joints=r.joints,
                locked=r.locked,
                base=r.base,
            )
    except InvalidFile:
        raise
    except SpringskinError as err:
        raise InvalidFile(scn.source, f"robot[{i}] ({r.name!r}).model", str(err)) from None
    for w in caught:  # the default frame's choice does not matter when the scenario names one
        if r.frame is None or " chosen " not in str(w.message):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if r.frame is not None:
        try:
            rm = resolve_robot(rm, frame=r.frame)
        except SpringskinError as err:
            raise InvalidFile(scn.source, f"robot[{i}] ({r.name!r}).frame", str(err)) from None
    return rm


def _relative(scn: Scenario, packages: dict[str, str]) -> dict[str, str]:
    """Package folders relative to the scenario file (the robot file's folder otherwise)."""
    if not packages or scn.base_dir is None:
        return packages
    return {k: str((scn.base_dir / v).resolve()) for k, v in packages.items()}


def has_servos(spec: mujoco.MjSpec, joints: tuple[str, ...]) -> bool:
    """Whether every joint has its ``<joint>_pos`` and ``<joint>_vel`` actuators."""
    names = {a.name for a in spec.actuators}
    return all(f"{j}_pos" in names and f"{j}_vel" in names for j in joints)


def servo_spec(rm: RobotModel) -> mujoco.MjSpec:
    """The robot's editable spec, with joint servos (generated when the model lacks them)."""
    spec = rm.spec()
    joints = rm.info.joint_names
    if has_servos(spec, joints):
        return spec
    for act in list(spec.actuators):
        spec.delete(act)
    for key in list(spec.keys):  # a keyframe's ctrl lists the deleted actuators
        spec.delete(key)
    m = rm.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    if hasattr(d, "qM"):  # MuJoCo 3.x
        mujoco.mj_fullM(m, M, d.qM)
    else:  # MuJoCo 4.x
        mujoco.mj_fullM(m, d, M)
    w2 = (2 * math.pi * SERVO_HZ) ** 2
    for name in joints:
        dof = int(m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)])
        inertia = max(float(M[dof, dof]), MIN_INERTIA)
        kp = inertia * w2
        kv = 2.0 * math.sqrt(kp * inertia)
        spec.add_actuator(
            name=f"{name}_pos",
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            gainprm=[kp] + [0.0] * 9,
            biasprm=[0.0, -kp, 0.0] + [0.0] * 7,
        )
        spec.add_actuator(
            name=f"{name}_vel",
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            gainprm=[kv] + [0.0] * 9,
            biasprm=[0.0, 0.0, -kv] + [0.0] * 7,
        )
    for body in spec.bodies:
        body.gravcomp = 1.0
    return spec
