"""Progress of the command line's long phases, on a terminal and off it.

Every phase of a command that can take more than a second (building a world, the simulation's
ticks, the metrics, the figures, the report, a video, the ticks of a run over ROS 2, compiling
the kernels) runs inside :func:`phase`:

* on a terminal, a rich progress line: a bar and a count when the phase knows its total (it
  stays when done), a spinner and the elapsed time when it does not (it goes when done);
* off a terminal (``springskin run case1 | cat``, a CI log), plain lines: one when the phase
  starts, one at each quarter of its total, one when it ends, with the time it took.

Nothing is printed without a console (library use), so :func:`phase` costs nothing there.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

from rich.console import Console
from rich.markup import escape
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    SpinnerColumn,
    TextColumn,
    TimeElapsedColumn,
)

__all__ = ["Phase", "phase"]

#: Off a terminal, a line is printed each time a phase passes one of these fractions.
PLAIN_STEPS: tuple[float, ...] = (0.25, 0.5, 0.75)
#: Off a terminal, a new detail (what a phase without quarters does now) is printed at most
#: this often [s].
PLAIN_DETAIL_EVERY_S = 5.0


class Phase:
    """A running phase; :meth:`update` reports how far it is.

    Args:
        label: what the phase does, e.g. ``"case1 · nsb-arctan"``.
        total: how many units the phase has, or None when it does not know.
        unit: the units' name, e.g. ``"ticks"``.
        console: where it is shown; None shows nothing.
    """

    def __init__(self, label: str, total: int | None, unit: str, console: Console | None) -> None:
        self.label = label
        self.total = total
        self.unit = unit
        self.done = 0
        self.detail = ""
        self.console = console
        self._t0 = self._said = time.perf_counter()
        self._plain = console is not None and not console.is_terminal
        self._next_step = 0
        self._progress: Progress | None = None
        self._task: int | None = None

    # -- what callers use ------------------------------------------------------------------

    def update(
        self, done: int | None = None, total: int | None = None, detail: str | None = None
    ) -> None:
        """Report progress: ``done`` units of ``total`` (either may be left as it was).

        ``detail`` is shown after the label (e.g. the kernel that compiles); ``""`` clears it.
        Off a terminal it is said with the next count, or on its own line when nothing was
        said for :data:`PLAIN_DETAIL_EVERY_S`.
        """
        if total is not None:
            self.total = int(total)
        if done is not None:
            self.done = int(done)
        if detail is not None:
            self.detail = detail
            if self._plain and time.perf_counter() - self._said >= PLAIN_DETAIL_EVERY_S:
                now = f"{self.label}: {self.seconds:.0f} s ({self.detail})"
                self._say(self._count() if self.total else now)
        if self._progress is not None and self._task is not None:
            self._progress.update(
                self._task,
                completed=self.done,
                total=self.total,
                description=escape(self.shown),
            )
        elif self._plain and self.total:
            passed = self._next_step
            while (
                self._next_step < len(PLAIN_STEPS)
                and self.done >= PLAIN_STEPS[self._next_step] * self.total
            ):
                self._next_step += 1
            if self._next_step > passed and self.done < self.total:  # the end says it too
                self._say(self._count())

    def __call__(self, done: int, total: int | None = None) -> None:
        """``phase(done, total)``: the same as :meth:`update`, as a ``progress`` callback."""
        self.update(done, total)

    @property
    def shown(self) -> str:
        """The label and, when there is one, the detail: ``"label: detail"``."""
        return f"{self.label}: {self.detail}" if self.detail else self.label

    @property
    def seconds(self) -> float:
        """Wall time since the phase started [s]."""
        return time.perf_counter() - self._t0

    # -- the two ways of showing it ---------------------------------------------------------

    def _count(self) -> str:
        pct = 100.0 * self.done / (self.total or 1)
        unit = f" {self.unit}" if self.unit else ""
        now = f" ({self.detail})" if self.detail else ""
        return (
            f"{self.label}: {self.done}/{self.total}{unit} ({pct:.0f} %), {self.seconds:.0f} s{now}"
        )

    def _say(self, text: str) -> None:
        self._said = time.perf_counter()
        if self.console is not None:
            self.console.print(text, markup=False, highlight=False, soft_wrap=True)

    def _start(self) -> None:
        if self.console is None:
            return
        if self._plain:
            self._say(f"{self.label} ...")
            return
        unit = f" {self.unit}" if self.unit else ""
        columns = (
            [SpinnerColumn(), TextColumn("[bold]{task.description}")]
            if self.total is None
            else [
                TextColumn("[bold]{task.description}"),
                BarColumn(bar_width=24),
                MofNCompleteColumn(),
                TextColumn(unit.strip()),
            ]
        )
        # a bar stays (its count and time are worth keeping), a spinner goes when done
        self._progress = Progress(
            *columns, TimeElapsedColumn(), console=self.console, transient=self.total is None
        )
        self._task = self._progress.add_task(escape(self.label), total=self.total)
        self._progress.start()

    def _stop(self, ok: bool) -> None:
        if self._progress is not None:
            if ok and self._task is not None and self.total is not None:
                self._progress.update(self._task, completed=self.done)
            self._progress.stop()
            self._progress = None
        elif self._plain and ok:
            count = f"{self.done}/{self.total} {self.unit}".rstrip() + ", " if self.total else ""
            self._say(f"{self.label}: done, {count}{self.seconds:.1f} s")


@contextmanager
def phase(
    console: Console | None, label: str, *, total: int | None = None, unit: str = ""
) -> Iterator[Phase]:
    """Show a phase's progress while the block runs.

    Args:
        console: where to show it (a terminal: a rich progress line; anything else: a plain
            line at the start, at each quarter and at the end); None shows nothing.
        label: what the phase does.
        total: how many units it has, when known (a bar and a count); else a spinner.
        unit: the units' name (``"ticks"``, ``"frames"``).

    Yields:
        The :class:`Phase`; call it as ``p(done, total)`` or ``p.update(...)``.

    Example::

        with phase(console, "figures") as p:
            make_figures(...)
    """
    p = Phase(label, total, unit, console)
    p._start()
    ok = False
    try:
        yield p
        ok = True
    finally:
        p._stop(ok)
