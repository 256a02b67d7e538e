"""The tables a run's metrics are shown in, on the command line of springskin and of its ROS 2 part.

Both :mod:`springskin.cli` and :mod:`springskin.ros2.cli` print a run's summary; the tables
are built here so that neither imports the other. Every table fits 80 columns.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rich import box
from rich.markup import escape
from rich.table import Table

__all__ = ["COMPACT", "SUMMARY_KEYS", "compare_table", "fmt", "side_by_side_table", "summary_table"]

#: The metrics of a run's summary: (metrics.json key, label).
SUMMARY_KEYS: tuple[tuple[str, str], ...] = (
    ("collisions", "collisions"),
    ("self_collisions", "self-collisions"),
    ("min_clearance_m", "min clearance [m]"),
    ("path_rms_error_m", "path RMS error [m]"),
    ("path_max_error_m", "path max error [m]"),
    ("joint_limit_violations", "joint-limit violations"),
    ("final_error_m", "final error [m]"),
    ("return_time_s", "return time [s]"),
    ("chattering", "chattering"),
    ("control_step_us_median", "step median [µs]"),
    ("realtime_factor", "realtime factor"),
)

#: The columns of the table of several controllers on one scene: (key, two-line label).
COMPARE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("collisions", "hits"),
    ("joint_limit_violations", "limits"),
    ("min_clearance_m", "clear.\n[m]"),
    ("path_max_error_m", "max err\n[m]"),
    ("path_rms_error_m", "RMS\n[m]"),
    ("return_time_s", "return\n[s]"),
    ("chattering", "chatter"),
    ("control_step_us_median", "step\n[µs]"),
)

#: Compact tables (no vertical rules) so that they fit 80 columns.
COMPACT: dict[str, Any] = {"header_style": "bold", "show_edge": False, "pad_edge": False}


def fmt(v: Any, digits: int = 4) -> str:
    """A metric's value as shown: ``-`` for none, floats to ``digits`` significant digits."""
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def summary_table(metrics: Mapping[str, Any], title: str) -> Table:
    """One run's metrics (:data:`SUMMARY_KEYS`), a row each."""
    return side_by_side_table(title, {"value": metrics})


def side_by_side_table(title: str, runs: Mapping[str, Mapping[str, Any]]) -> Table:
    """Several runs' metrics (:data:`SUMMARY_KEYS`) in one column each, headed by ``runs``' keys."""
    table = Table(title=title, header_style="bold")
    table.add_column("metric")
    for name in runs:
        table.add_column(escape(name), justify="right")
    for key, label in SUMMARY_KEYS:
        table.add_row(escape(label), *(fmt(m.get(key)) for m in runs.values()))
    return table


def compare_table(per: Mapping[str, Mapping[str, Any]]) -> Table:
    """One row per controller (:data:`COMPARE_COLUMNS`; the verdict lines say the rest)."""
    table = Table(title="controllers on the same scene", box=box.SIMPLE_HEAD, **COMPACT)
    table.add_column("controller", no_wrap=True)
    for _, label in COMPARE_COLUMNS:
        table.add_column(escape(label), justify="right", no_wrap=True)
    for name, m in per.items():
        table.add_row(name, *(fmt(m.get(k), 3) for k, _ in COMPARE_COLUMNS))
    return table
