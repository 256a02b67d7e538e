"""Analysis and figures: drawing the robot, its sensors and the recorded runs.

The metrics (:mod:`~springskin.analysis.metrics`), the figures
(:mod:`~springskin.analysis.figures`) and the verdicts read a run's
:class:`~springskin.sim.recorder.Recording` only: plain arrays and small dataclasses, never a
controller, kinematics, MjData or world. So ``springskin report DIR`` computes them again from a
run's folder (:meth:`Recording.load <springskin.sim.recorder.Recording.load>`). The robot
pictures of ``springskin model`` draw a robot model, and the studies run scenarios.
"""
