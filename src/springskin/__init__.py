"""springskin: reactive whole-body obstacle avoidance from distributed proximity sensing.

Virtual springs around sensor points on a robot's links, null-space-based behavioural (NSB)
control, and a continuous task combination function. The one object a user builds is
:class:`SkinController` (:mod:`springskin.controller`); see the README for the layout.
"""

from __future__ import annotations

from typing import Any

from springskin.errors import SpringskinError

__all__ = [
    "Combination",
    "ControllerParams",
    "Gains",
    "SkinController",
    "SpringskinError",
    "Springs",
    "Target",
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
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'springskin' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(module), name)
