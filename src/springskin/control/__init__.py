r"""Controllers: joint velocities from proximity readings, kinematics and a path (no simulator).

One :class:`TickInput` per tick goes into a controller's ``step``; a :class:`Command` with
:class:`Diagnostics` comes out. The pieces, one module each:

- :mod:`~springskin.control.types`: the tick data, limits and the controller protocol.
- :mod:`~springskin.control.readings`: which readings count (failed, disabled, nothing seen).
- :mod:`~springskin.control.tasks`: the spring (avoidance) task and the path tasks.
- :mod:`~springskin.control.dls`: damped least squares for the path task.
- :mod:`~springskin.control.combination`: task combination functions :math:`\lambda`.
- :mod:`~springskin.control.nsb`: the null-space-based behavioural controller.
- :mod:`~springskin.control.apf`: the artificial potential field baseline.
- :mod:`~springskin.control.safety`: the safety envelope applied to every command.
- :mod:`~springskin.control.metrics`: chattering and total variation.
- :mod:`~springskin.control.laws`: controllers as objects (``NSB``, ``APF``, their
  combination functions and options) and the protocol of a law of one's own (``Law``).
- :mod:`~springskin.control.registry`: controllers by name (a scenario's ``controller``).
- :mod:`~springskin.control._kernels`: the NSB step compiled with numba (same law, same
  numbers; the numpy modules above are the reference it is tested against).

This package imports numpy alone; the NSB controllers bring in numba for their compiled step
(``jit=False`` or ``SPRINGSKIN_NO_JIT=1``: numpy only). Nothing here needs a simulator, so the
same controller drives a simulated robot, a real one or a benchmark.
"""

from springskin.control.apf import APFController
from springskin.control.combination import (
    ArctanCombination,
    CrispCombination,
    LinearCombination,
    TaskCombination,
    combination_margin,
)
from springskin.control.dls import DampedLeastSquares
from springskin.control.laws import (
    APF,
    DLS,
    NSB,
    Arctan,
    Closing,
    ControllerSpec,
    Crisp,
    Escape,
    Law,
    Linear,
    Own,
    Sidestep,
    Tick,
)
from springskin.control.metrics import chattering, total_variation
from springskin.control.nsb import NSBController, null_projector, row_pinv
from springskin.control.readings import classify_readings
from springskin.control.registry import (
    CONTROLLER_NAMES,
    CONTROLLERS,
    controller_names,
    make_controller,
    spec_for,
)
from springskin.control.safety import SafetyEnvelope
from springskin.control.tasks import (
    PATH_TASK_NAMES,
    PathTask,
    SpringState,
    make_path_task,
    orientation_error,
    spring_task,
)
from springskin.control.types import (
    Command,
    Controller,
    Diagnostics,
    InvalidParameter,
    Limits,
    TickInput,
)

__all__ = [
    "APF",
    "DLS",
    "NSB",
    "Arctan",
    "Closing",
    "ControllerSpec",
    "Crisp",
    "Escape",
    "Law",
    "Linear",
    "Own",
    "Sidestep",
    "Tick",
    "APFController",
    "ArctanCombination",
    "CONTROLLER_NAMES",
    "CONTROLLERS",
    "Command",
    "Controller",
    "CrispCombination",
    "DampedLeastSquares",
    "Diagnostics",
    "InvalidParameter",
    "Limits",
    "LinearCombination",
    "NSBController",
    "PATH_TASK_NAMES",
    "PathTask",
    "SafetyEnvelope",
    "SpringState",
    "TaskCombination",
    "TickInput",
    "chattering",
    "classify_readings",
    "combination_margin",
    "controller_names",
    "make_controller",
    "make_path_task",
    "null_projector",
    "orientation_error",
    "row_pinv",
    "spec_for",
    "spring_task",
    "total_variation",
]
