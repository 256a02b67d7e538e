"""The tables a run's metrics are shown in, on the command line of springskin and of its ROS 2 part.

Both :mod:`springskin.cli` and :mod:`springskin.ros2.cli` print a run's summary; the tables
are built here so that neither imports the other. Every table has a title and fits 80
columns; :func:`fit_width` splits a wider one (a narrow terminal) into parts that each repeat
its first column, so that no number is cut. :func:`verdict_lines` breaks a verdict between its
criteria, never inside one.
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence
from typing import Any

from rich import box
from rich.cells import cell_len
from rich.console import Console
from rich.markup import escape
from rich.table import Table
from rich.text import Text

__all__ = [
    "COMPACT",
    "SUMMARY_KEYS",
    "compare_table",
    "fit_width",
    "fmt",
    "health_table",
    "side_by_side_table",
    "summary_table",
    "verdict_lines",
]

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


def health_table(metrics: Mapping[str, Any]) -> Table | None:
    """The sensors whose health was not ok during the run (None: every one was, or no checks).

    Counts in ticks (ghost frames held back in frames), from ``metrics["sensor_health"]``.
    """
    rows = metrics.get("sensor_health") or []
    if not rows:
        return None
    table = Table(title="skin health", **COMPACT)
    for head in ("sensor", "state", "failed", "stuck", "empty", "blind", "stale", "ghosts held"):
        table.add_column(head, justify="left" if head in ("sensor", "state") else "right")
    for h in rows:
        who = h["name"] if "robot" not in h else f"{h['robot']}/{h['name']}"
        table.add_row(
            who, h["state"], *(str(h.get(k, 0)) for k in ("failed_ticks", "stuck_ticks",
                                                          "empty_ticks", "blind_ticks",
                                                          "stale_ticks", "ghost_frames")),
        )  # fmt: skip
    return table


def side_by_side_table(title: str, runs: Mapping[str, Mapping[str, Any]]) -> Table:
    """Several runs' metrics (:data:`SUMMARY_KEYS`) in one column each, headed by ``runs``' keys."""
    table = Table(title=title, header_style="bold", title_justify="left")
    table.add_column("metric", no_wrap=True)
    for name in runs:
        table.add_column(escape(name), justify="right", no_wrap=True)
    for key, label in SUMMARY_KEYS:
        table.add_row(escape(label), *(fmt(m.get(key)) for m in runs.values()))
    return table


def compare_table(per: Mapping[str, Mapping[str, Any]]) -> Table:
    """One row per controller (:data:`COMPARE_COLUMNS`; the verdict lines say the rest)."""
    table = Table(
        title="controllers on the same scene",
        title_justify="left",
        box=box.SIMPLE_HEAD,
        **COMPACT,
    )
    table.add_column("controller", no_wrap=True)
    for _, label in COMPARE_COLUMNS:
        table.add_column(escape(label), justify="right", no_wrap=True)
    for name, m in per.items():
        table.add_row(name, *(fmt(m.get(k), 3) for k, _ in COMPARE_COLUMNS))
    return table


def fit_width(table: Table, console: Console) -> list[Table]:
    """``table`` as it is when it fits ``console``'s width, else split by its columns.

    Each part keeps the first column (the row's name) and as many of the others as fit, in
    their order; the parts are titled ``"<title> (1/2)"`` and so on. A cell is never cut
    (rich would shorten it to ``0.…``) unless one column alone is wider than the console.
    """
    width = console.width
    if _natural_width(table, console) <= width or len(table.columns) <= 2:
        return [table]
    first, rest = table.columns[0], table.columns[1:]
    groups: list[list[int]] = [[]]
    for i in range(len(rest)):
        trial = _part(table, first, [rest[j] for j in [*groups[-1], i]], "")
        if groups[-1] and _natural_width(trial, console) > width:
            groups.append([])
        groups[-1].append(i)
    if len(groups) == 1:
        return [table]
    title = str(table.title or "")
    parts = [
        _part(table, first, [rest[j] for j in g], f"{title} ({k + 1}/{len(groups)})")
        for k, g in enumerate(groups)
    ]
    for part in parts:  # a title on one line, not wrapped to a narrow part's width
        part.min_width = min(cell_len(str(part.title)), width)
    return parts


def _natural_width(table: Table, console: Console) -> int:
    """The width ``table`` takes without wrapping or cutting a cell [columns]."""
    from rich.measure import Measurement

    options = console.options.update(width=10_000)
    return Measurement.get(console, options, table).maximum


def _part(table: Table, first: Any, columns: Sequence[Any], title: str) -> Table:
    """A table of ``first`` and ``columns`` of ``table`` (their headers, cells and styles)."""
    part = Table(
        title=title or None,
        title_justify=table.title_justify,
        box=table.box,
        show_edge=table.show_edge,
        pad_edge=table.pad_edge,
        header_style=table.header_style,
        collapse_padding=table.collapse_padding,
    )
    cols = [first, *columns]
    for c in cols:
        part.add_column(c.header, justify=c.justify, no_wrap=c.no_wrap, style=c.style)
    for r in range(table.row_count):
        part.add_row(*(c._cells[r] if r < len(c._cells) else "" for c in cols))
    return part


def verdict_lines(head: str, checks: Sequence[str], width: int, style: str = "") -> list[Text]:
    """A verdict's lines at ``width`` columns: ``head`` then the criteria, each kept whole.

    One line when it fits; else the criteria fill the lines in order (a comma after each but
    the last), the later lines indented by two spaces, a criterion that does not fit on a line
    starting the next. Only a criterion longer than a whole line is broken, between words, its
    continuation indented by four spaces.

    Args:
        head: e.g. ``"verdict apf: FAILED:"`` (shown in ``style``).
        checks: the criteria's texts, in order.
        width: the console's width [columns].
        style: rich style of ``head``.
    """
    items = [f"{c}," for c in checks[:-1]] + list(checks[-1:])
    lines: list[Text] = [Text(head, style=style)]
    for item in items:
        line = lines[-1]
        if line.cell_len + 1 + cell_len(item) <= width:
            line.append(" " + item)
        elif 2 + cell_len(item) <= width:
            lines.append(Text("  " + item))
        else:  # longer than a line: broken between words, no wider than the console
            parts = textwrap.wrap(item, width=max(width - 2, 20), subsequent_indent="  ")
            lines += [Text("  " + part) for part in parts]
    return lines
