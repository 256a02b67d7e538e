"""Randomized-scene sweeps: many seeded scenes, every controller, failure rates.

``springskin sweep`` generates random scenes (:mod:`springskin.scenes.random_scenes`; the
feasibility rule is :mod:`springskin.scenes.feasibility`), runs every controller on every
scene on a local process pool or a Ray cluster (:mod:`springskin.sweep.runner`) and writes
``sweep.json`` with a summary table (:mod:`springskin.sweep.report`).
``springskin sweep --replay SEED`` reruns one scene alone with the figures and report of
``springskin run``.
"""

from springskin.scenes.feasibility import scenario_feasibility as feasibility
from springskin.scenes.random_scenes import generate_scene
from springskin.sweep.report import print_summary
from springskin.sweep.runner import replay_scene, run_sweep, sweep_command
from springskin.sweep.scenes import scene_seed

__all__ = [
    "feasibility",
    "generate_scene",
    "print_summary",
    "replay_scene",
    "run_sweep",
    "scene_seed",
    "sweep_command",
]
