"""report.html as a file: what it holds, that it is self-contained, that it stays small."""

from __future__ import annotations

import base64
import dataclasses
import html
import json
import re
from pathlib import Path

import numpy as np
import pytest
from report_runs import scripted_run

from springskin.analysis.labels import METRIC_LABELS, metric_label
from springskin.errors import SpringskinError
from springskin.report import REPORT_NAME, write_report
from springskin.report.html import DATA_MARKER, format_value, split_viser_html
from springskin.report.replay import ReplayOptions


def page_of(path: Path) -> str:
    return path.read_text(encoding="utf-8")


def skeleton(page: str) -> str:
    """The page without its embedded JSON blobs (viser's client, the replay data)."""
    return re.sub(r"<script type='application/json'[^>]*>.*?</script>", "", page, flags=re.S)


def blobs(page: str) -> dict[str, str]:
    found = re.findall(
        r"<script type='application/json' id='([^']+)'[^>]*>(.*?)</script>", page, re.S
    )
    return {k: json.loads(v) for k, v in found}


@pytest.fixture(scope="module")
def single(tmp_path_factory):
    result = scripted_run(tmp_path_factory.mktemp("single"))
    (result.out / "metrics.json").write_text(json.dumps(result.metrics))
    files = result.report()
    assert files.written == (files.page, result.out / "replay_still.png")
    assert files.still.is_file()
    return result, files.page


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    result = scripted_run(tmp_path_factory.mktemp("compare"), ("nsb-arctan", "nsb-linear", "apf"))
    return result, result.report().page


def test_report_is_written_in_the_run_folder(single):
    result, path = single
    assert path == result.out / REPORT_NAME
    assert path.is_file()


def test_report_shows_scenario_parameters_and_metrics(single):
    result, path = single
    page = html.unescape(skeleton(page_of(path)))
    scn = result.recordings["nsb-arctan"].scenario
    assert scn.name in page and scn.story in page
    for text in ("0.01 s", "kinematic", "bot0", "two (rest_length = 0.6)", "nsb-arctan", "planar"):
        assert text in page, text
    assert "gamma_o = 1" in page and "gamma_g = 2" in page
    assert "ball" in page and "crate" in page and "waypoint" in page
    for key in result.metrics:
        assert key in page, key
    assert "0.12" in page  # min_clearance_m
    assert "metrics.json" in page  # the run's files are linked
    # the typed parameters each robot's recording holds
    table = page.split("Controller parameters")[1].split("</table>")[0]
    assert "r_k 0.4 … 0.6 m, f 0.2 … 0.3 m" in table and "arctan, K = 50 1/m" in table
    assert "title='NSBController(name='nsb-arctan'" in table  # the control law's repr


def test_every_figure_is_embedded_as_a_png_data_uri(single):
    result, path = single
    imgs = re.findall(r"<img src='([^']+)'", page_of(path).split('id="figures"')[1])
    assert len(imgs) == len(result.figures)
    for src, fig in zip(imgs, result.figures, strict=True):
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1]) == Path(fig).read_bytes()


def test_page_refers_to_nothing_outside(single, compared):
    for _, path in (single, compared):
        page = skeleton(page_of(path))
        refs = re.findall(r"""(?:src|href)\s*=\s*['"]([^'"]+)['"]""", page)
        refs += re.findall(r"url\(([^)]+)\)", page)
        for ref in refs:
            assert not re.match(r"^(https?:|wss?:|//)", ref.strip()), ref
        assert "<link" not in page
        assert "@import" not in page


def test_one_replay_shares_the_client(single):
    _, path = single
    page = page_of(path)
    found = blobs(page)
    assert set(found) == {"replay-client", "replay-0"}
    assert DATA_MARKER in found["replay-client"]
    raw = re.findall(r"<script type='application/json'[^>]*>(.*?)</script>", page, re.S)
    assert raw and all("<" not in r for r in raw), "a blob could end its script element early"
    assert "class='replay-pick'" not in page  # no buttons for a single replay


def test_comparison_has_one_replay_per_controller_and_all_metrics(compared):
    result, path = compared
    page = page_of(path)
    found = blobs(page)
    assert {f"replay-{i}" for i in range(3)} <= set(found)
    buttons = re.findall(r"<button type='button' class='replay-pick'[^>]*>([^<]+)</button>", page)
    assert buttons == ["nsb-arctan", "nsb-linear", "apf"]
    head = re.search(r"<table class=\"metrics\"><thead><tr>(.*?)</tr>", page).group(1)
    assert re.findall(r"<th>([^<]+)</th>", head) == ["metric", "nsb-arctan", "nsb-linear", "apf"]
    # The replays differ (each controller's own motion).
    assert len({found[f"replay-{i}"] for i in range(3)}) == 3
    # One copy of viser's client for all three.
    assert page.count("__VISER_EMBED_DATA__") == 1


def test_per_robot_metrics_get_their_own_table(tmp_path):
    result = scripted_run(tmp_path, n_robots=2)
    result.metrics["robots"] = [
        dict(result.metrics, robot="bot0", min_clearance_m=0.5),
        dict(result.metrics, robot="bot1", min_clearance_m=0.7),
    ]
    page = skeleton(page_of(result.report().page))
    assert "<h3>robot bot0</h3>" in page and "<h3>robot bot1</h3>" in page
    assert "0.7" in page


def test_report_stays_small(tmp_path):
    result = scripted_run(tmp_path, ("nsb-arctan", "nsb-linear", "nsb-crisp", "apf"), duration=8.0)
    size = result.report().page.stat().st_size
    assert size < 10_000_000
    # The replays are the bulk, one client shared by all: well under a megabyte each.
    assert size < 900_000 + 4 * 600_000


def test_replays_get_fewer_frames_when_over_budget(tmp_path, monkeypatch):
    import springskin.report as report

    result = scripted_run(tmp_path, ("a", "b"))
    monkeypatch.setattr(report, "REPLAY_BUDGET_BYTES", 40_000)
    small = page_of(result.report().page)
    frames = int(re.search(r"(\d+) frames per controller", small).group(1))
    assert frames < 134 / 2


def test_explicit_options_are_used(tmp_path):
    result = scripted_run(tmp_path)
    page = page_of(result.report(ReplayOptions(max_frames=12)).page)
    assert "12 frames" in page or "13 frames" in page


def test_missing_replay_still_gives_a_report(tmp_path, monkeypatch):
    import springskin.report as report

    def no_viser(*_a, **_k):
        raise SpringskinError("the 3D replay needs the 'viser' package")

    monkeypatch.setattr(report, "replay_html", no_viser)
    files = scripted_run(tmp_path).report()
    assert files.still is None and not (tmp_path / "replay_still.png").exists()
    page = page_of(files.page)
    assert "3D replay unavailable" in page and "viser" in page
    assert "<img src='data:image/png" in page


def test_missing_figure_is_named(tmp_path):
    result = scripted_run(tmp_path)
    result.figures.append(tmp_path / "gone.png")
    page = page_of(result.report().page)
    assert "missing: gone.png" in page


def test_no_recording_is_an_error(tmp_path):
    result = scripted_run(tmp_path)
    with pytest.raises(SpringskinError, match="no recording"):
        write_report(tmp_path, {}, result.metrics)


def test_compared_metrics_must_name_the_recordings(tmp_path):
    result = scripted_run(tmp_path, ("nsb-arctan", "apf"))
    del result.compare["apf"]
    result.compare["nsb-linear"] = result.metrics
    with pytest.raises(SpringskinError, match="name nsb-arctan, nsb-linear but the recordings"):
        result.report()
    assert not (tmp_path / REPORT_NAME).exists()


def test_text_is_escaped(tmp_path):
    result = scripted_run(tmp_path)
    rec = result.recordings["nsb-arctan"]
    story = "<script>alert(1)</script> & more"
    scn = rec.scenario.model_copy(update={"story": story})
    result.recordings["nsb-arctan"] = dataclasses.replace(rec, scenario=scn)
    page = skeleton(page_of(result.report().page))
    assert "<script>alert(1)" not in page
    assert "&lt;script&gt;alert(1)&lt;/script&gt; &amp; more" in page


@pytest.mark.parametrize(
    "value, text",
    [
        (None, "—"),
        (float("nan"), "—"),
        (True, "yes"),
        (3, "3"),
        (np.int64(7), "7"),
        (0.123456, "0.1235"),
        (2.5e-5, "2.500e-05"),
        (0.0, "0"),
        (float("inf"), "∞"),
        ([1.0, 2.5], "[1, 2.5]"),
        ({"a": 1.0}, "a = 1"),
        (list(range(20)), "[0, 1, 2, 3, 4, 5, 6, 7, … (20 values)]"),
        ("apf", "apf"),
    ],
)
def test_format_value(value, text):
    assert format_value(value) == text


def test_split_viser_html():
    page = '<html><head><script>window.__VISER_EMBED_DATA__="QUJD";x</script></head></html>'
    client, data = split_viser_html(page)
    assert data == "QUJD"
    assert client.replace(DATA_MARKER, data) == page
    assert split_viser_html("<html></html>") is None


def test_the_verdict_comes_first_with_a_line_per_controller(compared):
    result, path = compared
    page = html.unescape(skeleton(page_of(path)))
    main = page.index("<main>")
    assert page.index('id="verdict"') - main < 20  # the first section of the page
    assert page.index('id="verdict"') < page.index('id="parameters"')
    for name in result.compare:
        assert f"<b>{name}</b>: OK: no collisions, no self-collisions" in page


def test_metrics_have_a_glossary_with_units(single):
    _, path = single
    page = html.unescape(skeleton(page_of(path)))
    assert "What the metrics mean" in page
    assert "<dt>min clearance [m] <code>min_clearance_m</code></dt><dd>smallest exact" in page
    assert "[m]" in page and "[µs]" in page and "[count]" in page


def test_figures_have_captions_naming_the_controllers(compared):
    result, path = compared
    page = html.unescape(skeleton(page_of(path)))
    from springskin.analysis.figures import CAPTIONS

    caps = re.findall(r"<figcaption>(.*?)</figcaption>", page)
    assert len(caps) == len(result.figures)
    known = [c for f, c in zip(result.figures, caps, strict=True) if Path(f).stem in CAPTIONS]
    assert known and all(len(c) > 30 for c in known), caps  # sentences, not file names
    names = list(result.recordings)
    assert any(f"controller {names[0]}" in c for c in caps) or any(
        "controllers " + ", ".join(names) in c for c in caps
    )


def test_the_replay_opens_on_demand_paused_and_without_viser_notices(single):
    _, path = single
    page = page_of(path)
    assert "<iframe id='replay-frame' title='3D replay' hidden" in page
    assert "id='replay-open'" in page and "id='replay-still'" in page
    client = blobs(page)["replay-client"]
    assert ".mantine-Notifications-root { display: none !important; }" in client
    assert "springskinPaused" in client
    text = html.unescape(skeleton(page))
    assert "radius 0.25 m" in text and "half-extents 0.2 × 0.2 × 0.2 m" in text


def _rows(page: str, table_class: str) -> list[list[str]]:
    """The body rows of the first table of that class, as text cells."""
    table = page.split(f'<table class="{table_class}">')[1].split("</table>")[0]
    body = table.split("<tbody>")[1]
    rows = re.findall(r"<tr>(.*?)</tr>", body, re.S)
    return [[re.sub(r"<[^>]+>", "", c) for c in re.findall(r"<td>(.*?)</td>", r)] for r in rows]


def test_the_metrics_table_names_each_metric_in_words_with_its_unit(single):
    result, path = single
    page = html.unescape(skeleton(page_of(path)))
    names = [row[0] for row in _rows(page, "metrics")]
    assert names == [metric_label(k) for k in result.metrics]
    for key, label in (
        ("min_clearance_m", "min clearance [m]"),
        ("control_step_us_median", "step median [µs]"),
        ("return_time_s", "return time [s]"),
        ("self_collisions", "self-collisions [events]"),
    ):
        assert label in names, key
    assert not [n for n in names if "_" in n], names  # no snake_case key left
    values = dict((row[0], row[1]) for row in _rows(page, "metrics"))
    assert values["min clearance [m]"] == "0.12"  # the label sits on its own metric's row


def test_a_label_is_made_from_the_unit_a_new_key_carries():
    assert metric_label("min_clearance_m") == METRIC_LABELS["min_clearance_m"]
    assert metric_label("settle_time_s") == "settle time [s]"
    assert metric_label("loop_us_p50") == "loop p50 [µs]"
    assert metric_label("m_count") == "m count"  # a first word is never a unit
    assert metric_label("robot") == "robot"


def test_the_design_contracts_metrics_all_have_a_label():
    contract = (
        "duration_s steps collisions self_collisions min_clearance_m min_sensor_distance_m "
        "path_rms_error_m path_max_error_m final_error_m return_time_s chattering "
        "max_joint_speed joint_limit_violations control_step_us_median control_step_us_p99 "
        "realtime_factor"
    ).split()
    for key in contract:
        assert key in METRIC_LABELS and "_" not in METRIC_LABELS[key], key
    # a key that carries a unit has a label that ends in it
    for key, label in METRIC_LABELS.items():
        unit = {"m": "[m]", "s": "[s]"}.get(key.rsplit("_", 1)[-1])
        assert unit is None or label.endswith(unit), key


@pytest.fixture(scope="module")
def three_laws(tmp_path_factory):
    result = scripted_run(tmp_path_factory.mktemp("laws"), ("nsb-linear", "apf", "qp-damper"))
    page = html.unescape(skeleton(page_of(result.report().page)))
    table = page.split("Controller parameters")[1].split("</table>")[0]
    body = table.split("<tbody>")[1]
    rows = re.findall(r"<tr>(.*?)</tr>", body, re.S)
    cells = [[re.sub(r"<[^>]+>", "", c) for c in re.findall(r"<td>(.*?)</td>", r)] for r in rows]
    head = re.findall(r"<th>([^<]+)</th>", table)
    return result, {row[1]: dict(zip(head, row, strict=True)) for row in cells}


def test_each_controller_row_shows_its_own_parameters(three_laws):
    result, rows = three_laws
    apf, nsb, qp = rows["apf"], rows["nsb-linear"], rows["qp-damper"]
    recorded = {c: rec.robots[0].params for c, rec in result.recordings.items()}
    # APF: no task combination and no γ_o; its own η and ρ₀ first, as the run recorded them
    assert recorded["apf"]["combination"] == {"kind": "none"}
    assert apf["combination λ"] == "— (no task combination)"
    assert "ε" not in apf["combination λ"] and "linear" not in apf["combination λ"]
    eta = recorded["apf"]["options"]["eta"]
    assert apf["its own parameters"].startswith(
        f"η = {eta:g} m⁴/s, ρ₀ = r_k of each sensor, k_p = 2 1/s"
    )
    assert "feed-forward J⁺ẋ_d = yes" in apf["its own parameters"]
    # NSB: its combination with ε, both gains, its path task's settings
    assert nsb["combination λ"] == "linear, ε = 0.08 m"
    assert nsb["gains"] == "γ_o = 1 1/s, γ_g = 2 1/s"
    assert "DLS damping μ_max = 0.04" in nsb["its own parameters"]
    # qp-damper: γ_g only, its damper's ξ, μ, d_i and d_s
    assert qp["gains"] == "γ_g = 2 1/s" and qp["combination λ"] == "— (no task combination)"
    own = qp["its own parameters"]
    for text in ("ξ = 0.5 m/s", "μ = 0.001", "influence distance d_i = r_k of each sensor"):
        assert text in own, own
    assert "stopping distance d_s = the fraction d_s / f_k of each sensor's f_k" in own


def test_a_set_parameter_replaces_what_an_unset_one_stands_for(three_laws, tmp_path):
    result, _ = three_laws
    rec = result.recordings["apf"]
    robot = rec.robots[0]
    params = dict(robot.params, options=dict(robot.params["options"], rho_0=0.3))
    recs = {"apf": dataclasses.replace(rec, robots=(dataclasses.replace(robot, params=params),))}
    page = write_report(tmp_path, recs, result.compare["apf"], figures=[]).page
    text = html.unescape(skeleton(page_of(page)))
    row = text.split("Controller parameters")[1].split("</table>")[0]
    assert "ρ₀ = 0.3 m" in row and "r_k of each sensor" not in row


def test_the_snapshots_take_a_whole_row_of_the_page(tmp_path):
    import matplotlib.pyplot as plt

    from springskin.analysis.figures import DPI, draw_figure

    result = scripted_run(tmp_path)
    fig = draw_figure("snapshots", result.recordings)
    fig.savefig(tmp_path / "snapshots.png", dpi=DPI)
    plt.close(fig)
    result.figures.append(tmp_path / "snapshots.png")
    page = page_of(result.report().page).split('id="figures"')[1]
    figures = re.findall(r"<figure([^>]*)><img [^>]*title='([^']+)'", page)
    assert figures == [("", "distance.png"), ("", "lambda.png"), (" class='wide'", "snapshots.png")]
    assert "figure.wide { grid-column: 1 / -1; }" in page_of(result.out / REPORT_NAME)
