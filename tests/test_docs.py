"""The documentation is generated where it holds results, and the README stays short.

Every results table of docs/ sits between markers naming the script that renders it and the
JSON it reads (tools/doc_tables.py); docs/cli.md is rendered from the Typer app
(tools/cli_reference.py). These tests re-render both and fail when a page differs, so no
number of a generated table is kept by hand. ``mkdocs build --strict`` in .ci/run checks the
links and the API reference.
"""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tool(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"_docs_{name}", ROOT / "tools" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while it loads
    spec.loader.exec_module(module)
    return module


tables = _tool("doc_tables")
BLOCKS = [b for page in tables.pages() for b in tables.blocks(page)]


@pytest.mark.parametrize(
    "block", BLOCKS, ids=[f"{b.page.name}:{Path(b.json).stem}" for b in BLOCKS]
)
def test_a_generated_table_equals_what_its_script_makes_of_its_json(block) -> None:
    assert tables.render(block) == block.body.strip("\n"), (
        f"{block.page.relative_to(ROOT)}: the table from {block.json} is stale; "
        "run python tools/doc_tables.py"
    )


def test_the_results_tables_of_the_studies_are_generated() -> None:
    made = {b.json for b in BLOCKS}
    for json in (
        "docs/skinbench.json",
        "docs/safety.json",
        "docs/escape_study.json",
        "docs/closing_study.json",
        "docs/epsilon_sweep.json",
        "docs/apf_tuning.json",
        "docs/tof_tick.json",
        "docs/speed.json",
        "docs/raycast.json",
        "docs/case_studies.json",
        "docs/sensor_timing.json",
    ):
        assert json in made, json


def test_a_table_differing_from_its_json_is_caught() -> None:
    block = next(b for b in BLOCKS if b.json == "docs/escape_study.json")
    head, sep, row = block.body.strip("\n").partition("\n|---")
    digit = re.search(r"\d", row)
    assert digit is not None
    i = digit.start()
    changed = head + sep + row[:i] + str((int(row[i]) + 1) % 10) + row[i + 1 :]
    assert tables.render(block) != changed


def test_the_command_line_reference_is_the_apps() -> None:
    page = (ROOT / "docs" / "cli.md").read_text()
    assert _tool("cli_reference").render() == page, "run python tools/cli_reference.py"


def _nav_pages() -> set[str]:
    text = (ROOT / "mkdocs.yml").read_text()
    return set(re.findall(r"^\s+- (?:\"[^\"]*\"|[^:]+): (\S+\.md)\s*$", text, flags=re.M))


def test_every_page_is_in_the_navigation_and_every_entry_exists() -> None:
    pages = {p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs").rglob("*.md")}
    assert _nav_pages() == pages


def test_the_readme_is_short_and_keeps_the_ci_commands_in_order() -> None:
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert len(readme.splitlines()) <= 200
    for command in (
        "python3 -m venv .venv && . .venv/bin/activate && "
        'pip install -e ".[sim]" && springskin run case1',
        'pip install -e ".[test]" && python -m pytest',
    ):
        assert command in readme and command in ci, command
    headings = re.findall(r"^## (.+)$", readme, flags=re.M)
    order = ["Set up and run", "Use it on your robot", "Tests"]
    assert [h for h in headings if h in order] == order
    assert headings.index("Tests") < headings.index("Documentation")
    assert "mkdocs build --strict" in ci


def test_no_page_names_a_path_of_the_machine_it_was_written_on() -> None:
    for page in [ROOT / "README.md", ROOT / "mkdocs.yml", *tables.pages()]:
        text = page.read_text()
        assert not re.search(r"(?<![\w.])/(work|home|tmp|root|Users)/", text), page.name
