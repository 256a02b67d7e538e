"""The run report: ``report.html``, one self-contained page per run or comparison.

:func:`write_report` writes ``<out>/report.html`` (and ``replay_still.png``, the scene at
t = 0 shown until the replay opens) from typed inputs: the runs'
:class:`~springskin.sim.recorder.Recording` by controller, their metrics and figures. It shows
the scenario's name and story, the parameters used, the metrics (side by side for a
comparison), every figure of the run (embedded), and a 3D replay of the motion per controller
(:mod:`springskin.report.replay`). The page opens from disk with no server and makes no network
request. :func:`springskin.report.video.write_video` renders an MP4 (optional ``video`` extra).

The report, the replay and the video read the runs' :class:`~springskin.sim.recorder.Recording`
only (plain arrays and small dataclasses, the world as its compiled MJB model), never the
simulator's live objects, so ``springskin report DIR`` writes the same page again from a run's
folder (:func:`springskin.pipeline.report_run_dir`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from springskin.analysis.figures import caption, still_frame
from springskin.errors import SpringskinError
from springskin.report.html import ReplayEmbed, render_page, split_viser_html
from springskin.report.replay import ReplayOptions, replay_frames, replay_html
from springskin.sim.recorder import Recording

__all__ = ["write_report", "ReportFiles", "REPORT_NAME", "STILL_NAME", "REPLAY_BUDGET_BYTES"]

#: File name of the report inside the run's folder.
REPORT_NAME = "report.html"
#: File name of the report's still picture (the scene at t = 0) next to it.
STILL_NAME = "replay_still.png"
#: The replays of one report together stay under this size; longer runs get fewer frames.
REPLAY_BUDGET_BYTES = 6_000_000
_LINKED_FILES = (
    "metrics.json",
    "compare.json",
    "trajectory.npz",
    "recording.json",
    "scenario.json",
    "replay.mp4",
)


def _duration(recording: Recording, metrics: Mapping[str, Any]) -> float:
    """The simulated duration [s]: the metrics' ``duration_s``, else the recording's ticks."""
    d = metrics.get("duration_s")
    if isinstance(d, int | float):
        return float(d)
    return float(len(recording.t) * recording.scenario.t_s)


def _build_replays(
    recordings: dict[str, Recording], options: ReplayOptions
) -> tuple[list[ReplayEmbed], str | None]:
    """Every recording's replay, sharing one copy of viser's client when possible."""
    replays: list[ReplayEmbed] = []
    client: str | None = None
    for name, rec in recordings.items():
        page = replay_html(rec, options)
        frames = len(replay_frames(len(rec.replay["t"]), options.max_frames))
        parts = split_viser_html(page)
        if parts is not None and (client is None or parts[0] == client):
            client = parts[0]
            replays.append(ReplayEmbed(name, parts[1], None, frames))
        else:
            replays.append(ReplayEmbed(name, None, page, frames))
    return replays, client


def _replay_size(replays: list[ReplayEmbed]) -> int:
    return sum(len(r.data or r.document or "") for r in replays)


@dataclass(frozen=True)
class ReportFiles:
    """The files :func:`write_report` wrote.

    Attributes:
        page: ``report.html``.
        still: ``replay_still.png``, the scene at t = 0 shown until the replay is opened;
            None when there is no replay (then no still is written).
    """

    page: Path
    still: Path | None = None

    @property
    def written(self) -> tuple[Path, ...]:
        """Every file written, the page first."""
        return (self.page,) if self.still is None else (self.page, self.still)


def write_report(
    out: Path,
    recordings: Mapping[str, Recording],
    metrics: Mapping[str, Any],
    *,
    compare: Mapping[str, Mapping[str, Any]] | None = None,
    figures: Sequence[Path] = (),
    options: ReplayOptions | None = None,
) -> ReportFiles:
    """Write ``out / "report.html"`` (and its still picture) for the runs' recordings.

    Args:
        out: the run's folder.
        recordings: controller name -> recording, the main one first.
        metrics: the main run's metrics (``metrics.json``).
        compare: controller name -> metrics when several controllers ran (``compare.json``,
            the same names as ``recordings``); empty or None for a single run.
        figures: the run's PNG figures, embedded in that order.
        options: how the replays are built; by default every recorded frame up to
            :data:`~springskin.report.replay.MAX_FRAMES` per replay, fewer when the replays
            together would pass :data:`REPLAY_BUDGET_BYTES`.

    Returns:
        The files written.

    Raises:
        SpringskinError: no recording, or ``compare`` names other controllers than
            ``recordings``.
    """
    out = Path(out)
    if not recordings:
        raise SpringskinError("the run has no recording to report")
    recordings = dict(recordings)
    main_name, main = next(iter(recordings.items()))
    per: dict[str, Mapping[str, Any]] = dict(compare or {})
    if not per:
        per = {main_name: metrics}
    elif list(per) != list(recordings):
        raise SpringskinError(
            f"the compared metrics name {', '.join(per)} but the recordings "
            f"{', '.join(recordings)}: one recording per compared controller, in the same order"
        )
    out.mkdir(parents=True, exist_ok=True)
    opts = options or ReplayOptions()
    replays: list[ReplayEmbed] = []
    client: str | None = None
    error: str | None = None
    try:
        replays, client = _build_replays(recordings, opts)
        while options is None and _replay_size(replays) > REPLAY_BUDGET_BYTES:
            frames = max(r.frames for r in replays)
            if frames <= 60:
                break
            opts = ReplayOptions(max_frames=int(np.ceil(frames / 2)))
            replays, client = _build_replays(recordings, opts)
    except SpringskinError as err:
        replays, client, error = [], None, str(err)
    files = [f for f in _LINKED_FILES if (out / f).is_file()]
    paths = [Path(f) for f in figures]
    names = list(recordings)
    captions = {f.stem: caption(f.stem, names) for f in paths}
    # the replays were built, so the main recording holds replay frames to draw
    still = still_frame(main, out / STILL_NAME) if replays else None
    page = render_page(
        scenario=main.scenario,
        recordings=recordings,
        metrics=per,
        figures=paths,
        replays=replays,
        client=client,
        replay_error=error,
        files=files,
        duration=_duration(main, per[main_name]),
        captions=captions,
        still=still,
    )
    path = out / REPORT_NAME
    path.write_text(page, encoding="utf-8")
    return ReportFiles(path, still)
