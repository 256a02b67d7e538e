"""springskin: reactive whole-body obstacle avoidance from distributed proximity sensing.

Virtual springs around sensor points on a robot's links, null-space-based behavioural (NSB)
control, and a continuous task combination function. The one object a user builds is
:class:`SkinController` (:mod:`springskin.controller`), with a controller object
(``NSB(combination=Linear(eps=0.08), gains=Gains(1, 2))``, ``APF(...)``, ``QPDamper(...)``,
:mod:`springskin.control.laws`) or a law of one's own (:class:`Law`); see the README for the
layout.
"""

from __future__ import annotations

from typing import Any

from springskin.errors import SpringskinError

__all__ = [
    "APF",
    "DLS",
    "NSB",
    "Arctan",
    "Closing",
    "Combination",
    "ControllerParams",
    "Crisp",
    "Escape",
    "Gains",
    "Law",
    "Linear",
    "QPDamper",
    "Sidestep",
    "SkinController",
    "SpringskinError",
    "Springs",
    "Target",
    "Tick",
    "__version__",
]
__version__ = "0.1.0"

# Imported on first use, so that ``import springskin`` stays light (no MuJoCo, no numba).
_LAZY = {
    "SkinController": "springskin.controller",
    "Target": "springskin.controller",
    "ControllerParams": "springskin.control.params",
    "Combination": "springskin.control.params",
    "Gains": "springskin.control.params",
    "Springs": "springskin.control.params",
    "NSB": "springskin.control.laws",
    "APF": "springskin.control.laws",
    "Linear": "springskin.control.laws",
    "Arctan": "springskin.control.laws",
    "Crisp": "springskin.control.laws",
    "Escape": "springskin.control.laws",
    "Closing": "springskin.control.laws",
    "Sidestep": "springskin.control.laws",
    "DLS": "springskin.control.laws",
    "Law": "springskin.control.laws",
    "Tick": "springskin.control.laws",
    "QPDamper": "springskin.peers",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'springskin' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(module), name)
