"""``springskin report DIR``: metrics, figures and report rebuilt from a run's folder alone.

Each run folder is copied, its outputs deleted (every ``metrics.json``, ``compare.json``, the
PNGs and ``report.html``; a folder of ``springskin compare`` keeps the names of its runs in
``compare.json``, without their metrics), and ``springskin report`` writes them again from the saved
recordings. The metrics must parse equal, the figures be the same files with the same pixels
(matplotlib's Agg backend is deterministic) and the report equal once its one time-dependent
part, the "written <date time>" line (:data:`WRITTEN`), is removed.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread
from typer.testing import CliRunner

from springskin.cli import app
from springskin.errors import NotARun
from springskin.pipeline import compare_scenario, report_run_dir, run_scenario
from springskin.sim.recorder import RECORDING_NAME

runner = CliRunner()

#: The report's only time-dependent text: when it was written.
WRITTEN = re.compile(r"written \d{4}-\d\d-\d\d \d\d:\d\d[^<]*<")


@pytest.fixture(scope="module")
def folders(tmp_path_factory) -> dict[str, Path]:
    """Short runs: case1 kinematic with its comparison controllers in compare/, case4 dynamic
    (a moving obstacle), and a folder of ``springskin compare``."""
    root = tmp_path_factory.mktemp("runs")
    run_scenario("case1", out=root / "case1", kinematic=True, duration=1.0, compare=True)
    run_scenario("case4", out=root / "case4", duration=0.5, compare=False)
    compare_scenario("case2", ["nsb-linear", "apf"], out=root / "cmp", kinematic=True, duration=0.5)
    return {p.name: p for p in root.iterdir()}


def _outputs(folder: Path) -> list[Path]:
    """What ``springskin report`` rebuilds, relative to the folder."""
    found = [*folder.rglob("metrics.json"), *folder.rglob("compare.json")]
    found += [*folder.glob("*.png"), folder / "report.html"]
    return sorted(p.relative_to(folder) for p in found if p.is_file())


def _rebuilt(src: Path, tmp_path: Path) -> Path:
    dst = tmp_path / src.name
    shutil.copytree(src, dst)
    index = None
    if not (dst / RECORDING_NAME).exists():  # springskin compare: compare.json lists the runs
        index = {name: {} for name in json.loads((dst / "compare.json").read_text())}
    for rel in _outputs(dst):
        (dst / rel).unlink()
    if index is not None:
        (dst / "compare.json").write_text(json.dumps(index))  # the names, no metrics
    assert not (dst / "report.html").exists() and not list(dst.glob("*.png"))
    res = runner.invoke(app, ["report", str(dst)])
    assert res.exit_code == 0, res.output
    # it names every file it wrote, and only those: all the outputs, which were deleted (its
    # last line; the lines before it are the progress of its phases)
    said = re.fullmatch(r"wrote (.*) in (.*)/", res.output.strip().splitlines()[-1])
    assert said and Path(said.group(2)) == dst, res.output
    listed = [Path(p) for p in said.group(1).split(", ")]
    assert sorted(listed) == _outputs(dst) and len(set(listed)) == len(listed), res.output
    assert Path("replay_still.png") in listed
    return dst


@pytest.mark.parametrize("name", ["case1", "case4", "cmp"])
def test_report_rebuilds_the_runs_outputs_from_its_folder(folders, tmp_path, name) -> None:
    src = folders[name]
    dst = _rebuilt(src, tmp_path)
    made = _outputs(src)
    assert _outputs(dst) == made  # the same files, sub-runs' metrics included
    if name == "case1":
        assert len(list(src.glob("compare/*/metrics.json"))) == 3
    if name == "cmp":
        assert {p.parent.name for p in src.glob("*/metrics.json")} == {"nsb-linear", "apf"}
    for rel in made:
        a, b = src / rel, dst / rel
        if rel.suffix == ".json":
            assert json.loads(b.read_text()) == json.loads(a.read_text()), rel
        elif rel.suffix == ".png":
            pa, pb = imread(a), imread(b)
            assert pa.shape == pb.shape and np.array_equal(pa, pb), rel
        else:
            page_a, page_b = a.read_text(encoding="utf-8"), b.read_text(encoding="utf-8")
            assert len(WRITTEN.findall(page_a)) == 1
            assert WRITTEN.sub("", page_b) == WRITTEN.sub("", page_a), rel


def test_the_report_shows_each_controllers_typed_parameters(folders) -> None:
    page = (folders["case1"] / "report.html").read_text(encoding="utf-8")
    table = page.split("Controller parameters")[1].split("</table>")[0]
    meta = json.loads((folders["case1"] / "recording.json").read_text())
    params = meta["robots"][0]["params"]
    assert params["combination"] == {"kind": "arctan", "K": 20.0}  # case1's nsb-arctan, K
    assert "arctan, K = 20 1/m" in table
    assert "linear, ε = 0.08 m" in table  # the comparison's nsb-linear
    assert f"r_k {params['springs']['r_k']:g} m, f {params['springs']['f']:g} m" in table
    assert "γ_o = 1 1/s, γ_g = 2 1/s" in table
    for name in ("nsb-arctan", "nsb-linear", "nsb-crisp", "apf"):
        assert f">{name}</span>" in table
    # APF's row: what its law ran with (η, ρ₀, k_p), no task combination and no ε of its own
    apf = next(r for r in table.split("<tr>") if ">apf</span>" in r)
    sub = json.loads((folders["case1"] / "compare" / "apf" / "recording.json").read_text())
    own = sub["robots"][0]["params"]
    assert own["combination"] == {"kind": "none"} and own["gains"]["gamma_o"] is None
    assert "ε = " not in apf and "linear" not in apf and "γ_o" not in apf
    assert "no task combination" in apf
    assert f"η = {own['options']['eta']:g} m⁴/s, ρ₀ = r_k of each sensor" in apf
    assert f"k_p = {own['options']['k_p']:g} 1/s" in apf


def test_every_metric_a_run_writes_has_a_label_in_words(folders) -> None:
    from springskin.analysis.labels import METRIC_LABELS

    for folder in folders.values():
        for path in folder.rglob("metrics.json"):
            metrics = json.loads(path.read_text())
            rows = [metrics, *metrics.get("robots", [])]
            for m in rows:
                for key, value in m.items():
                    if not isinstance(value, list | dict):  # the tables show these
                        assert key in METRIC_LABELS, f"{key}: add its label to METRIC_LABELS"
    page = (folders["case1"] / "report.html").read_text(encoding="utf-8")
    table = page.split('<table class="metrics">')[1].split("</table>")[0]
    assert ">min clearance [m]</span>" in table and "min_clearance_m</" not in table


def test_report_of_a_missing_folder_or_a_folder_that_is_no_run_is_one_line(tmp_path) -> None:
    for folder, needle in ((tmp_path / "none", "no such folder"), (tmp_path, "no recording.json")):
        res = runner.invoke(app, ["report", str(folder)])
        assert res.exit_code == 2, res.output
        assert needle in res.output and "Traceback" not in res.output
        assert len(res.output.strip().splitlines()) <= 2  # one line, wrapped at most once
    with pytest.raises(NotARun, match="not a springskin run folder"):
        report_run_dir(tmp_path)
