"""The scene library: every generated scene and the one rule that says which are feasible.

- :mod:`springskin.scenes.primitives`: obstacle dicts, their distances and motion, the
  robot's covering spheres, the youBot's poses and skins shared by all scenes;
- :mod:`springskin.scenes.random_scenes`: the sweep's random scenes, one seed one scene;
- :mod:`springskin.scenes.families`: SkinBench's scene families;
- :mod:`springskin.scenes.traps`: small scenes where the thesis's law is known to fail;
- :mod:`springskin.scenes.feasibility`: the feasibility rule, per sensor model.
"""

from springskin.scenes.families import FAMILIES, WHOLE_BODY, Draw
from springskin.scenes.feasibility import Feasibility, scenario_feasibility
from springskin.scenes.primitives import RobotHull, robot_hull
from springskin.scenes.random_scenes import generate_scene, generate_scene_data

__all__ = [
    "FAMILIES",
    "WHOLE_BODY",
    "Draw",
    "Feasibility",
    "RobotHull",
    "generate_scene",
    "generate_scene_data",
    "robot_hull",
    "scenario_feasibility",
]
