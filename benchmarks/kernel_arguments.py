"""Why the kinematics tick kernel takes its arrays one by one: grouping them costs 13-19 %.

The fused NSB step takes its inputs as tuples (readings, pose) since there the grouping is
free within noise. The kinematics kernel :func:`springskin.robot._kernels.tick_kernel` is a
few microseconds, and numba unboxes a tuple of arrays measurably slower than the same arrays
passed one by one; its 20 arguments are packed once per skin and frame into the plan that
:meth:`MujocoKinematics.tick <springskin.robot.kinematics.MujocoKinematics.tick>` unpacks.
This script times that kernel against a kernel that takes five tuples (poses, joint
constants, sensors, site, outputs) and unpacks them into it, alternating call by call on the
youBot with 17 sensors, and prints the medians and their ratio, three rounds::

    python benchmarks/kernel_arguments.py
"""

from __future__ import annotations

import numba
import numpy as np

from springskin.bench.kinematics import _skin
from springskin.bench.timing import alternate
from springskin.robot._kernels import tick_kernel
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.model import robot_info


@numba.njit(nogil=True, error_model="numpy")
def tick_grouped(poses, joints, sensors, site, out):
    """:func:`springskin.robot._kernels.tick_kernel` with its arguments in five tuples."""
    tick_kernel(*poses, *joints, *sensors, *site, *out)


def main(calls: int = 20000, rounds: int = 3) -> None:
    kin = MujocoKinematics("youbot", jit=True)
    info = robot_info("youbot", kin.model)
    skin = _skin(17, kin.model, info.link_names, 0)
    kin.tick(np.zeros(info.n), skin, info.ee_site)
    plan = kin._plans[(id(skin), info.ee_site)]
    a = plan.args
    groups = (a[0:6], a[6:9], a[9:12], a[12:14])
    shapes = (plan.vec_shape, plan.vec_shape, plan.jac_shape, 3, (3, 3), plan.frame_jac_shape)

    def flat(_q: np.ndarray) -> None:
        kin._tick_kernel(*a, *(np.empty(s) for s in shapes))

    def grouped(_q: np.ndarray) -> None:
        tick_grouped(*groups, tuple(np.empty(s) for s in shapes))

    qs = np.zeros((calls, info.n))
    print("tick kernel, youBot, 17 sensors: median per call [us]")
    for _ in range(rounds):
        t_flat, t_grouped = (np.median(s) / 1000.0 for s in alternate([flat, grouped], qs, 1000))
        ratio = t_grouped / t_flat
        print(f"  20 arguments {t_flat:.2f}   5 tuples {t_grouped:.2f}   ratio {ratio:.3f}")


if __name__ == "__main__":
    main()
