"""docs/scenarios.md and the JSON Schemas come from the models and stay in sync with them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from springskin.cli import app
from springskin.robot.skin import SensorSpec
from springskin.sim.reference import json_schema, scenario_reference
from springskin.sim.scenario import ObstacleSpec, RobotSpec, Scenario

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"
runner = CliRunner()


def test_docs_scenarios_md_is_the_generated_reference() -> None:
    assert DOC.read_text(encoding="utf-8") == scenario_reference(), (
        "docs/scenarios.md is stale: run `springskin schema --markdown > docs/scenarios.md`"
    )


@pytest.mark.parametrize("model", [Scenario, RobotSpec, ObstacleSpec, SensorSpec])
def test_every_field_is_in_the_reference_with_a_meaning(model) -> None:
    text = scenario_reference()
    for name, info in model.model_fields.items():
        assert f"| `{name}` |" in text, name
        assert info.description, f"{model.__name__}.{name} has no description"


def test_the_reference_states_the_size_conventions_and_the_joint_order() -> None:
    text = scenario_reference()
    assert "| `box` | [hx, hy, hz] | half-extents" in text
    assert "| `sphere` | [r] | radius" in text
    assert "| 0 | `base_x` | slide |" in text and "| 4 | `arm_joint_2` | hinge |" in text
    assert "`gamma_o`" in text and "`rho_0`" in text  # controller parameters


def test_schema_command_prints_json_schemas_that_match_the_models() -> None:
    res = runner.invoke(app, ["schema"])
    assert res.exit_code == 0, res.output
    schema = json.loads(res.output)
    assert schema == json_schema("scenario")
    assert set(schema["required"]) == {"name", "duration", "robot"}
    assert schema["additionalProperties"] is False
    skin = json.loads(runner.invoke(app, ["schema", "skin"]).output)
    assert "sensor" in skin["properties"]
    bad = runner.invoke(app, ["schema", "skim"])
    assert bad.exit_code == 2 and "did you mean 'skin'?" in bad.output
