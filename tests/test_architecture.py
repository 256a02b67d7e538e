"""The import graph of src/springskin: one direction, no cycles, no private names across packages.

Built from the source with ``ast`` (every ``import``, also those inside functions, since a lazy
import is still a dependency). The layers are those of docs/architecture.md's table (a test
checks that the two agree), lowest first; a package may import only from lower layers (and
from itself).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

SRC = Path(__file__).parent.parent / "src"

#: The packages by layer, lowest first. A package not listed is checked for cycles only.
LAYERS: tuple[tuple[str, ...], ...] = (
    (
        "springskin",
        "springskin.errors",
        "springskin._jit",
        "springskin.progress",
        "springskin.templates",
        "springskin.models",
        "springskin.skins",
        "springskin.scenarios",
    ),
    ("springskin.control",),
    ("springskin.robot", "springskin.sensing", "springskin.peers"),
    ("springskin.controller",),
    ("springskin.sim",),
    ("springskin.analysis", "springskin.safety"),
    ("springskin.report", "springskin.scenes"),
    ("springskin.pipeline",),
    ("springskin.sweep",),
    ("springskin.bench",),  # SkinBench runs its scenes on the sweep's process pool
    ("springskin.summary",),  # the metric tables of both command lines
    ("springskin.ros2", "springskin.warmup"),
    ("springskin.cli",),
    ("springskin.console",),  # the entry point: the command line, or the extra it needs
)
LAYER = {pkg: i for i, group in enumerate(LAYERS) for pkg in group}

#: Knots that are known and not yet untied, each with the reason; the tests fail on any other.
KNOWN_CYCLES: list[list[str]] = []
KNOWN_PACKAGE_CYCLES: list[list[str]] = []
KNOWN_PRIVATE: set[tuple[str, str, str]] = set()


def _modules() -> dict[str, Path]:
    out = {}
    for p in (SRC / "springskin").rglob("*.py"):
        parts = list(p.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, str | None, int]]:
    """(module, imported name or None, line) of every import of a module."""
    pkg = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out: list[tuple[str, str | None, int]] = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, None, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out += [(mod, a.name, node.lineno) for a in node.names]
    return out


def _package(module: str) -> str:
    return ".".join(module.split(".")[:2])


def _edges() -> dict[str, set[tuple[str, str | None, int]]]:
    edges: dict[str, set[tuple[str, str | None, int]]] = {}
    for name, path in MODULES.items():
        for mod, item, line in _imports(name, path):
            if not mod.startswith("springskin"):
                continue
            target = f"{mod}.{item}" if item and f"{mod}.{item}" in MODULES else mod
            if target in MODULES:
                edges.setdefault(name, set()).add((target, item, line))
    return edges


EDGES = _edges()


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(set(graph) | {w for ws in graph.values() for w in ws}):
        if v not in index:
            visit(v)
    return found


def test_private_names_are_recognised() -> None:
    assert _private(["_validate"]) and _private(["controller", "_tick"])
    assert not _private(["validate", "__init__"])


def test_the_graph_is_read() -> None:
    # the parse sees what is there: a known edge and a known lazy (function-level) import
    assert ("springskin.control.types", "Command", 0) not in EDGES["springskin.control.nsb"]
    assert any(t == "springskin.control.types" for t, _, _ in EDGES["springskin.control.nsb"])
    assert any(t == "springskin.cli" for t, _, _ in EDGES["springskin.console"])
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle_between_modules() -> None:
    graph = {a: {t for t, _, _ in ts if t != a} for a, ts in EDGES.items()}
    assert [c for c in _cycles(graph) if c not in KNOWN_CYCLES] == []


def test_no_import_cycle_between_packages() -> None:
    graph: dict[str, set[str]] = {}
    for a, ts in EDGES.items():
        for t, _, _ in ts:
            if _package(a) != _package(t):
                graph.setdefault(_package(a), set()).add(_package(t))
    assert [c for c in _cycles(graph) if c not in KNOWN_PACKAGE_CYCLES] == []


@pytest.mark.parametrize("module", sorted(EDGES))
def test_imports_go_down_the_layers(module: str) -> None:
    pkg = _package(module)
    if pkg not in LAYER:
        pytest.skip(f"{pkg} is not in LAYERS")
    for target, _, line in sorted(EDGES[module]):
        other = _package(target)
        if other == pkg or other not in LAYER:
            continue
        assert LAYER[other] < LAYER[pkg] or LAYER[other] == 0, (
            f"{module}:{line} imports {target}, a layer above or beside it"
        )


def test_the_table_of_names_names_by_path_only_what_it_may_not_import() -> None:
    # an entry "module:attribute" of control's one table of names is an import the graph
    # above does not see: it is allowed only for a package above control (the peers), which
    # control must not import; anything control may import it imports
    from springskin.control.registry import CONTROLLERS

    by_path = {name: entry for name, entry in CONTROLLERS.items() if isinstance(entry, str)}
    assert by_path == {"qp-damper": "springskin.peers:QPDamper.from_params"}
    for name, entry in by_path.items():
        module = entry.partition(":")[0]
        assert module in MODULES, f"{name}: {module} is not a module of springskin"
        assert LAYER[_package(module)] > LAYER["springskin.control"], (
            f"{name}: {module} may be imported by springskin.control; import it instead"
        )


def _private(parts: list[str]) -> bool:
    return any(p.startswith("_") and not p.startswith("__") for p in parts)


@pytest.mark.parametrize("module", sorted(EDGES))
def test_no_private_name_crosses_a_package(module: str) -> None:
    # springskin._jit and the like are the library's own shared internals (root level)
    for target, item, line in sorted(EDGES[module], key=str):
        if _package(target) == _package(module):
            continue
        names = target.split(".")[2:] + ([item] if item else [])
        if (module, target, item) in KNOWN_PRIVATE:
            continue
        assert not _private(names), f"{module}:{line} imports a private {target} {item or ''}"


def _documented_layers() -> tuple[tuple[str, ...], ...]:
    """The layer table of docs/architecture.md, between its ``layers`` markers."""
    text = (SRC.parent / "docs" / "architecture.md").read_text()
    block = text.split("<!-- layers:", 1)[1].split("<!-- /layers -->", 1)[0]
    rows = []
    for line in block.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[0].isdigit():
            assert int(cells[0]) == len(rows), f"docs/architecture.md: layer {cells[0]} misplaced"
            rows.append(tuple(re.findall(r"`([\w.]+)`", cells[1])))
    return tuple(rows)


def test_the_documented_layers_are_the_checked_ones() -> None:
    assert _documented_layers() == LAYERS


def test_every_package_is_in_a_layer() -> None:
    packages = {_package(m) for m in MODULES}
    assert sorted(packages - set(LAYER)) == []


def test_every_exception_lives_in_errors_py() -> None:
    for name, path in MODULES.items():
        if name == "springskin.errors":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef):
                bases = {getattr(b, "id", getattr(b, "attr", "")) for b in node.bases}
                assert not any(b.endswith(("Error", "Exception")) for b in bases), (
                    f"{name}: class {node.name} is an exception outside springskin/errors.py"
                )


#: What ``pip install springskin`` (no extra) holds: the method, without the simulator.
CORE: tuple[str, ...] = (
    "springskin",
    "springskin.errors",
    "springskin._jit",
    "springskin.models",
    "springskin.skins",
    "springskin.control",
    "springskin.robot",
    "springskin.sensing",
    "springskin.peers",
    "springskin.controller",
    "springskin.console",
)
#: The packages of the extras (``sim`` and the peers' solvers): never imported by the core at
#: module level (inside a function, where the extra's feature is used, they may be).
EXTRAS = ("typer", "rich", "pydantic", "matplotlib", "viser", "daqp", "qpsolvers", "mink", "ray")
#: Core modules that are the extras' own, each with the reason.
CORE_EXEMPT = {
    "springskin.robot.skin_schema": "the skin file's pydantic schema; skin.py checks a file "
    "without it when pydantic is absent",
}


def _module_level_imports(path: Path) -> list[tuple[str, int]]:
    """The modules a file imports outside every function (what importing it runs)."""
    out: list[tuple[str, int]] = []

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
                continue
            if isinstance(child, ast.Import):
                out.extend((a.name, child.lineno) for a in child.names)
            elif isinstance(child, ast.ImportFrom) and not child.level:
                out.append((child.module or "", child.lineno))
            elif isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                continue
            visit(child)

    visit(ast.parse(path.read_text()))
    return out


CORE_MODULES = sorted(
    m for m in MODULES if (m in CORE or _package(m) in CORE[1:]) and m not in CORE_EXEMPT
)


def test_the_core_modules_are_found() -> None:
    assert "springskin.controller" in CORE_MODULES and "springskin.control.nsb" in CORE_MODULES
    assert "springskin.robot.skin" in CORE_MODULES and "springskin.cli" not in CORE_MODULES
    # the walk sees a module-level import and skips one inside a function
    found = [m for m, _ in _module_level_imports(MODULES["springskin.robot.skin_schema"])]
    assert "pydantic" in found
    lazy = [m for m, _ in _module_level_imports(MODULES["springskin.console"])]
    assert "springskin.cli" not in lazy


@pytest.mark.parametrize("module", CORE_MODULES)
def test_the_core_imports_no_extra_at_module_level(module: str) -> None:
    for target, line in _module_level_imports(MODULES[module]):
        assert target.split(".")[0] not in EXTRAS, (
            f"{module}:{line} imports {target} at module level: the core (pip install "
            "springskin) would need an extra"
        )
    for target, line in _module_level_imports(MODULES[module]):
        if target.startswith("springskin") and target in MODULES:
            assert target in CORE_MODULES or target in CORE_EXEMPT or _package(target) in CORE, (
                f"{module}:{line} imports {target}, which is not in the core"
            )
