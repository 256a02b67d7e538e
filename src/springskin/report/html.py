"""The report page: one self-contained HTML file per run (or comparison).

Everything the page shows is inside the file: the figures as base64 ``data:`` URIs, the
replays as viser recordings with one copy of viser's client, the styles inline. Opened from
disk it makes no network request.

Sections: the scenario (name, story), the verdict (:mod:`springskin.analysis.verdict`, one
line per controller), the parameters used, the metrics (one column per controller, each
named in words with its unit by :mod:`springskin.analysis.labels`) with a glossary of their
meanings and keys, the 3D replay (one per controller, chosen with
buttons), the figures.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from springskin.analysis.labels import metric_label
from springskin.sim.recorder import Recording
from springskin.sim.scenario import MotionSpec, PathSpec, Scenario

__all__ = [
    "ReplayEmbed",
    "split_viser_html",
    "format_value",
    "render_page",
    "DATA_MARKER",
]

#: Placeholder for a replay's data inside the shared viser client.
DATA_MARKER = "__SPRINGSKIN_REPLAY_DATA__"
_EMBED_START = 'window.__VISER_EMBED_DATA__="'


@dataclass(frozen=True)
class ReplayEmbed:
    """One replay ready to go into the page.

    Attributes:
        label: the button's text (the controller's name).
        data: the base64 scene data, to be put in place of :data:`DATA_MARKER` in the shared
            client; or None when ``document`` holds a whole page of its own.
        document: a whole self-contained viser page (only when the client could not be
            shared).
        frames: number of replay frames kept.
    """

    label: str
    data: str | None
    document: str | None
    frames: int


def split_viser_html(page: str) -> tuple[str, str] | None:
    """Split a viser page into its client (data replaced by a marker) and its scene data.

    Returns:
        ``(client, data)``, or None when the page does not have the expected layout.
    """
    start = page.find(_EMBED_START)
    if start < 0:
        return None
    start += len(_EMBED_START)
    end = page.find('"', start)
    if end < 0:
        return None
    return page[:start] + DATA_MARKER + page[end:], page[start:end]


def format_value(value: Any) -> str:
    """A metric or parameter as short text: 4 significant digits, ``—`` for none."""
    if value is None:
        return "—"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        v = float(value)
        if math.isnan(v):
            return "—"
        if math.isinf(v):
            return "∞" if v > 0 else "−∞"
        if v != 0 and (abs(v) >= 1e5 or abs(v) < 1e-3):
            return f"{v:.3e}"
        return f"{v:.4g}"
    if isinstance(value, Mapping):
        return ", ".join(f"{k} = {format_value(v)}" for k, v in value.items()) or "—"
    if isinstance(value, list | tuple | np.ndarray):
        items = list(value)
        if len(items) > 8:
            return f"[{', '.join(format_value(v) for v in items[:8])}, … ({len(items)} values)]"
        return "[" + ", ".join(format_value(v) for v in items) + "]"
    return str(value)


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _table(head: Sequence[str], rows: Iterable[Sequence[str]], cls: str = "") -> str:
    """An HTML table; cells are already escaped."""
    h = "".join(f"<th>{c}</th>" for c in head)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    c = f' class="{cls}"' if cls else ""
    return f"<table{c}><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


def _path_text(path: PathSpec) -> str:
    parts = [f"{len(path.points)} point(s) {format_value(path.points)}"]
    if path.speed is not None:
        parts.append(f"speed {format_value(path.speed)} m/s")
    if path.durations:
        parts.append(f"durations {format_value(path.durations)} s")
    if path.start_time:
        parts.append(f"from t = {format_value(path.start_time)} s")
    return ", ".join(parts)


def size_text(kind: str, size: Sequence[float] | None) -> str:
    """An obstacle's size in words, by MuJoCo's convention: ``radius 0.15 m``, ..."""
    if not size:
        return "—"
    v = [format_value(float(x)) for x in size]
    if kind == "sphere" and len(v) == 1:
        return f"radius {v[0]} m"
    if kind == "box" and len(v) == 3:
        return f"half-extents {v[0]} × {v[1]} × {v[2]} m"
    if kind in ("cylinder", "capsule") and len(v) == 2:
        return f"radius {v[0]} m, half-length {v[1]} m"
    if kind == "plane" and len(v) >= 2:
        return f"half-extents {v[0]} × {v[1]} m (drawn; a half-space for sensing)"
    return format_value(list(size)) + " m"


def _motion_text(motion: MotionSpec | None) -> str:
    if motion is None:
        return "—"
    loops = ", loops" if motion.loop else ""
    return f"{len(motion.waypoints)} waypoint(s) at {format_value(motion.speed)} m/s{loops}"


def _parameters(
    scenario: Scenario, recordings: Mapping[str, Recording], duration: float | None
) -> str:
    """The parameters section: the scene, each robot, the obstacles."""
    main = next(iter(recordings.values()))
    sm = scenario.sensor_model
    physics_dt = scenario.t_s if scenario.physics_dt is None else scenario.physics_dt
    general = [
        ("control period t_s", f"{format_value(scenario.t_s)} s"),
        ("duration", f"{format_value(duration)} s"),
        ("mode", format_value(main.mode)),
        ("physics_dt", f"{format_value(physics_dt)} s"),
        ("seed", format_value(scenario.seed)),
        (
            "sensor model",
            f"field of view {format_value(sm.fov_deg)}°, "
            f"noise σ {format_value(sm.noise_std)} m, "
            f"dropout {format_value(sm.dropout)}, "
            f"self-sensing {format_value(sm.self_sensing)}",
        ),
    ]
    out = [_table(["scene", ""], [(_e(k), _e(v)) for k, v in general], "kv")]

    rows = []
    for i, r in enumerate(scenario.robot):
        used = list(dict.fromkeys(rec.controller_names[i] for rec in recordings.values()))
        skin_text = r.skin + (f" ({format_value(r.skin_params)})" if r.skin_params else "")
        if r.skin_per_link:
            skin_text += "; per link: " + "; ".join(
                f"{k}: {format_value(v)}" for k, v in r.skin_per_link.items()
            )
        rows.append(
            (
                _e(r.name),
                _e(r.model),
                _e(skin_text),
                _e(", ".join(used)),
                _e(r.task),
                _e(format_value(r.params)),
                _e(_path_text(r.path)),
            )
        )
    out.append(
        _table(
            ["robot", "model", "skin", "controller", "task", "controller params", "path"],
            rows,
        )
    )

    typed = _controller_params(recordings)
    if typed:
        out.append(typed)

    obs_rows = [
        (
            _e(o.name),
            _e(o.type),
            _e(size_text(o.type, o.size)),
            _e(format_value(o.pos)),
            _e(_motion_text(o.motion)),
        )
        for o in scenario.obstacle
    ]
    for t in scenario.table:
        obs_rows.append(
            (
                _e(t.name),
                "table",
                _e(
                    f"top {' × '.join(format_value(x) for x in t.top)} m "
                    f"(full sizes), height {format_value(t.height)} m"
                ),
                _e(format_value(t.pos)),
                "—",
            )
        )
    if obs_rows:
        out.append(_table(["obstacle", "type", "size", "centre [m]", "motion"], obs_rows))
    return "\n".join(out)


def _span_text(value: Any, unit: str) -> str:
    """A spring parameter: one value, or ``lo … hi`` over the sensors, with its unit."""
    if value is None:
        return "—"
    if isinstance(value, list | tuple) and len(value) == 2:
        return f"{format_value(value[0])} … {format_value(value[1])} {unit}"
    return f"{format_value(value)} {unit}"


def _combination_text(comb: Mapping[str, Any] | None) -> str:
    """The task combination λ as recorded: its kind with K or ε; ``—`` for a law without one."""
    kind = str((comb or {}).get("kind", "none"))
    if kind == "none":
        return "— (no task combination)"
    if "K" in comb:
        return f"{kind}, K = {format_value(comb['K'])} 1/m"
    if "eps" in comb:
        return f"{kind}, ε = {format_value(comb['eps'])} m"
    return kind


def _gains_text(gains: Mapping[str, Any] | None) -> str:
    """γ_o and γ_g as recorded (a law without γ_o records None for it)."""
    parts = [
        f"{symbol} = {format_value(gains[key])} 1/s"
        for key, symbol in (("gamma_o", "γ_o"), ("gamma_g", "γ_g"))
        if gains and gains.get(key) is not None
    ]
    return ", ".join(parts) or "—"


def _options_text(controller: str, options: Mapping[str, Any]) -> str:
    """A controller's own parameters, each by its symbol with its unit, as recorded.

    In the order of :data:`~springskin.analysis.labels.PARAMETER_LABELS` (the most telling
    first: APF's η and ρ₀), then any others; a parameter the controller leaves unset says what
    it stands for (:data:`~springskin.analysis.labels.UNSET_PARAMETERS`).
    """
    from springskin.analysis.labels import PARAMETER_LABELS, UNSET_PARAMETERS, parameter_label

    values: dict[str, str] = {}
    for key, value in options.items():
        _, unit = parameter_label(key)
        values[key] = format_value(value) + (f" {unit}" if unit else "")
    for key, meaning in UNSET_PARAMETERS.get(controller, ()):
        values.setdefault(key, meaning)
    order = {key: i for i, key in enumerate(PARAMETER_LABELS)}
    keys = sorted(values, key=lambda k: order.get(k, len(order)))
    return ", ".join(f"{parameter_label(k)[0]} = {values[k]}" for k in keys) or "—"


def _controller_params(recordings: Mapping[str, Recording]) -> str:
    """Each controller's typed parameters, per robot: springs, combination, gains, its own.

    Read from every recording's robots (:attr:`RobotRecording.params
    <springskin.sim.recorder.RobotRecording.params>`, as
    :func:`springskin.sim.params_record.controller_params` writes them: what the control law ran
    with); the control law's ``repr`` (every value it runs with) sits in the row's ``title``.
    """
    rows = []
    for rec in recordings.values():
        for r in rec.robots:
            p = r.params
            springs = p["springs"]
            spring_text = (
                f"r_k {_span_text(springs['r_k'], 'm')}, f {_span_text(springs['f'], 'm')}"
            )
            rows.append(
                (
                    _e(r.name),
                    f"<span title='{_e(p['controller'])}'>{_e(r.controller)}</span>",
                    _e(spring_text),
                    _e(_combination_text(p.get("combination"))),
                    _e(_gains_text(p.get("gains"))),
                    _e(_options_text(r.controller, p.get("options") or {})),
                )
            )
    if not rows:
        return ""
    head = ["robot", "controller", "springs", "combination λ", "gains", "its own parameters"]
    return "<h3>Controller parameters</h3>\n" + _table(head, rows)


#: What each metric of metrics.json means, with its unit (the report's glossary).
METRIC_GLOSSARY: dict[str, str] = {
    "scenario": "the scenario's name",
    "controller": "the controller(s) that ran",
    "duration_s": "simulated time [s]",
    "steps": "control ticks simulated",
    "goal_tolerance_m": "final path error under which the goal counts as reached [m]",
    "collisions": "contact events between a robot and an obstacle or another robot (a pair of "
    "geoms that starts touching) [count]",
    "self_collisions": "contact events between one robot's own links [count]",
    "min_clearance_m": "smallest exact distance between the robot's geometry and any obstacle "
    "over the run; negative: penetration depth [m]",
    "min_sensor_distance_m": "smallest reading of any proximity sensor [m]",
    "path_rms_error_m": "RMS of the distance between the controlled point and the planned "
    "path point (x, y only for a planar task) [m]",
    "path_max_error_m": "largest distance between the controlled point and the planned path "
    "point [m]",
    "final_error_m": "that distance at the end of the run [m]",
    "return_time_s": "time from the end of the avoidance until the path error stays under "
    "1 cm; — if it never does [s]",
    "chattering": "total variation of the commanded joint velocities per second, summed over "
    "the joints [m/s² and rad/s²]",
    "max_joint_speed": "largest commanded joint speed [m/s or rad/s]",
    "joint_limit_violations": "ticks at which some joint was beyond its position limit [count]",
    "control_step_us_median": "median wall time of one controller step [µs]",
    "control_step_us_p99": "99th percentile of that time [µs]",
    "realtime_factor": "simulated time over wall-clock time of the loop [×]",
}


def _verdicts(per: Mapping[str, Mapping[str, Any]]) -> str:
    """The verdict section: one line per controller, in words and numbers."""
    from springskin.analysis.verdict import verdict

    lines = []
    for name, m in per.items():
        v = verdict(dict(m))
        cls = "ok" if v.ok else "failed"
        who = f"<b>{_e(name)}</b>: " if len(per) > 1 else ""
        lines.append(f"<p class='verdict {cls}'>{who}{_e(v.line())}</p>")
    return "\n".join(lines)


def _glossary(per: Mapping[str, Mapping[str, Any]]) -> str:
    keys = [k for k in METRIC_GLOSSARY if any(k in m for m in per.values())]
    items = "".join(
        f"<dt>{_e(metric_label(k))} <code>{_e(k)}</code></dt><dd>{_e(METRIC_GLOSSARY[k])}</dd>"
        for k in keys
    )
    return (
        "<details class='glossary' open><summary>What the metrics mean</summary>"
        f"<dl>{items}</dl></details>"
    )


def _metric_rows(per: Mapping[str, Mapping[str, Any]]) -> list[tuple[str, ...]]:
    keys: list[str] = []
    for m in per.values():
        for k, v in m.items():
            if k not in keys and not isinstance(v, list | dict):
                keys.append(k)
    return [
        (
            f"<span title='{_e(METRIC_GLOSSARY.get(k, k))}'>{_e(metric_label(k))}</span>",
            *(_e(format_value(m.get(k))) for m in per.values()),
        )
        for k in keys
    ]


def _metrics(per: Mapping[str, Mapping[str, Any]]) -> str:
    """The metrics section: one column per controller; per-robot tables when there are some."""
    names = [_e(n) for n in per]
    out = [_table(["metric", *names], _metric_rows(per), "metrics")]
    robots: dict[str, dict[str, Mapping[str, Any]]] = {}
    for ctrl, m in per.items():
        for i, r in enumerate(m.get("robots") or []):
            robots.setdefault(str(r.get("robot", r.get("name", f"robot {i}"))), {})[ctrl] = r
    for robot, by_ctrl in robots.items():
        out.append(f"<h3>robot {_e(robot)}</h3>")
        out.append(_table(["metric", *[_e(n) for n in by_ctrl]], _metric_rows(by_ctrl), "metrics"))
    out.append(_health(per))
    out.append(_glossary(per))
    return "\n".join(out)


_HEALTH_COLUMNS = (
    ("failed_ticks", "failed [ticks]"),
    ("stuck_ticks", "stuck [ticks]"),
    ("empty_ticks", "stuck at nothing [ticks]"),
    ("blind_ticks", "side guarded [ticks]"),
    ("stale_ticks", "too old [ticks]"),
    ("ghost_frames", "ghosts held [frames]"),
)


def _health(per: Mapping[str, Mapping[str, Any]]) -> str:
    """The skin's health: the sensors that were not ok, per controller (empty when all were)."""
    out = []
    for name, m in per.items():
        rows = m.get("sensor_health") or []
        if not rows:
            continue
        who = f" ({_e(name)})" if len(per) > 1 else ""
        out.append(f"<h3>skin health{who}</h3>")
        out.append(
            _table(
                ["sensor", "state", *(label for _, label in _HEALTH_COLUMNS)],
                [
                    (
                        _e(h["name"] if "robot" not in h else f"{h['robot']}/{h['name']}"),
                        _e(h["state"]),
                        *(_e(h.get(k, 0)) for k, _ in _HEALTH_COLUMNS),
                    )
                    for h in rows
                ],
                "metrics",
            )
        )
    return "\n".join(out)


#: A figure at least this wide [px] (the snapshots' panels) takes a whole row of the page.
WIDE_FIGURE_PX = 1200


def png_width(data: bytes) -> int:
    """A PNG's width [px], from its header; 0 for data that is no PNG."""
    if data[:8] != b"\x89PNG\r\n\x1a\n" or len(data) < 24:
        return 0
    return int.from_bytes(data[16:20], "big")


def _figures(figures: Sequence[Path], captions: Mapping[str, str] | None = None) -> str:
    if not figures:
        return "<p class='note'>No figure was made for this run.</p>"
    items = []
    for f in figures:
        p = Path(f)
        caption = (captions or {}).get(p.stem) or p.stem.replace("_", " ")
        if not p.is_file():
            items.append(f"<figure><p class='note'>missing: {_e(p.name)}</p></figure>")
            continue
        raw = p.read_bytes()
        data = base64.b64encode(raw).decode("ascii")
        wide = " class='wide'" if png_width(raw) >= WIDE_FIGURE_PX else ""
        items.append(
            f"<figure{wide}><img src='data:image/png;base64,{data}' alt='{_e(caption)}' "
            f"title='{_e(p.name)}'><figcaption>{_e(caption)}</figcaption></figure>"
        )
    return "<div class='figures'>" + "\n".join(items) + "</div>"


def _script_json(text: str) -> str:
    """A string as JSON that is safe inside a <script> element (no ``<`` left)."""
    return json.dumps(text).replace("<", "\\u003c")


#: Put into viser's client: viser's own notices (e.g. "software WebGL rendering") hidden so
#: that they never cover the view, and the player paused as soon as it shows, on t = 0.
CLIENT_PATCH = """<style>.mantine-Notifications-root { display: none !important; }</style>
<script>(function () {
  var tries = 0;
  var timer = setInterval(function () {
    var icon = document.querySelector('button.mantine-ActionIcon-root:not([aria-label]) svg');
    if (!icon && ++tries < 600) return;
    clearInterval(timer);
    if (icon && (icon.getAttribute('class') || '').indexOf('player-pause') >= 0) {
      icon.closest('button').click();
    }
    document.documentElement.dataset.springskinPaused = icon ? 'yes' : 'no';
  }, 50);
})();</script>"""


def patch_client(page: str) -> str:
    """Viser's client page with :data:`CLIENT_PATCH` at the end of its head."""
    at = page.find("</head>")
    return page + CLIENT_PATCH if at < 0 else page[:at] + CLIENT_PATCH + page[at:]


def _replays(
    replays: Sequence[ReplayEmbed],
    client: str | None,
    error: str | None,
    still: Path | None = None,
) -> str:
    if not replays:
        msg = error or "no replay was recorded"
        return f"<p class='note'>3D replay unavailable: {_e(msg)}</p>"
    buttons = "".join(
        f"<button type='button' class='replay-pick' data-index='{i}' "
        f"aria-pressed='{'true' if i == 0 else 'false'}'>{_e(r.label)}</button>"
        for i, r in enumerate(replays)
    )
    picker = f"<div class='picker' role='group' aria-label='replay'>{buttons}</div>"
    if len(replays) == 1:
        picker = ""
    blobs = []
    if client is not None:
        blobs.append(
            "<script type='application/json' id='replay-client'>"
            + _script_json(patch_client(client))
            + "</script>"
        )
    for i, r in enumerate(replays):
        payload = r.data if r.data is not None else patch_client(r.document or "")
        kind = "data" if r.data is not None else "document"
        blobs.append(
            f"<script type='application/json' id='replay-{i}' data-kind='{kind}'>"
            + _script_json(payload)
            + "</script>"
        )
    legend = (
        "<div class='legend'>"
        "<span><i class='swatch springs'></i>spring sphere (radius r<sub>k</sub>): "
        "green idle → yellow → red fully compressed</span>"
        "<span><i class='swatch planned'></i>planned path and point</span>"
        "<span><i class='swatch executed'></i>executed path and controlled point</span>"
        "<span>drag to orbit, scroll to zoom; play/pause, time slider and speed at the "
        "bottom</span></div>"
    )
    picture = ""
    if still is not None and Path(still).is_file():
        data = base64.b64encode(Path(still).read_bytes()).decode("ascii")
        picture = f"<img src='data:image/png;base64,{data}' alt='the scene at t = 0 s'>"
    opener = (
        "<div id='replay-still'>"
        + picture
        + "<button type='button' id='replay-open'>▶ open the 3D replay "
        "(starts paused at t = 0; needs WebGL)</button></div>"
    )
    frame = (
        "<iframe id='replay-frame' title='3D replay' hidden "
        "allow='fullscreen' referrerpolicy='no-referrer'></iframe>"
        "<noscript><p class='note'>The 3D replay needs JavaScript.</p></noscript>"
    )
    return picker + opener + frame + legend + "\n".join(blobs)


_SCRIPT = """
(function () {
  var frame = document.getElementById('replay-frame');
  if (!frame) return;
  var clientEl = document.getElementById('replay-client');
  var client = clientEl ? JSON.parse(clientEl.textContent) : null;
  var buttons = document.querySelectorAll('.replay-pick');
  var still = document.getElementById('replay-still');
  var opened = false;
  var current = 0;
  // The page opens with a still picture: no 3D canvas runs until the replay is opened, so
  // the page is light and a full-page screenshot of it completes.
  function load(i) {
    var el = document.getElementById('replay-' + i);
    if (!el) return;
    var payload = JSON.parse(el.textContent);
    frame.srcdoc = el.dataset.kind === 'data' ? client.split('@MARKER').join(payload) : payload;
  }
  function show(i) {
    current = i;
    if (opened) load(i);
    buttons.forEach(function (b) {
      b.setAttribute('aria-pressed', String(b.dataset.index === String(i)));
    });
    document.body.dataset.replay = String(i);
  }
  function open() {
    opened = true;
    if (still) still.hidden = true;
    frame.hidden = false;
    load(current);
    document.body.dataset.replayOpen = 'yes';
  }
  buttons.forEach(function (b) {
    b.addEventListener('click', function () { show(Number(b.dataset.index)); });
  });
  var opener = document.getElementById('replay-open');
  if (opener) opener.addEventListener('click', open);
  show(0);
})();
""".replace("@MARKER", DATA_MARKER)

_STYLE = """
:root { color-scheme: light; --fg: #1d232b; --muted: #5b6673; --line: #d8dde3;
  --accent: #2b6cb0; --bg: #f6f7f9; }
* { box-sizing: border-box; }
body { margin: 0; font: 15px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, Helvetica,
  Arial, sans-serif; color: var(--fg); background: var(--bg); }
header, main, footer { max-width: 1200px; margin: 0 auto; padding: 0 20px; }
header { padding-top: 24px; }
h1 { margin: 0 0 4px; font-size: 26px; }
h1 small { color: var(--muted); font-weight: normal; font-size: 16px; }
h2 { margin: 28px 0 10px; font-size: 19px; border-bottom: 1px solid var(--line);
  padding-bottom: 4px; }
h3 { font-size: 15px; margin: 16px 0 6px; }
.story { font-size: 16px; margin: 6px 0 4px; max-width: 60em; }
.meta, .note, footer { color: var(--muted); font-size: 13px; }
nav a { margin-right: 14px; color: var(--accent); text-decoration: none; font-size: 14px; }
table { border-collapse: collapse; margin: 8px 0 14px; background: #fff; font-size: 13.5px; }
th, td { border: 1px solid var(--line); padding: 4px 9px; text-align: left;
  vertical-align: top; }
th { background: #eef1f4; font-weight: 600; }
table.metrics td:not(:first-child) { text-align: right; font-variant-numeric: tabular-nums; }
table.kv td:first-child { color: var(--muted); }
code { font-family: ui-monospace, SFMono-Regular, Menlo, Consolas, monospace;
  font-size: 12.5px; }
#replay-frame { width: 100%; height: 600px; border: 1px solid var(--line);
  background: #fff; display: block; }
#replay-frame[hidden] { display: none; }
#replay-still { position: relative; border: 1px solid var(--line); background: #fff; }
#replay-still img { width: 100%; height: auto; display: block; }
#replay-open { position: absolute; left: 50%; bottom: 14px; transform: translateX(-50%);
  font: inherit; font-size: 16px; padding: 10px 18px; border: 0; border-radius: 6px;
  background: var(--accent); color: #fff; cursor: pointer; opacity: 0.92; }
.picker { margin: 6px 0 8px; display: flex; flex-wrap: wrap; gap: 6px; }
.picker button { font: inherit; padding: 4px 12px; border: 1px solid var(--accent);
  background: #fff; color: var(--accent); border-radius: 4px; cursor: pointer; }
.picker button[aria-pressed="true"] { background: var(--accent); color: #fff; }
.legend { display: flex; flex-wrap: wrap; gap: 6px 20px; margin: 8px 0; font-size: 13px;
  color: var(--muted); }
.swatch { display: inline-block; width: 26px; height: 10px; margin-right: 6px;
  vertical-align: middle; border-radius: 2px; }
.swatch.springs { background: linear-gradient(90deg, @IDLE, @HALF, @FULL); opacity: 0.8; }
.swatch.planned { background: @PLANNED; height: 4px; }
.swatch.executed { background: @EXECUTED; height: 4px; }
.figures { display: grid; grid-template-columns: repeat(auto-fill, minmax(460px, 1fr));
  gap: 14px; }
figure { margin: 0; background: #fff; border: 1px solid var(--line); padding: 8px; }
figure.wide { grid-column: 1 / -1; }
figure img { width: 100%; height: auto; display: block; }
figcaption { color: var(--muted); font-size: 13px; margin-top: 4px; }
footer { padding: 24px 20px 40px; }
.verdict { font-size: 16px; margin: 6px 0; padding: 6px 10px; border-radius: 4px; }
.verdict.ok { background: #e6f4ea; border-left: 5px solid #2f855a; }
.verdict.failed { background: #fdecea; border-left: 5px solid #c53030; }
.glossary dl { display: grid; grid-template-columns: max-content 1fr; gap: 2px 14px;
  font-size: 13px; margin: 6px 0; }
.glossary dd { margin: 0; color: var(--muted); }
.files a { margin-right: 12px; }
"""


def _style() -> str:
    from springskin.report.replay import (
        COMPRESSED_RGB,
        EXECUTED_RGB,
        HALF_RGB,
        IDLE_RGB,
        PLANNED_RGB,
    )

    def css(c: tuple[int, int, int]) -> str:
        return f"rgb({c[0]}, {c[1]}, {c[2]})"

    colours = {
        "@IDLE": IDLE_RGB,
        "@HALF": HALF_RGB,
        "@FULL": COMPRESSED_RGB,
        "@PLANNED": PLANNED_RGB,
        "@EXECUTED": EXECUTED_RGB,
    }
    style = _STYLE
    for key, c in colours.items():
        style = style.replace(key, css(c))
    return style


def render_page(
    *,
    scenario: Scenario,
    recordings: Mapping[str, Recording],
    metrics: Mapping[str, Mapping[str, Any]],
    figures: Sequence[Path],
    replays: Sequence[ReplayEmbed],
    client: str | None,
    replay_error: str | None = None,
    files: Sequence[str] = (),
    duration: float | None = None,
    captions: Mapping[str, str] | None = None,
    still: Path | None = None,
) -> str:
    """The whole report page as a string.

    Args:
        scenario: the scenario (the main recording's).
        recordings: controller name -> recording, the main one first.
        metrics: controller name -> metrics (one entry for a single run).
        figures: PNG files to embed.
        replays: the replays, in the order of the buttons.
        client: the shared viser client with :data:`DATA_MARKER` in place of the data, or
            None when every replay carries a whole page.
        replay_error: why there is no replay, if there is none.
        files: names of the run's files next to the report, linked at the bottom.
        duration: the simulated duration [s].
        captions: figure file stem -> what the figure shows.
        still: a PNG of the scene at t = 0, shown in place of the replay until it is opened.
    """
    from springskin import __version__

    name, story = scenario.name, scenario.story
    compare = len(metrics) > 1
    kind = "comparison of " + ", ".join(metrics) if compare else ", ".join(metrics)
    now = _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    frames = replays[0].frames if replays else 0
    files_html = ""
    if files:
        links = " ".join(f"<a href='{_e(f)}'>{_e(f)}</a>" for f in files)
        files_html = f"<p class='files'>Files of this run: {links}</p>"
    return f"""<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="springskin {_e(__version__)}">
<title>springskin · {_e(name)}</title>
<style>{_style()}</style>
</head>
<body>
<header>
<h1>{_e(name)} <small>{_e(kind)}</small></h1>
<p class="story">{_e(story)}</p>
<p class="meta">springskin {_e(__version__)} · written {_e(now)}</p>
<nav><a href="#verdict">verdict</a><a href="#parameters">parameters</a>
<a href="#metrics">metrics</a><a href="#replay">3D replay</a><a href="#figures">figures</a></nav>
</header>
<main>
<section id="verdict"><h2>Verdict</h2>
{_verdicts(metrics)}
</section>
<section id="parameters"><h2>Parameters</h2>
{_parameters(scenario, recordings, duration)}
</section>
<section id="metrics"><h2>Metrics</h2>
{_metrics(metrics)}
</section>
<section id="replay"><h2>3D replay</h2>
<p class="note">{frames} frames{" per controller" if compare else ""}; the robots' links,
the obstacles, each sensor's spring and the paths.</p>
{_replays(replays, client, replay_error, still)}
</section>
<section id="figures"><h2>Figures</h2>
{_figures(figures, captions)}
</section>
</main>
<footer>{files_html}</footer>
<script>{_SCRIPT}</script>
</body>
</html>
"""
