"""The run report: ``report.html``, one self-contained page per run or comparison.

:func:`write_report` writes ``<out>/report.html`` for a :class:`springskin.pipeline.RunResult`:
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

from pathlib import Path
from typing import Any

import numpy as np

from springskin.analysis.figures import caption, still_frame
from springskin.errors import SpringskinError
from springskin.report.html import ReplayEmbed, render_page, split_viser_html
from springskin.report.replay import ReplayOptions, replay_frames, replay_html
from springskin.sim.recorder import Recording

__all__ = ["write_report", "REPORT_NAME", "REPLAY_BUDGET_BYTES"]

#: File name of the report inside the run's folder.
REPORT_NAME = "report.html"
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


def _duration(recording: Recording, metrics: dict[str, Any]) -> float | None:
    d = metrics.get("duration_s")
    if isinstance(d, int | float):
        return float(d)
    t = getattr(recording, "t", None)
    if t is not None and len(t):
        return float(len(t) * recording.scenario.t_s)
    return None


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


def write_report(result: Any, options: ReplayOptions | None = None) -> Path:
    """Write ``result.out / "report.html"`` and return its path.

    Args:
        result: a :class:`springskin.pipeline.RunResult` (``out``, ``metrics``,
            ``recordings`` with the main one first, ``compare``, ``figures``).
        options: how the replays are built; by default every recorded frame up to
            :data:`~springskin.report.replay.MAX_FRAMES` per replay, fewer when the replays
            together would pass :data:`REPLAY_BUDGET_BYTES`.

    Returns:
        The report's path.
    """
    out = Path(result.out)
    out.mkdir(parents=True, exist_ok=True)
    recordings: dict[str, Recording] = dict(result.recordings)
    if not recordings:
        raise SpringskinError("the run has no recording to report")
    main_name, main = next(iter(recordings.items()))
    per: dict[str, dict[str, Any]] = dict(result.compare or {})
    if not per:
        per = {main_name: dict(result.metrics)}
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
    figures = [Path(f) for f in (result.figures or [])]
    names = list(recordings)
    captions = {f.stem: caption(f.stem, names) for f in figures}
    still = None
    if replays:
        try:
            still = still_frame(main, out / "replay_still.png")
        except (KeyError, IndexError, AttributeError, ValueError):
            still = None  # a recording without the geometry: the button alone
    page = render_page(
        scenario=main.scenario,
        recordings=recordings,
        metrics=per,
        figures=figures,
        replays=replays,
        client=client,
        replay_error=error,
        files=files,
        duration=_duration(main, per.get(main_name, {})),
        captions=captions,
        still=still,
    )
    path = out / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
