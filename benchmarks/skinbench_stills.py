"""Stills of SkinBench's whole-body scenes: the robot's covering spheres at the start, the
obstacle's motion and the end effector's path, in two views per scene.

Run ``python benchmarks/skinbench_stills.py [OUT.png]`` (default docs/skinbench_scenes.png).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from springskin.bench.skinbench import VERSION, scene_draw, scene_feasibility
from springskin.robot.kinematics import MujocoKinematics
from springskin.scenes.families import WHOLE_BODY
from springskin.scenes.primitives import obstacle_positions, robot_hull


def main(out: Path, scenes: int = 3) -> None:
    kin, hull = MujocoKinematics("youbot"), robot_hull()
    fig = plt.figure(figsize=(4.0 * scenes, 3.6 * 2 * len(WHOLE_BODY)))
    row = 0
    for family in WHOLE_BODY:
        for view, label in (((22, -58), "3-D"), ((0, -90), "side, x-z")):
            for i in range(scenes):
                d = scene_draw(family, i)
                ax = fig.add_subplot(
                    2 * len(WHOLE_BODY), scenes, row * scenes + i + 1, projection="3d"
                )
                pts = kin.sensor_points(np.asarray(d.q0, float), hull).pos
                ax.scatter(*pts.T, s=hull.radii * 1800, alpha=0.25, color="tab:blue")
                ob = d.obstacles[0]
                track = obstacle_positions(ob, np.linspace(0.0, d.duration, 15))
                if ob["type"] == "capsule":
                    c, h = np.asarray(ob["pos"]), ob["size"][1]
                    ax.plot([c[0] - h, c[0] + h], [c[1]] * 2, [c[2]] * 2, "k-", lw=3, label="bar")
                else:
                    ax.plot(*track.T, "r.-", label=f"{ob['type']} (its centre over time)")
                ee = np.asarray(d.ee_path)
                ax.plot(*ee.T, "g*-", ms=9, label="end-effector path")
                ax.set(xlim=(-0.4, 0.9), ylim=(-0.65, 0.65), zlim=(0.0, 1.3))
                ax.view_init(*view)
                feasible, how = scene_feasibility(family, i)
                ax.set_title(
                    f"{family} #{i} ({label}); {'feasible' if feasible else 'infeasible'} ({how})",
                    fontsize=8,
                )
                if i == 0:
                    ax.legend(fontsize=6, loc="upper left")
            row += 1
    fig.suptitle(f"SkinBench {VERSION}: whole-body scenes (robot: covering spheres at t = 0)")
    fig.tight_layout()
    fig.savefig(out, dpi=80)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/skinbench_scenes.png"))
