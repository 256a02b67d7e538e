"""`springskin new`: each template writes a commented scenario that loads and runs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from springskin.cli import app
from springskin.sim.checks import start_problems
from springskin.sim.scenario import load_scenario
from springskin.sim.world import build_world
from springskin.templates import TEMPLATES

runner = CliRunner()


@pytest.mark.parametrize("template", sorted(TEMPLATES))
def test_each_template_writes_a_commented_scenario_that_runs(tmp_path: Path, template) -> None:
    path = tmp_path / f"my-{template}.toml"
    res = runner.invoke(app, ["new", f"my-{template}", "--template", template, "--out", str(path)])
    assert res.exit_code == 0, res.output
    text = path.read_text()
    assert f'name = "my-{template}"' in text and "@" not in text
    assert sum(line.lstrip().startswith("#") for line in text.splitlines()) >= 4
    scn = load_scenario(path)
    assert start_problems(scn, build_world(scn)) == []
    out = tmp_path / "out"
    args = ["run", str(path), "--out", str(out), "--kinematic", "--duration", "0.2"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    assert json.loads((out / "metrics.json").read_text())["scenario"] == f"my-{template}"


def test_new_never_overwrites_and_checks_the_name(tmp_path: Path) -> None:
    path = tmp_path / "x.toml"
    assert runner.invoke(app, ["new", "x", "--out", str(path)]).exit_code == 0
    again = runner.invoke(app, ["new", "x", "--out", str(path)])
    assert again.exit_code == 2 and "exists already" in again.output
    bad = runner.invoke(app, ["new", "my scene", "--out", str(tmp_path / "y.toml")])
    assert bad.exit_code == 2 and "letters, digits" in bad.output
    tpl = runner.invoke(app, ["new", "z", "--template", "arms", "--out", str(tmp_path / "z.toml")])
    assert tpl.exit_code == 2 and "did you mean 'arm'?" in tpl.output
