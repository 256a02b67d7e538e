"""The one exception family of springskin.

Every error caused by a user's input (a malformed file, an unknown name, an impossible
parameter) is a :class:`SpringskinError`. The command line catches this class alone and prints
its message as one line; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable, Sequence
from typing import Any

__all__ = [
    "SpringskinError",
    "InvalidName",
    "InvalidFile",
    "FileErrors",
    "NotARun",
    "closest",
    "did_you_mean",
    "field_parts",
    "file_error",
    "in_file_order",
]


def closest(name: str, valid: Iterable[str], n: int = 1) -> list[str]:
    """The valid names closest to ``name`` (case-insensitive), best first; [] if none is close.

    Args:
        name: what was asked for, e.g. a misspelt ``gama_o``.
        valid: the names that exist.
        n: how many suggestions at most.
    """
    pool = {str(v).lower(): str(v) for v in valid}
    hits = difflib.get_close_matches(str(name).lower(), list(pool), n=n, cutoff=0.6)
    return [pool[h] for h in hits]


def did_you_mean(name: str, valid: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest valid name, or ``""`` when none is close."""
    best = closest(name, valid)
    return f"; did you mean {best[0]!r}?" if best else ""


class SpringskinError(Exception):
    """Base class of every user-facing springskin error."""


class InvalidName(SpringskinError, KeyError):
    """An unknown name (controller, skin preset, scenario, link, ...) was asked for.

    The message lists the valid names.
    """

    def __init__(self, kind: str, name: str, valid: Iterable[str]) -> None:
        self.kind = kind
        self.name = name
        self.valid = sorted(valid)
        hint = did_you_mean(name, self.valid)
        listed = ", ".join(self.valid) or "(none)"
        super().__init__(f"unknown {kind} {name!r}{hint or ';'} valid: {listed}")

    def __str__(self) -> str:  # KeyError would quote the message otherwise
        return str(self.args[0])


class InvalidFile(SpringskinError, ValueError):
    """A file (skin, scenario) does not hold what was expected.

    Args:
        path: the file.
        field: the offending field path, e.g. ``sensor[3].rest_length``.
        expected: what was expected there.
    """

    def __init__(self, path: object, field: str, expected: str) -> None:
        self.path = str(path)
        self.field = field
        self.expected = expected
        super().__init__(f"{self.path}: {field}: {expected}")


class InvalidParameter(SpringskinError, ValueError):
    """A parameter or input has the wrong type, shape or value.

    Args:
        name: the parameter, e.g. ``gamma_o`` or ``TickInput.sensor_jac``.
        expected: what was expected, including what was given.
    """

    def __init__(self, name: str, expected: str) -> None:
        self.name = name
        self.expected = expected
        super().__init__(f"{name}: expected {expected}")


class NotARun(SpringskinError):
    """A folder is not the output of a run that springskin can read.

    Args:
        path: the folder or the file in it.
        what: what is missing or wrong, e.g. ``no recording.json``.
    """

    def __init__(self, path: object, what: str) -> None:
        self.path = str(path)
        self.what = what
        super().__init__(f"{self.path}: not a springskin run folder ({what})")


class UnsupportedRobot(SpringskinError, ValueError):
    """A robot model springskin cannot drive (a ball or free joint, no joint, no geometry)."""


class PeerUnavailable(SpringskinError):
    """A peer controller or benchmark needs a package that is not installed.

    Args:
        what: what needed it, e.g. ``controller 'qp-damper'``.
        package: the missing package(s).
        hint: how to install them.
    """

    def __init__(self, what: str, package: str, hint: str) -> None:
        self.what = what
        self.package = package
        super().__init__(f"{what} needs {package}, which is not installed here ({hint})")


class McapUnavailable(SpringskinError):
    """The ``mcap`` libraries are not installed."""

    def __init__(self, what: str) -> None:
        super().__init__(
            f"writing MCAP needs {what}: pip install 'springskin[ros2]' "
            "(or pip install mcap mcap-ros2-support)"
        )


class Ros2Error(SpringskinError):
    """Something on the ROS 2 side went wrong in a way the user can act on."""


class Ros2Unavailable(Ros2Error):
    """rclpy (or a message package) cannot be imported."""

    def __init__(self, detail: str) -> None:
        super().__init__(
            f"ROS 2 is not available here ({detail}); install the extra: "
            "pip install 'springskin[ros2]' (ROS 2 Kilted wheels, Python 3.11)"
        )


class BadMessage(Ros2Error):
    """A sensor message that cannot be decoded (its encoding, size or fields).

    The ROS 2 node counts it against the sensor and names it in its diagnostics; it never
    leaves a callback.
    """


class FileErrors(InvalidFile):
    """Several errors in one file, all reported at once (one line each).

    The first error is also available as :attr:`field` and :attr:`expected`, so code that
    handles a single :class:`InvalidFile` keeps working.

    Args:
        path: the file.
        problems: ``(field path, expected)`` pairs, in the file's order.
    """

    def __init__(self, path: object, problems: Sequence[tuple[str, str]]) -> None:
        if not problems:
            raise ValueError("FileErrors needs at least one problem")
        super().__init__(path, problems[0][0], problems[0][1])
        self.problems = [(str(f), str(e)) for f, e in problems]
        self.args = ("\n".join(f"{self.path}: {f}: {e}" for f, e in self.problems),)

    def __str__(self) -> str:
        return str(self.args[0])


def file_error(path: object, problems: Sequence[tuple[str, str]]) -> InvalidFile:
    """One :class:`InvalidFile` for one problem, a :class:`FileErrors` for several."""
    if len(problems) == 1:
        return InvalidFile(path, *problems[0])
    return FileErrors(path, problems)


_PART = re.compile(
    r"""\.?(?P<key>[^.\[\s]+)|\[(?P<index>\d+)\]|"""
    r""" \((?:'(?:[^'\\]|\\.)*'|"(?:[^"\\]|\\.)*")\)"""
)


def field_parts(field: str) -> tuple[str | int, ...]:
    """The keys and list indices of a field path, the entries' names left out.

    ``robot[0] ('youbot').initial_q[3]`` gives ``("robot", 0, "initial_q", 3)``;
    ``(top level)`` gives ``()``. Parsing stops where the path is not one of this form.
    """
    if field.startswith("("):
        return ()
    out: list[str | int] = []
    pos = 0
    while pos < len(field):
        m = _PART.match(field, pos)
        if m is None or m.end() == pos:
            break
        if m.group("key") is not None:
            out.append(m.group("key"))
        elif m.group("index") is not None:
            out.append(int(m.group("index")))
        pos = m.end()
    return tuple(out)


def _position(parts: tuple[str | int, ...], document: Any) -> tuple[int, ...]:
    """Where a field comes in a document: the rank of each key among its table's keys."""
    out = []
    node = document
    for part in parts:
        if isinstance(part, int):
            out.append(part)
            node = node[part] if isinstance(node, list) and 0 <= part < len(node) else None
        elif isinstance(node, dict):
            keys = list(node)
            out.append(keys.index(part) if part in keys else len(keys))
            node = node.get(part)
        else:
            out.append(0)
    return tuple(out)


def in_file_order(problems: Iterable[tuple[str, str]], document: Any) -> list[tuple[str, str]]:
    """Problems sorted as their fields appear in the file, each once.

    A parsed TOML document keeps its keys in the order of the text, so a field's rank among
    its table's keys is its place in the file; a field the file lacks (a missing one) comes
    after its table's others. Problems on the same field keep their order.

    Args:
        problems: ``(field path, message)`` pairs; the paths as :func:`field_parts` reads
            them.
        document: the file's content as parsed (dicts and lists).
    """
    unique = list(dict.fromkeys((str(f), str(e)) for f, e in problems))
    return sorted(unique, key=lambda p: _position(field_parts(p[0]), document))
