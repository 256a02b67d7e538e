"""Reports of real runs of the shipped scenarios (short, kinematic), checked in the browser."""

from __future__ import annotations

import html
import json
import re

import pytest
from report_browser import chromium
from test_report_browser import check_report

from springskin.pipeline import run_scenario
from springskin.report import write_report
from springskin.sim.scenario import resolve_scenario, shipped_scenarios

DURATION = 2.0  # [s] of each run: enough for motion, short enough for CI


@pytest.fixture(scope="module")
def browser():
    with chromium() as driver:
        yield driver


@pytest.fixture(scope="module")
def case1(tmp_path_factory):
    """case1 with its comparison controllers, as ``springskin run case1`` does."""
    return run_scenario(
        "case1", out=tmp_path_factory.mktemp("case1"), kinematic=True, duration=DURATION
    )


def test_case1_report_holds_every_controller_and_figure(case1):
    page = (case1.out / "report.html").read_text(encoding="utf-8")
    assert len(case1.recordings) == len(case1.compare) > 1
    for name in case1.recordings:
        assert f">{name}</button>" in page
    imgs = re.findall(r"<img src='data:image/png;base64,", page.split('id="figures"')[1])
    assert len(imgs) == len(case1.figures) > 0
    saved = json.loads((case1.out / "metrics.json").read_text())
    assert saved["scenario"] == "case1"
    assert (case1.out / "report.html").stat().st_size < 10_000_000


def test_case1_report_in_browser(browser, case1):
    check_report(browser, case1.out / "report.html", "case1", n_replays=len(case1.recordings))


#: Shipped scenarios also checked in the browser: two robots (case2), a moving obstacle (case4).
IN_BROWSER = {"case2", "case4"}


@pytest.mark.parametrize("name", sorted(set(shipped_scenarios()) - {"case1"}))
def test_shipped_scenario_report(request, tmp_path, name):
    result = run_scenario(name, out=tmp_path, kinematic=True, duration=DURATION, compare=False)
    # again: the report alone can be rewritten from a result
    files = write_report(
        result.out,
        result.recordings,
        result.metrics,
        compare=result.compare,
        figures=result.figures,
    )
    path = files.page
    assert path == tmp_path / "report.html"
    assert files.written == tuple(result.written[-2:])  # the page and its still, as the run
    page = path.read_text(encoding="utf-8")
    scn = resolve_scenario(name)
    assert html.escape(scn.story) in page
    for r in scn.robot:
        assert f"<td>{r.name}</td>" in page
    figures = page.split('id="figures"')[1]
    assert len(re.findall(r"<img src='data:image/png;base64,", figures)) == len(result.figures)
    data = re.search(r"<script type='application/json' id='replay-0' data-kind='data'>", page)
    assert data, "the replay is missing"
    if name in IN_BROWSER:
        browser = request.getfixturevalue("browser")
        check_report(browser, path, name, n_replays=len(result.recordings))
