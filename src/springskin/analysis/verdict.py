"""The verdict of a run: did it go well, in words and numbers.

A run can end with exit code 0 and a tidy summary table yet have gone badly: the robot hit
something, bent a joint past its limit, or never reached the end of its path. The verdict
reads a ``metrics.json``-style dict (nothing else, so an earlier run's folder can be judged
again) and checks four things:

* ``collisions == 0``: no robot-obstacle or robot-robot contact event;
* ``self_collisions == 0``: no contact between a robot's own links;
* ``joint_limit_violations == 0``: no tick with a joint beyond its limit (the text gives the
  deepest excursion and its joint);
* ``final_error_m <= goal_tolerance_m``: the controlled point ends within the tolerance of
  the goal, the path's last point. The tolerance comes from the metrics
  (``goal_tolerance_m``, the scenario's ``goal_tolerance``), else :data:`GOAL_TOLERANCE_M`.
  A run that ends before its path does (``path_end_s > duration_s``) fails as "goal not
  reached in time", whatever the error; a missed goal says why: outside the robot's reach by
  how much (``reach_gap_m``), or held off by the springs still compressed at the end
  (``final_compressed``), or neither (the path task had not settled).

``springskin run --check`` exits with code 3 when the verdict fails.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["GOAL_TOLERANCE_M", "Check", "Verdict", "verdict", "CHECK_EXIT_CODE"]

#: Default final path error under which the goal counts as reached [m].
GOAL_TOLERANCE_M = 0.02
#: Exit code of ``springskin run --check`` when the verdict fails.
CHECK_EXIT_CODE = 3


@dataclass(frozen=True)
class Check:
    """One criterion of the verdict.

    Attributes:
        key: the metric it reads, e.g. ``collisions``.
        ok: whether it passed; None when the metric is missing (not judged).
        text: what happened, in words and numbers (e.g. ``"3 collisions"``).
    """

    key: str
    ok: bool | None
    text: str


@dataclass(frozen=True)
class Verdict:
    """All criteria of one run.

    Attributes:
        checks: the four criteria, in a fixed order.
    """

    checks: tuple[Check, ...]

    @property
    def ok(self) -> bool:
        """True when no criterion failed (a missing metric is not a failure)."""
        return all(c.ok is not False for c in self.checks)

    @property
    def failed(self) -> tuple[Check, ...]:
        """The criteria that failed."""
        return tuple(c for c in self.checks if c.ok is False)

    def line(self) -> str:
        """One line: ``"OK: ..."`` or ``"FAILED: ..."`` followed by every criterion."""
        head = "OK" if self.ok else "FAILED"
        return f"{head}: " + ", ".join(c.text for c in self.checks)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "ok": self.ok,
            "line": self.line(),
            "checks": [{"key": c.key, "ok": c.ok, "text": c.text} for c in self.checks],
        }


def _count(m: dict[str, Any], key: str, one: str, many: str) -> Check:
    v = m.get(key)
    if v is None:
        return Check(key, None, f"{many}: not recorded")
    v = int(v)
    if v == 0:
        return Check(key, True, f"no {many}")
    return Check(key, False, f"{v} {one if v == 1 else many}")


def _length(v: float) -> str:
    if v >= 1.0:
        return f"{v:.2f} m"
    if v < 1e-5:
        return "< 0.01 mm"
    return f"{v * 100:.1f} cm" if v >= 0.001 else f"{v * 1000:.2f} mm"


def _limits(m: dict[str, Any]) -> Check:
    c = _count(m, "joint_limit_violations", "joint-limit violation", "joint-limit violations")
    depth, joint = m.get("joint_limit_depth"), m.get("joint_limit_joint")
    if c.ok is not False or not depth or joint is None:
        return c
    how = _length(depth) if m.get("joint_limit_unit") == "m" else _angle(depth)
    return Check(c.key, False, f"{c.text} (deepest {how} past {joint}'s limit)")


def _angle(v: float) -> str:
    return f"{v:.2f} rad" if v >= 0.1 else f"{v * 1000:.1f} mrad"


def _names(names: list[str], most: int = 4) -> str:
    shown = ", ".join(names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def _goal(m: dict[str, Any], tol: float) -> Check:
    final = m.get("final_error_m")
    if final is None:
        return Check("final_error_m", None, "goal: final error not recorded")
    need, ran = m.get("path_end_s"), m.get("duration_s")
    if need is not None and ran is not None and need > ran * (1 + 1e-9):
        return Check(
            "final_error_m",
            False,
            f"goal not reached in time: the path needs {need:.3g} s, the run "
            f"{ran:.3g} s (final error {_length(final)})",
        )
    if final <= tol:
        return Check("final_error_m", True, f"goal reached (final error {_length(final)})")
    text = f"goal missed by {_length(final)} (tolerance {_length(tol)})"
    gap, held = m.get("reach_gap_m"), m.get("final_compressed") or []
    why = []
    if gap is not None and gap > tol:
        why.append(f"outside reach by {_length(gap)}")
    if held:
        lam = m.get("final_lambda")
        at = f" at λ = {lam:.2f}" if lam is not None else ""
        why.append(f"held by the springs of {_names(list(held))}{at}")
    lam = m.get("final_lambda")
    if not held and lam is not None and lam > 0.01:  # springs the skin does not name (memory)
        why.append(f"held by the whole-body springs at λ = {lam:.2f}")
    if not why and gap is not None:
        why.append("within reach and no spring compressed: the path task had not settled")
    return Check("final_error_m", False, text + (": " + "; ".join(why) if why else ""))


def verdict(metrics: dict[str, Any], goal_tolerance_m: float | None = None) -> Verdict:
    """Judge a run from its metrics.

    Args:
        metrics: a ``metrics.json`` dict (the top level: the worst case over the robots).
        goal_tolerance_m: overrides the metrics' ``goal_tolerance_m`` [m].

    Returns:
        The verdict; ``verdict(m).line()`` is the line the CLI prints and the report shows.
    """
    tol = goal_tolerance_m
    if tol is None:
        tol = float(metrics.get("goal_tolerance_m") or GOAL_TOLERANCE_M)
    checks = [
        _count(metrics, "collisions", "collision", "collisions"),
        _count(metrics, "self_collisions", "self-collision", "self-collisions"),
        _limits(metrics),
        _goal(metrics, tol),
    ]
    return Verdict(tuple(checks))
