"""The one exception family of springskin.

Every error caused by a user's input (a malformed file, an unknown name, an impossible
parameter) is a :class:`SpringskinError`. The command line catches this class alone and prints
its message as one line; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

from collections.abc import Iterable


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
        super().__init__(f"unknown {kind} {name!r}; valid: {', '.join(self.valid) or '(none)'}")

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
