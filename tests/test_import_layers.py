"""Imports run one way: every import in the package (those inside functions
included) goes to the importer's own layer or one above it in the layer
table of docs/design.md, and no import circle closes anywhere; an import
inside a function says in a comment why it is there and not at the top.

The layer order is read from that table (its "where" column, row by row),
so the document and the check cannot drift apart: a new file outside every
row, or a row the parser cannot read, fails here."""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DESIGN = ROOT / "docs" / "design.md"



def layer_table(text: str) -> list[tuple[str, list[str]]]:
    """(layer, [paths]) of the rows of the table under "## Layers", in order."""
    section = re.search(r"^## Layers\n(.*?)(?=^## )", text, re.S | re.M)
    assert section, "docs/design.md has no '## Layers' section"
    rows = []
    for line in section.group(1).splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not line.startswith("|") or len(cells) < 3 or cells[0] in ("layer", "") or set(cells[0]) <= {"-"}:
            continue
        rows.append((cells[0], re.findall(r"`([^`]+)`", cells[1])))
    assert rows and all(paths for _, paths in rows), f"cannot read the layer table: {rows}"
    return rows


def module_name(path: str) -> str:
    parts = list(Path(path).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer_of(path: str, rows) -> int | None:
    """Index of the row whose "where" entry (a file or a folder/) is the
    longest match of ``path``."""
    best = None
    for i, (_, where) in enumerate(rows):
        for w in where:
            if path == w or (w.endswith("/") and path.startswith(w)):
                if best is None or len(w) > best[1]:
                    best = (i, len(w))
    return None if best is None else best[0]


def imports_of(sources: dict[str, str]) -> list[tuple[str, str, int]]:
    """(importer, imported module, line) of every import of the package's
    own modules in ``sources`` (path -> text), anywhere in the file."""
    modules = {module_name(p): p for p in sources}
    packages = {module_name(p) for p in sources if p.endswith("__init__.py")}

    def known(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    edges = []
    for path, text in sources.items():
        me = module_name(path)
        here = me.split(".") if me in packages else me.split(".")[:-1]
        for node in ast.walk(ast.parse(text, path)):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = ".".join(here[: len(here) - node.level + 1] + ([node.module] if node.module else []))
                else:
                    base = node.module or ""
                # "from pkg import sub" imports the submodule; "from mod import name" the module
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            else:
                continue
            for t in targets:
                target = known(t)
                if target is not None and target != me:
                    edges.append((me, target, node.lineno))
    return edges


def unexplained_lazy_imports(path: str, text: str) -> list[str]:
    """Imports inside functions with no comment on their line or the line
    above (the reason they are not at the top: an optional dependency, the
    start-up time of a heavy one, a probe)."""
    lines = text.splitlines()
    tree = ast.parse(text, path)
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inside = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if in_function and isinstance(child, (ast.Import, ast.ImportFrom)):
                span = lines[child.lineno - 2: child.end_lineno]
                if not any("#" in line for line in span):
                    found.append(f"{path}:{child.lineno}: {lines[child.lineno - 1].strip()}")
            visit(child, inside)

    visit(tree, False)
    return found


def upward(edges, layer: dict[str, int]) -> list[tuple[str, str, int]]:
    return [(a, b, ln) for a, b, ln in edges if layer[b] > layer[a]]


def cycles(edges) -> list[list[str]]:
    """The import circles: strongly connected sets of more than one module
    (Tarjan), each as a closed path through it."""
    graph: dict[str, set[str]] = {}
    for a, b, _ in edges:
        graph.setdefault(a, set()).add(b)
        graph.setdefault(b, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            members = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                members.append(w)
                if w == v:
                    break
            if len(members) > 1:
                found.append(_closed_path(graph, set(members)))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def _closed_path(graph, members: set[str]) -> list[str]:
    start = min(members)
    # breadth-first back to start inside the set: the shortest circle through it
    paths = {start: [start]}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph[v] & members):
                if w == start:
                    return paths[v] + [start]
                if w not in paths:
                    paths[w] = paths[v] + [w]
                    nxt.append(w)
        frontier = nxt
    raise AssertionError("a strongly connected set without a circle")


@pytest.fixture(scope="module")
def package():
    rows = layer_table(DESIGN.read_text())
    sources = {p.relative_to(ROOT).as_posix(): p.read_text() for p in sorted((ROOT / "locomotor").rglob("*.py"))}
    return rows, sources, imports_of(sources)


def test_every_module_has_a_row_in_the_layer_table(package):
    rows, sources, _ = package
    homeless = [p for p in sources if layer_of(p, rows) is None]
    assert not homeless, f"files in no row of the layer table of docs/design.md: {homeless}"
    assert len(rows) >= 5 and [name for name, _ in rows][-1] == "package namespace"


def test_no_import_runs_up_the_layers(package):
    rows, sources, edges = package
    layer = {module_name(p): layer_of(p, rows) for p in sources}
    bad = upward(edges, layer)
    found = sorted({f"{a} (line {ln}) imports {b}: {rows[layer[a]][0]} -> {rows[layer[b]][0]}" for a, b, ln in bad})
    assert not found, "imports against the layer order:\n" + "\n".join(found)


def test_no_import_circle(package):
    _, _, edges = package
    circles = cycles(edges)
    assert not circles, "import circles:\n" + "\n".join(" -> ".join(c) for c in circles)


def test_imports_inside_functions_say_why(package):
    _, sources, _ = package
    found = [hit for path, text in sources.items() for hit in unexplained_lazy_imports(path, text)]
    assert not found, ("imports inside functions without a reason (move them to the top, or say why not):\n"
                       + "\n".join(found))


def test_the_checks_see_what_they_must():
    # a synthetic package: an import inside a function that runs up a layer
    # and closes a circle, a submodule imported as "from . import x", and
    # a relative import two levels up
    rows = layer_table("## Layers\n\n| layer | where | holds |\n|---|---|---|\n"
                       "| low | `pkg/low.py`, `pkg/sub/` | a |\n| high | `pkg/high.py` | b |\n\n## Next\n")
    assert rows == [("low", ["pkg/low.py", "pkg/sub/"]), ("high", ["pkg/high.py"])]
    sources = {
        "pkg/__init__.py": "",
        "pkg/low.py": "import math\n\ndef f():\n    from .high import g\n    return g\n",
        "pkg/high.py": "from . import low\nfrom .sub import leaf\n",
        "pkg/sub/__init__.py": "",
        "pkg/sub/leaf.py": "from ..low import f\n",
    }
    edges = imports_of(sources)
    assert sorted((a, b) for a, b, _ in edges) == [
        ("pkg.high", "pkg.low"), ("pkg.high", "pkg.sub.leaf"), ("pkg.low", "pkg.high"), ("pkg.sub.leaf", "pkg.low")]
    layer = {module_name(p): layer_of(p, rows) for p in sources if p != "pkg/__init__.py"}
    assert layer == {"pkg.low": 0, "pkg.sub": 0, "pkg.sub.leaf": 0, "pkg.high": 1}
    assert [(a, b, ln) for a, b, ln in upward(edges, layer)] == [("pkg.low", "pkg.high", 4)]
    assert cycles(edges) == [["pkg.high", "pkg.low", "pkg.high"]]
    assert cycles([e for e in edges if e[0] != "pkg.low"]) == []
    probe = ("import math\n\ndef f():\n    import json\n    import scipy  # heavy: only f needs it\n"
             "    # the optional extra\n    import pandas\n    return json, scipy, pandas\n")
    assert unexplained_lazy_imports("probe.py", probe) == ["probe.py:4: import json"]
