"""Parameter checks shared by the control modules (construction time only, never per tick)."""

from __future__ import annotations

import math
from numbers import Integral, Real

from springskin.control.types import InvalidParameter

__all__ = ["positive", "positive_int", "positive_vector", "nonnegative", "flag"]


def _real(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, Real):
        raise InvalidParameter(name, f"a real number, got {type(value).__name__} {value!r}")
    out = float(value)
    if math.isnan(out):
        raise InvalidParameter(name, "a number, got NaN")
    return out


def positive(name: str, value: object, *, allow_inf: bool = False) -> float:
    """Return ``value`` as a float after checking it is > 0 (and finite unless ``allow_inf``)."""
    out = _real(name, value)
    if not out > 0.0 or (math.isinf(out) and not allow_inf):
        bound = "> 0" if allow_inf else "finite and > 0"
        raise InvalidParameter(name, f"{bound}, got {out!r}")
    return out


def nonnegative(name: str, value: object) -> float:
    """Return ``value`` as a float after checking it is finite and >= 0."""
    out = _real(name, value)
    if not (out >= 0.0 and math.isfinite(out)):
        raise InvalidParameter(name, f"finite and >= 0, got {out!r}")
    return out


def positive_int(name: str, value: object) -> int:
    """Return ``value`` after checking it is an int >= 1 (bools are refused)."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise InvalidParameter(name, f"an integer >= 1, got {type(value).__name__} {value!r}")
    if value < 1:
        raise InvalidParameter(name, f"an integer >= 1, got {value!r}")
    return int(value)


def flag(name: str, value: object) -> bool:
    """Return ``value`` after checking it is a bool."""
    if not isinstance(value, bool):
        raise InvalidParameter(name, f"True or False, got {type(value).__name__} {value!r}")
    return value


def positive_vector(name: str, value: object, n: int) -> tuple[float, ...]:
    """Return ``value`` as a tuple of ``n`` floats after checking each is finite and > 0."""
    if isinstance(value, str) or not hasattr(value, "__len__"):
        raise InvalidParameter(name, f"{n} positive numbers, got {type(value).__name__}")
    items = list(value)  # type: ignore[call-overload]
    if len(items) != n:
        raise InvalidParameter(name, f"{n} positive numbers (one per joint), got {len(items)}")
    return tuple(positive(f"{name}[{i}]", v) for i, v in enumerate(items))
