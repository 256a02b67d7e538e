"""Hostile scenario and skin files: a SpringskinError naming the file, or a valid result.

Property-based (hypothesis): a shipped scenario (or skin) read as TOML, then mutated at random
— a field set to a value of any type (NaN, inf, huge, negative, a string, a list, a table), a
field deleted, an unknown field added, at any depth — must load or give a ``SpringskinError``
whose message names the file; never another exception.
"""

from __future__ import annotations

import copy
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from springskin.errors import SpringskinError
from springskin.robot.skin import _preset_files, parse_skin, read_toml
from springskin.sim.loading import parse_checked
from springskin.sim.scenario import shipped_scenarios

SOURCE = "hostile.toml"

scalars = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1, 10**9, -(10**9), 1e300, -1e-300, True, False]),
    st.integers(),
    st.text(max_size=8),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=6,
)


def _paths(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path (through tables and lists) of a parsed TOML document."""
    out = []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out.append((*prefix, k))
            out += _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out.append((*prefix, i))
            out += _paths(v, (*prefix, i))
    return out


@st.composite
def mutated(draw, doc: dict) -> dict:
    doc = copy.deepcopy(doc)
    for _ in range(draw(st.integers(1, 4))):
        paths = _paths(doc)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        what = draw(st.sampled_from(["set", "delete", "add"]))
        if what == "set":
            parent[path[-1]] = draw(values)
        elif what == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(values)
    return doc


CASE1 = read_toml(shipped_scenarios()["case1"])
CASE4 = read_toml(shipped_scenarios()["case4"])
SKIN = read_toml(_preset_files()["full17"])


def _loads_or_names_the_file(load, doc: dict) -> None:
    try:
        load(doc)
    except SpringskinError as err:
        assert SOURCE in str(err), str(err)


@pytest.mark.parametrize("base", [CASE1, CASE4], ids=["case1", "case4"])
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_a_mutated_scenario_loads_or_gives_a_named_error(base: dict, data) -> None:
    doc = data.draw(mutated(base))
    _loads_or_names_the_file(lambda d: parse_checked(d, SOURCE), doc)


@settings(max_examples=100, deadline=None)
@given(doc=mutated(SKIN))
def test_a_mutated_skin_loads_or_gives_a_named_error(doc: dict) -> None:
    _loads_or_names_the_file(lambda d: parse_skin(d, SOURCE), doc)


def test_the_strategy_reaches_deep_fields() -> None:
    """The mutations can reach a robot's path points and a skin sensor's position."""
    paths = _paths(CASE1)
    assert ("robot", 0, "path", "points", 0) in paths
    assert ("sensor", 0, "position", 1) in _paths(SKIN)
