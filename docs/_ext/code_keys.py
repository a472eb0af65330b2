"""Cache keys of the docs' computed items, each from the code it runs.

A model page, gallery entry or guide page is recomputed when a module it
depends on changes its code, and not when an unrelated module changes or a
docstring or comment does.  The modules an item depends on are found from
the syntax trees:

- a module depends on what it imports *and reads* (a name imported only to
  be re-exported, listed in ``__all__`` as a string, is not a dependency: its
  users are traced to the module that defines it);
- an imported name is traced to the module that defines it
  (``from locomotor import simulate`` is locomotor/simulate.py, not the
  package's ``__init__``, which imports everything); an attribute read from
  an imported module (``lm.ReturnMap``) likewise;
- a name with no defining module of its own (a constant) falls back to the
  module it was imported from, with everything that module uses;
- the registry imports its models by name at run time (``get_model``), so
  ``locomotor.models`` depends on every registered model's module, and the
  engine is assembled from its files' text (``engine.codegen``), so each
  engine module depends on all of them.

The key of a set of modules hashes each module's syntax tree without
docstrings (comments are not in the tree) over the closure of its
dependencies.
"""
from __future__ import annotations

import ast
import functools
import hashlib
import importlib
import inspect
import json
import sys
import types
from pathlib import Path

PACKAGE_NAME = "locomotor"


def without_docstrings(tree: ast.AST) -> ast.AST:
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return tree


def _module(name: str) -> types.ModuleType:
    return sys.modules.get(name) or importlib.import_module(name)


# What a file's syntax tree says (its hash and the imports it reads), by the
# hash of its bytes: parsing and walking every module takes seconds, reading
# them a few milliseconds.  Where the record is written (a JSON file) is set
# by the docs build (``STORE``); unset, it stays in memory.
STORE: Path | None = None
_records: dict[str, dict] | None = None


def _load_records() -> dict[str, dict]:
    global _records
    if _records is None:
        _records = {}
        if STORE is not None and STORE.is_file():
            try:
                _records = json.loads(STORE.read_text())
            except ValueError:
                _records = {}
    return _records


def save_records() -> None:
    """Write the records of the files read, dropping those of files no longer there."""
    if STORE is None or _records is None:
        return
    live = {k: v for k, v in _records.items() if k in _used}
    STORE.parent.mkdir(parents=True, exist_ok=True)
    STORE.write_text(json.dumps(live))


_used: set[str] = set()


def _attribute_chains(tree: ast.AST, wanted: set[str]) -> dict[str, list[list[str]]]:
    """name -> the attribute chains read from it (``lm.plots.save`` gives
    ``lm: [["plots", "save"]]``), for the names in ``wanted``; a bare read
    gives an empty chain."""
    chains: dict[str, list[list[str]]] = {}
    inner = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and id(node) not in inner:
            chain, value = [], node
            while isinstance(value, ast.Attribute):
                chain.append(value.attr)
                inner.add(id(value.value))
                value = value.value
            if isinstance(value, ast.Name) and value.id in wanted:
                chains.setdefault(value.id, []).append(chain[::-1])
        elif isinstance(node, ast.Name) and node.id in wanted and id(node) not in inner \
                and not isinstance(node.ctx, ast.Store):
            chains.setdefault(node.id, []).append([])
    return chains


def _imports(tree: ast.Module, package: str) -> list[list]:
    """Each package name a tree imports and reads: ``["module", name, chains]``
    for ``import name [as alias]`` (chains from the package's root when there
    is no alias), ``["from", source, name, chains]`` for ``from source import
    name``; a name imported and never read (a re-export: ``__all__`` lists
    strings) has no chains and is left out."""
    bindings = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if _in_package(alias.name):
                    bindings.append(("module", alias.name, alias.asname or alias.name.split(".")[0],
                                     alias.asname is not None))
        elif isinstance(node, ast.ImportFrom):
            source = _absolute(node.module, node.level, package)
            if _in_package(source):
                for alias in node.names:
                    bindings.append(("from", source, alias.name, alias.asname or alias.name))
    chains = _attribute_chains(tree, {b[2] if b[0] == "module" else b[3] for b in bindings})
    found = []
    for b in bindings:
        if b[0] == "module":
            reads = chains.get(b[2], [])
            if reads:
                found.append(["module", b[1] if b[3] else PACKAGE_NAME, reads])
        elif b[2] == "*":
            found.append(["from", b[1], "*", [[]]])
        elif chains.get(b[3]):
            found.append(["from", b[1], b[2], chains[b[3]]])
    return found


def _record(text: str, package: str) -> dict:
    digest = hashlib.sha256(package.encode() + b"\0" + text.encode()).hexdigest()
    records = _load_records()
    _used.add(digest)
    if digest not in records:
        tree = ast.parse(text)
        imports = _imports(tree, package)
        code = hashlib.sha256(ast.dump(without_docstrings(tree)).encode()).hexdigest()
        records[digest] = {"code": code, "imports": imports}
    return records[digest]


def _package_of(name: str) -> str:
    return name if hasattr(_module(name), "__path__") else name.rpartition(".")[0]


@functools.lru_cache(maxsize=None)
def _module_record(name: str) -> dict:
    return _record(Path(_module(name).__file__).read_text(), _package_of(name))


def module_hash(name: str) -> str:
    return _module_record(name)["code"]


def _in_package(name: str | None) -> bool:
    return bool(name) and (name == PACKAGE_NAME or name.startswith(PACKAGE_NAME + "."))


def _defining_module(obj, fallback: str) -> str | None:
    """The package module that defines ``obj``: a module is itself, a class or
    function its ``__module__``, anything else (a constant) ``fallback``."""
    if isinstance(obj, types.ModuleType):
        return obj.__name__ if _in_package(obj.__name__) else None
    defined = getattr(obj, "__module__", None) if (inspect.isclass(obj) or callable(obj)) else None
    if defined is not None:
        return defined if _in_package(defined) else None
    return fallback


def _absolute(module: str | None, level: int, package: str) -> str:
    if level == 0:
        return module or ""
    base = package.split(".")
    base = base[:len(base) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def _through_chain(module_name: str, chain: list[str]) -> str | None:
    """The module an attribute chain from ``module_name`` ends in, read up to
    the first class or function (``lm.plots.save`` -> locomotor.plots)."""
    obj, where = _module(module_name), module_name
    for attr in chain:
        if not hasattr(obj, attr):
            break
        obj = getattr(obj, attr)
        if not isinstance(obj, types.ModuleType):
            return _defining_module(obj, where)
        where = obj.__name__
    return where if _in_package(where) else None


def _resolve(imports: list[list]) -> set[str]:
    """The package modules that a record's imports lead to, traced through
    re-exports to the modules that define the names read."""
    found: set[str] = set()
    for use in imports:
        if use[0] == "module":
            found |= {m for m in (_through_chain(use[1], chain) for chain in use[2]) if m}
            continue
        _, source, name, chains = use
        if name == "*":
            found.add(source)
            continue
        module = _module(source)
        obj = getattr(module, name) if hasattr(module, name) else importlib.import_module(f"{source}.{name}")
        target = _defining_module(obj, source)
        if target and isinstance(obj, types.ModuleType):
            found |= {m for m in (_through_chain(target, chain) for chain in chains) if m}
        elif target:
            found.add(target)
    return found


@functools.lru_cache(maxsize=None)
def _direct(name: str) -> frozenset[str]:
    found = _resolve(_module_record(name)["imports"])
    if name == f"{PACKAGE_NAME}.models":
        # get_model imports the registered model's module by its name
        found |= {row[0] for row in _module(name).REGISTRY.values()}
    if name == ENGINE or name.startswith(ENGINE + "."):
        # the engine is assembled from its files' text (codegen reads them)
        found |= _engine_modules()
    found.discard(name)
    return frozenset(found)


ENGINE = f"{PACKAGE_NAME}.engine"


@functools.lru_cache(maxsize=1)
def _engine_modules() -> frozenset[str]:
    folder = Path(_module(ENGINE).__file__).parent
    return frozenset(f"{ENGINE}.{p.stem}" for p in folder.glob("*.py") if p.stem != "__init__") | {ENGINE}


def closure(roots) -> list[str]:
    """``roots`` and every package module they depend on, sorted."""
    seen, todo = set(), list(roots)
    while todo:
        name = todo.pop()
        if name in seen or not _in_package(name):
            continue
        seen.add(name)
        todo += _direct(name)
    return sorted(seen)


def key_of(roots, *extra: str) -> str:
    """A hash of the code of ``roots`` and their dependencies, and of ``extra`` texts."""
    h = hashlib.sha256()
    for name in closure(roots):
        h.update(name.encode() + b"\0" + module_hash(name).encode())
    for text in extra:
        h.update(b"\0" + text.encode())
    return h.hexdigest()[:16]


def roots_of_source(source: str) -> set[str]:
    """The package modules that a piece of code (a guide page's examples,
    a docs function) uses."""
    return _resolve(_record(source, PACKAGE_NAME)["imports"])
