"""The package's import graph: no cycle, and every import points down the layers.

The graph is built from the sources with ``ast`` (imports inside functions count, so a
cycle cannot hide behind a lazy import). Edges into the top-level package
(``bevtarget/__init__.py``, the public facade) are left out. Layers, bottom up (see
docs/ARCHITECTURE.md): errors; components (interpolation, map types, OCV data, battery
formulas) with the kernel's layout constants; the vehicle schema and file parsing; the
catalog, the architectures and io; the one loader; procedures, database, targeting,
analyses; the CLI and the app on top.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "src" / "bevtarget"
TOP = "bevtarget"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports (anywhere in its source)."""
    files = {_module_name(p): p for p in ROOT.rglob("*.py")}
    packages = {m for m, p in files.items() if p.name == "__init__.py"}

    def resolve(name: str) -> str | None:
        while name and name not in files:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        pkg = mod if mod in packages else mod.rpartition(".")[0]
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module or ""
                names = [f"{module}.{a.name}" if f"{module}.{a.name}" in files else module for a in node.names]
            else:
                continue
            for n in names:
                if n != TOP and not n.startswith(TOP + "."):
                    continue
                r = resolve(n)
                if r and r not in (mod, TOP):
                    graph[mod].add(r)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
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
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


GRAPH = import_graph()


def _in(mod: str, prefix: str) -> bool:
    return mod == prefix or mod.startswith(prefix + ".")


def _edges_from(prefix: str) -> list[tuple[str, str]]:
    return [(m, t) for m, ts in GRAPH.items() if _in(m, prefix) for t in sorted(ts)]


def test_graph_is_read() -> None:
    # the graph sees lazy (function-level) imports: the CLI imports the loader only inside commands
    assert "bevtarget.loader" in GRAPH["bevtarget.cli.status_cmd"]
    assert len(GRAPH) > 80 and sum(map(len, GRAPH.values())) > 300


def test_no_import_cycle() -> None:
    assert cycles(GRAPH) == []


def test_cycle_finder_finds_a_cycle() -> None:
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


# The foundation: modules that import nothing of bevtarget but each other (the errors, the
# units/labels registry, the schema-introspection helper, safe reading of user files); every
# layer may import them.
FOUNDATION = ("bevtarget.errors", "bevtarget.units", "bevtarget.schema_info", "bevtarget.safe_files")

# (importing layer, what it may import from bevtarget besides the foundation): everything else is forbidden
ALLOWED: dict[str, tuple[str, ...]] = {
    **{m: () for m in FOUNDATION},
    "bevtarget.components": ("bevtarget.components", "bevtarget.sim.layout"),
    "bevtarget.vehicle": ("bevtarget.vehicle", "bevtarget.components"),
    "bevtarget.catalog": ("bevtarget.catalog", "bevtarget.vehicle.schema", "bevtarget.components"),
    "bevtarget.architecture": ("bevtarget.catalog", "bevtarget.vehicle", "bevtarget.components"),
    "bevtarget.io.vehicle_folder": ("bevtarget.vehicle.schema", "bevtarget.components"),
}


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_layer_imports_only_below(layer: str) -> None:
    bad = [(m, t) for m, t in _edges_from(layer) if not any(_in(t, a) for a in ALLOWED[layer] + FOUNDATION)]
    assert bad == [], f"{layer} may import only {ALLOWED[layer]}"


# (importing layer, a module or package it must never import)
FORBIDDEN: list[tuple[str, str]] = [
    ("bevtarget.components", "bevtarget.vehicle"),
    ("bevtarget.vehicle", "bevtarget.io"),
    ("bevtarget.vehicle", "bevtarget.architecture"),
    ("bevtarget.vehicle", "bevtarget.catalog"),
    ("bevtarget.vehicle", "bevtarget.loader"),
    ("bevtarget.catalog", "bevtarget.vehicle.load"),
    ("bevtarget.catalog", "bevtarget.sim"),
    ("bevtarget.catalog", "bevtarget.architecture"),
    ("bevtarget.database", "bevtarget.cli"),
    ("bevtarget.database", "bevtarget.app"),
    ("bevtarget.targeting", "bevtarget.cli"),
    ("bevtarget.targeting", "bevtarget.app"),
    ("bevtarget.procedures", "bevtarget.cli"),
    ("bevtarget.sim", "bevtarget.vehicle.load"),
    ("bevtarget.sim", "bevtarget.loader"),
]


@pytest.mark.parametrize(("layer", "above"), FORBIDDEN)
def test_layer_never_imports(layer: str, above: str) -> None:
    bad = [(m, t) for m, t in _edges_from(layer) if _in(t, above)]
    assert bad == []


def test_only_the_cli_imports_the_cli_and_only_the_app_imports_the_app() -> None:
    for pkg in ("bevtarget.cli", "bevtarget.app"):
        bad = [(m, t) for m, ts in GRAPH.items() if not _in(m, pkg) for t in ts if _in(t, pkg)
               and not (pkg == "bevtarget.app" and m == "bevtarget.cli.app_cmd")]
        assert bad == [], pkg


def test_app_pages_import_ui_never_each_other_or_the_shell() -> None:
    pages = sorted(m for m in GRAPH if m.startswith("bevtarget.app.pages_"))
    assert len(pages) >= 3
    for p in pages:
        assert "bevtarget.app.ui" in GRAPH[p]
        assert not GRAPH[p] & ({"bevtarget.app.shell"} | set(pages)), p
    assert not GRAPH["bevtarget.app.ui"] & ({"bevtarget.app.shell"} | set(pages))
    assert set(pages) <= GRAPH["bevtarget.app.shell"]


def test_the_loader_is_on_top_of_what_it_dispatches() -> None:
    assert {"bevtarget.architecture", "bevtarget.io.vehicle_folder", "bevtarget.vehicle.load"} <= GRAPH["bevtarget.loader"]
    below = ("bevtarget.errors", "bevtarget.components", "bevtarget.vehicle", "bevtarget.catalog",
             "bevtarget.architecture", "bevtarget.io.vehicle_folder", "bevtarget.sim")
    users = [m for m, ts in GRAPH.items() if "bevtarget.loader" in ts]
    assert users  # the CLI, the procedures, the analyses
    assert [m for m in users if any(_in(m, b) for b in below)] == []


def test_no_registration_on_import() -> None:
    """The loader dispatches explicitly: no module registers itself into another at import,
    and no package module is imported only for its side effects (``import x  # noqa: F401``)."""
    hits = []
    for p in ROOT.rglob("*.py"):
        text = p.read_text(encoding="utf-8")
        if "register_resolver" in text:
            hits.append(f"{p.relative_to(ROOT)}: register_resolver")
        for line in text.splitlines():
            if (p.name != "__init__.py"  # a package's re-exports are its public names, not side effects
                    and line.strip().startswith(("import bevtarget", "from bevtarget")) and "noqa: F401" in line):
                hits.append(f"{p.relative_to(ROOT)}: {line.strip()}")
    assert hits == []
