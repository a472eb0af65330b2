"""Bind a model to the engine: one generated module per model, cached on disk.

The model's functions (their source, via :func:`inspect.getsource`), C
callbacks that dispatch over modes and events (``numba.cfunc`` with the
signatures of :mod:`locomotor.engine.callbacks`) and the mode tables are
written into one file whose name hashes everything it depends on (plus the
numba and Python versions), then imported; everything in it has
``cache=True``.  The engine (:mod:`locomotor.engine.kernel`) is copied the
same way and compiled once for all models; it reaches a model through the
callback addresses in ``TABLES``.  Files are written once, atomically,
because numba judges staleness by mtime and does not follow edits of callees
in other files (docs/performance-log.md has the measurements).
"""
from __future__ import annotations

import ast
import builtins
import dataclasses
import hashlib
import importlib.util
import inspect
import os
import re
import sys
import textwrap
import time
from pathlib import Path
from types import ModuleType
from typing import Callable, Mapping

import numba
import numpy as np

from ..model import Helper, Model, ModelError, StateLayout
from .batch import batch_source
from .layout import CALLBACK_ORDER, TARGET_OBSERVER, TARGET_TERMINAL
from . import cache, notice
from .specialised import (
    MAX_SPECIALISED_DIM, closed_form_scan_source, closed_form_turn_source,
    callback_source, dense_source, dense_threshold_source, dispatch_chain, dispatch_source, scan_source,
    step_source, turn_source,
)
from .specialised import enabled as specialisation_enabled
from .specialised import environ_value
from .unrolled import steppers_source

_ENGINE_DIR = Path(__file__).resolve().parent
# what the engine's compiled code depends on (specialised.py is not: what it
# writes is part of each model's own generated source, which is hashed too)
_ENGINE_SOURCES = "".join(
    (_ENGINE_DIR / f).read_text()
    for f in ("kernel.py", "callbacks.py", "crossing.py", "layout.py", "status.py", "tableaus.py", "unrolled.py",
              "batch.py")
)

_loaded: dict[str, ModuleType] = {}

# names the generated module uses for itself (imports and the callbacks'
# arguments and locals); a model function of that name would be shadowed
_RESERVED = frozenset(
    "math np numba carray cfunc njit mode t h k i sec tau x xe xn dx z s p W "
    "xp xep xnp dxp zp sp pp Wp ncols atol rtol t_entry n_samples".split()
)


def cache_dir() -> Path:
    """Where generated modules and numba's cache live (``LOCOMOTOR_CACHE_DIR``
    overrides ``~/.cache/locomotor``; without a home folder, this user's
    private folder of :mod:`locomotor.engine.cache`).  A folder that cannot
    be written is replaced by that private one when modules are loaded."""
    root = os.environ.get("LOCOMOTOR_CACHE_DIR")
    if root:
        base = Path(root)
    else:
        try:
            base = Path.home() / ".cache" / "locomotor"
        except (RuntimeError, KeyError):
            base = cache.private_root()
    return base / f"numba-{numba.__version__}"


def _function_source(fn: Callable, role: str) -> str:
    if not callable(fn) or getattr(fn, "__name__", "<lambda>") == "<lambda>":
        raise ModelError(f"{role}: needs a named plain function (def), got {fn!r}")
    if hasattr(fn, "py_func"):  # an njit dispatcher: take the Python function
        fn = fn.py_func
    try:
        src = inspect.getsource(fn)
    except (OSError, TypeError) as exc:
        raise ModelError(
            f"{role}: cannot read the source of {fn.__name__!r} ({exc}); define model "
            "functions with def in a file or notebook cell"
        ) from None
    src = textwrap.dedent(src)
    lines = src.splitlines()
    while lines and lines[0].lstrip().startswith("@"):
        lines.pop(0)
    return "\n".join(lines) + "\n"


# the names the generated module defines for itself: a model function that
# reads a global of one of these names would silently get the generated value
GENERATED_NAMES = frozenset(
    "NX NP NZ NS MODE_DIM N_EVENTS EV_DIRECTION EV_TARGET EV_HAS_WHEN HAS_CLOSED_FORM NMAX MAXEV "
    "SPECIALISED CALLBACKS TABLES SEC_DIM SIG carray cfunc njit ModelTables RATE_STEP".split()
)
_AVAILABLE = frozenset(("math", "np")) | frozenset(dir(builtins))


def _bind_parameter_names(src: str, names: tuple[str, ...], role: str, model_name: str) -> str:
    """``p.name`` -> ``p[i]`` in a model function's source, i the name's
    entry in the model's parameter vector (Drake's named parameter
    accessors, generated: no runtime cost, the same arithmetic)."""
    if "p." not in src:
        return src
    tree = ast.parse(src)
    fdef = tree.body[0]
    if "p" not in [a.arg for a in fdef.args.args]:
        return src
    index = {n: i for i, n in enumerate(names)}
    changed = False

    class Bind(ast.NodeTransformer):
        def visit_Attribute(self, node):
            nonlocal changed
            self.generic_visit(node)
            if isinstance(node.value, ast.Name) and node.value.id == "p":
                if node.attr not in index:
                    raise ModelError(
                        f"{role}: {fdef.name}() reads p.{node.attr}, but model {model_name!r} has no "
                        f"parameter {node.attr!r}; parameters: {', '.join(names) or '(none)'}"
                    )
                changed = True
                return ast.copy_location(
                    ast.Subscript(value=ast.Name("p", ast.Load()), slice=ast.Constant(index[node.attr]),
                                  ctx=node.ctx), node)
            return node

    tree = Bind().visit(tree)
    if not changed:
        return src
    return ast.unparse(ast.fix_missing_locations(tree)) + "\n"


def _line_starts(raw: bytes) -> list[int]:
    starts = [0]
    for i, b in enumerate(raw):
        if b == 0x0A:
            starts.append(i + 1)
    return starts


def _splice(src: str, edits: list[tuple[ast.AST, str]]) -> str:
    """``src`` with each node's text replaced (the nodes do not overlap);
    everything else, comments and layout included, kept as written."""
    raw = src.encode()
    starts = _line_starts(raw)
    spans = sorted(((starts[n.lineno - 1] + n.col_offset, starts[n.end_lineno - 1] + n.end_col_offset, text)
                    for n, text in edits), reverse=True)
    for a, b, text in spans:
        raw = raw[:a] + text.encode() + raw[b:]
    return raw.decode()


def _family_index(first: int, stride: int, count: int, index: ast.AST, src: str, where: str) -> str:
    """The subscript ``first + stride * index`` of a family's entry, written
    as a hand-indexed model writes it (``19 + 2 * i``; a literal folded)."""
    if isinstance(index, ast.Slice):
        raise ModelError(f"{where}: a family takes one index, not a slice")
    text = ast.get_source_segment(src, index)
    try:
        k = ast.literal_eval(index)
    except ValueError:
        k = None
    if k is not None:
        if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k < count:
            raise ModelError(f"{where}: index {text} is out of range; allowed: integers in [0, {count - 1}]")
        return str(first + stride * k)
    if not isinstance(index, (ast.Name, ast.Call, ast.Attribute, ast.Subscript)):
        text = f"({text})"
    scaled = text if stride == 1 else f"{stride} * {text}"
    return scaled if first == 0 else f"{first} + {scaled}"


def _bind_state_names(src: str, layouts: dict[str, StateLayout], role: str) -> str:
    """``x.name`` -> ``x[i]`` and ``x.family[e]`` -> ``x[first + stride * e]``
    for each argument of ``layouts`` (argument name -> the layout of the
    mode it holds), spliced into the source as written, so that a function
    converted from positional subscripts compiles from the very text it had."""
    if not layouts or not any(f"{a}." in src for a in layouts):
        return src
    fname = ast.parse(src).body[0].name

    def where(arg, attr):
        return f"{role}: {fname}() reads {arg}.{attr}"

    def bound(node):
        return (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in layouts)

    # first the states (those inside a family's index too), then the families
    tree = ast.parse(src)
    family_values = {id(n.value) for n in ast.walk(tree) if isinstance(n, ast.Subscript) and bound(n.value)}
    edits = []
    for node in ast.walk(tree):
        if not bound(node):
            continue
        arg, attr, layout = node.value.id, node.attr, layouts[node.value.id]
        if attr in layout.index:
            edits.append((node, f"{arg}[{layout.index[attr]}]"))
        elif attr in layout.families:
            if id(node) not in family_values:
                n = layout.families[attr][2]
                raise ModelError(f"{where(arg, attr)}, a family of {n} states of mode {layout.mode!r}; "
                                 f"index it: {arg}.{attr}[i], i in [0, {n - 1}]")
        else:
            raise ModelError(f"{where(arg, attr)}, but mode {layout.mode!r} has no state {attr!r}; "
                             f"states: {layout.describe()}")
    src = _splice(src, edits)
    tree = ast.parse(src)
    edits = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Subscript) and bound(node.value):
            arg, attr = node.value.value.id, node.value.attr
            first, stride, count = layouts[arg].families[attr]
            index = _family_index(first, stride, count, node.slice, src, where(arg, attr))
            edits.append((node, f"{arg}[{index}]"))
    return _splice(src, edits)


def _argument_names(src: str) -> list[str]:
    return [a.arg for a in ast.parse(src).body[0].args.args]


def _literal(value) -> str:
    """An event argument as a literal of the generated call."""
    return repr(int(value)) if isinstance(value, (int, np.integer)) else repr(float(value))


def _free_names(src: str) -> tuple[str, set[str]]:
    """(function name, the global names it reads) of a function's source."""
    fdef = ast.parse(src).body[0]
    local = {a.arg for a in fdef.args.args}
    loads = set()
    for node in ast.walk(fdef):
        if isinstance(node, ast.Name):
            if isinstance(node.ctx, ast.Load):
                loads.add(node.id)
            else:
                local.add(node.id)
    return fdef.name, loads - local


class _Collector:
    """Gathers the distinct functions a model uses, in a stable order."""

    def __init__(self, model: Model | None = None) -> None:
        self.sources: dict[str, str] = {}
        self.objects: dict[str, Callable] = {}
        self.roles: dict[str, str] = {}
        self.model = model

    def add(self, fn: Callable, role: str, states: dict[int | str, StateLayout] | None = None) -> str:
        """Add ``fn`` (its source with states and parameters bound by name);
        ``states``: the layout of each state argument, by position in the
        role's signature or (helpers) by argument name."""
        name = fn.__name__
        known = name in self.objects
        if known and self.objects[name] is not fn and _function_source(self.objects[name], role) != _function_source(fn, role):
            raise ModelError(
                f"{role}: two different functions are both named {name!r}; rename one"
            )
        if not known and (not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name)
                          or name.startswith(("model_", "section_", "_")) or name in _RESERVED
                          or name in GENERATED_NAMES):
            raise ModelError(f"{role}: function name {name!r} is reserved or invalid")
        src = _function_source(fn, role)
        args = _argument_names(src)
        layouts = {}
        for key, layout in (states or {}).items():
            if isinstance(key, int):
                if key < len(args):
                    layouts[args[key]] = layout
            elif key in args:
                layouts[key] = layout
            else:
                raise ModelError(f"{role}: {name}() has no argument {key!r} to give the states of mode "
                                 f"{layout.mode!r}; arguments: {', '.join(args)}")
        src = _bind_state_names(src, layouts, role)
        if self.model is not None:
            src = _bind_parameter_names(src, self.model.bound_names, role, self.model.name)
        if known:
            if src != self.sources[name]:
                raise ModelError(
                    f"{role}: {name}() is also the {self.roles[name]}, where its state arguments have "
                    "another mode's layout (or none); give each use its own function"
                )
            return name
        self.objects[name] = fn
        self.roles[name] = role
        self.sources[name] = src
        return name

    def check_globals(self, constants) -> None:
        """Every global a model function reads is one the generated module
        provides as documented (math, np, builtins, the model's functions and
        constants), and none is a name the module uses for itself."""
        known = _AVAILABLE | set(self.sources) | set(constants)
        for name in constants:
            if name in GENERATED_NAMES or name in self.sources or name.startswith(("_", "model_")):
                raise ModelError(f"constant {name!r} clashes with a name of the generated module "
                                 "or a model function; rename it")
        for fname, src in self.sources.items():
            _, free = _free_names(src)
            for g in sorted(free):
                if g in GENERATED_NAMES:
                    raise ModelError(
                        f"{self.roles[fname]}: {fname}() reads the global {g!r}, a name the generated "
                        "module uses for itself, so the compiled code would not see your value; "
                        "rename it and list it in the model's constants"
                    )
                if g not in known:
                    raise ModelError(
                        f"{self.roles[fname]}: {fname}() reads the global {g!r}, which the generated "
                        "module does not have; list it in the model's helpers (a function) or "
                        "constants (a number)"
                    )

    def name_of(self, fn: Callable) -> str:
        """The name of a function already added."""
        assert self.objects.get(fn.__name__) is not None
        return fn.__name__


def debug_enabled() -> bool:
    """True when ``LOCOMOTOR_DEBUG=1``: every output a model function is given
    is filled with NaN before the call, and the engine passes parameters
    followed by NaN, so an entry a function forgets to write, or a parameter
    read past the model's own, turns the run ``nonfinite`` instead of
    running on garbage.  Off by default: it costs a few stores per call and
    disables the models' own compiled stages."""
    return environ_value("LOCOMOTOR_DEBUG", "0").strip().lower() in ("1", "true", "yes", "on")


@dataclasses.dataclass
class _ModelCode:
    """What a model's generated module is made of, collected before any of
    it is written: the dispatch branches of each callback as (mode or
    section, body lines) pairs for :func:`dispatch_chain`, the tables, and
    the event wrappers of the specialised stages."""

    flow: list = dataclasses.field(default_factory=list)
    threshold: list = dataclasses.field(default_factory=list)
    when: list = dataclasses.field(default_factory=list)
    reset: list = dataclasses.field(default_factory=list)
    closed_form: list = dataclasses.field(default_factory=list)
    closed_form_step: list = dataclasses.field(default_factory=list)
    lift: list = dataclasses.field(default_factory=list)
    reduce: list = dataclasses.field(default_factory=list)
    directions: list = dataclasses.field(default_factory=list)
    targets: list = dataclasses.field(default_factory=list)
    has_when: list = dataclasses.field(default_factory=list)
    has_closed_form: list = dataclasses.field(default_factory=list)
    event_wrappers: list = dataclasses.field(default_factory=list)


def _collect_helpers(model: Model, col: _Collector) -> None:
    for h in model.helpers:
        if isinstance(h, Helper):
            col.add(h.fn, f"model {model.name!r} helper",
                    {arg: model.mode(mode).layout for arg, mode in h.states.items()})
        else:
            col.add(h, f"model {model.name!r} helper")


def _event_target(model: Model, ev) -> int:
    if ev.terminal is not None:
        return TARGET_TERMINAL
    return TARGET_OBSERVER if ev.target is None else model.mode_index(ev.target)


def _collect_events(model: Model, col: _Collector, code: _ModelCode, i: int, specialise: bool) -> None:
    """Mode ``i``'s events: their dispatch branches over k and their rows of
    the tables (padded to the model's most events)."""
    m = model.modes[i]
    own = m.layout
    thresholds, whens, resets = [], [], []
    for k, ev in enumerate(m.events):
        role = f"event {ev.name!r} of mode {m.name!r}"
        extra = "".join(f", {_literal(a)}" for a in ev.args)
        tname = col.add(ev.threshold, role + " threshold", {0: own, 1: own})
        thresholds.append((k, [f"return float({tname}(x, xe, tau, p{extra}))"]))
        if ev.args and specialise and m.dim <= MAX_SPECIALISED_DIM:
            # the mode's own stages call thresholds as h(x, xe, tau, p)
            code.event_wrappers.append(f"@njit(cache=True)\ndef _threshold_m{i}_e{k}(x, xe, tau, p):\n"
                                       f"    return {tname}(x, xe, tau, p{extra})\n\n\n")
        if ev.when is not None:
            wname = col.add(ev.when, role + " condition", {0: own, 1: own})
            whens.append((k, [f"return int({wname}(x, xe, tau, p{extra}))"]))
        if ev.reset is not None:
            target = model.mode(ev.target).layout if ev.target is not None else own
            rname = col.add(ev.reset, role + " transition map", {0: own, 2: target})
            resets.append((k, [f"{rname}(x, p, xn{extra})", "return"]))
    pad = model.max_events - len(m.events)
    code.directions.append([ev.direction for ev in m.events] + [0] * pad)
    code.targets.append([_event_target(model, ev) for ev in m.events] + [TARGET_OBSERVER] * pad)
    code.has_when.append([ev.when is not None for ev in m.events] + [False] * pad)
    for branches, chain in ((code.threshold, thresholds), (code.when, whens), (code.reset, resets)):
        if chain:
            branches.append((i, dispatch_chain("k", chain)))


def _collect(model: Model, col: _Collector, specialise: bool) -> _ModelCode:
    """Every model function into ``col`` and every branch and table entry
    into a :class:`_ModelCode`."""
    _collect_helpers(model, col)
    code = _ModelCode()
    for i, m in enumerate(model.modes):
        own = m.layout
        fname = col.add(m.flow, f"mode {m.name!r} flow", {1: own, 3: own})
        code.flow.append((i, [f"{fname}(t, x, p, dx)"]))
        _collect_events(model, col, code, i, specialise)
        code.has_closed_form.append(m.closed_form is not None)
        if m.closed_form is not None:
            cname = col.add(m.closed_form, f"mode {m.name!r} closed form", {1: own, 3: own})
            sname = col.add(m.closed_form_step, f"mode {m.name!r} closed-form step", {0: own})
            code.closed_form.append((i, [f"{cname}(tau, xe, p, x)"]))
            code.closed_form_step.append((i, [f"return float({sname}(xe, p))"]))
    for j, sec in enumerate(model.sections):
        start_mode = model.section_start_mode(sec)
        lname = col.add(sec.lift, f"section {sec.name!r} lift", {3: start_mode.layout})
        rname = col.add(sec.reduce, f"section {sec.name!r} reduce", {0: start_mode.layout})
        code.lift.append((j, [f"{lname}(z, p, s, x)", f"return {model.mode_index(start_mode.name)}"]))
        code.reduce.append((j, [f"{rname}(x, p, s, z)"]))
    col.check_globals(model.constants)
    return code


def _header_source(model: Model) -> str:
    dims = [m.dim for m in model.modes]
    nmax = max(dims)
    nx = nmax + nmax * nmax
    npar = max(1, len(model.bound_names))
    nz = max([1] + [sec.dim for sec in model.sections])
    ns = max([1] + [len(sec.fixed) for sec in model.sections])
    return (
        f"# Generated by locomotor.engine.codegen for model {model.name!r}. Do not edit:\n"
        "# the file name hashes its content, a changed model gets a new file.\n"
        "import math\n\nimport numpy as np\nfrom numba import carray, cfunc, njit\n\n"
        "from locomotor.engine.callbacks import CALLBACK_SIGNATURES as SIG\n"
        "from locomotor.engine.crossing import RATE_STEP\n"
        "from locomotor.engine.crossing import cubic as _cubic, rule as _crossing_rule, side as _side\n"
        "from locomotor.engine.crossing import turn_is_clear as _turn_is_clear, turn_toward_zero as _turn_toward_zero\n"
        "from locomotor.engine.layout import ModelTables\n\n"
        f"NX = {nx}\nNP = {npar}\nNZ = {nz}\nNS = {ns}\n"
        + "".join(f"{name} = {float(value)!r}\n" for name, value in model.constants.items())
        + "\n"
    )


def _tables_source(model: Model, code: _ModelCode, debug: bool) -> str:
    modes = model.modes
    n_modes, maxev = len(modes), model.max_events
    dims = [m.dim for m in modes]
    return (
        f"MODE_DIM = np.array({dims!r}, dtype=np.int64)\n"
        f"N_EVENTS = np.array({[len(m.events) for m in modes]!r}, dtype=np.int64)\n"
        f"EV_DIRECTION = np.array({code.directions!r}, dtype=np.int64).reshape({n_modes}, {maxev})\n"
        f"EV_TARGET = np.array({code.targets!r}, dtype=np.int64).reshape({n_modes}, {maxev})\n"
        f"EV_HAS_WHEN = np.array({[[int(v) for v in r] for r in code.has_when]!r}, dtype=np.int64)"
        f".reshape({n_modes}, {maxev})\n"
        f"HAS_CLOSED_FORM = np.array({[int(v) for v in code.has_closed_form]!r}, dtype=np.int64)\n"
        + (f"SEC_DIM = np.array({[sec.dim for sec in model.sections] or [0]!r}, dtype=np.int64)\n"
           if debug else "")
        + f"NMAX = {max(dims)}\nMAXEV = {maxev}\n\n\n"
    )


def _callbacks_source(code: _ModelCode, debug: bool) -> str:
    """The model's C callbacks, one dispatch over modes (or sections) each."""
    def callback(role, args, views, branches, fallback, output=None, var="mode"):
        # only the entries the caller's buffer surely has: the views are
        # longer than some of the buffers behind them
        fill = (f"    for i in range({output[1]}):\n        {output[0]}[i] = np.nan\n"
                if debug and output else "")
        return callback_source(role, args, views, dispatch_chain(var, branches), fallback, fill)

    xp_view = "    x = carray(xp, NX)\n    p = carray(pp, NP)\n"
    thr_view = "    x = carray(xp, NX)\n    xe = carray(xep, NX)\n    p = carray(pp, NP)\n"
    cf_view = "    xe = carray(xep, NX)\n    p = carray(pp, NP)\n"
    sec_view = "    z = carray(zp, NZ)\n    p = carray(pp, NP)\n    s = carray(sp, NS)\n    x = carray(xp, NX)\n"
    return "".join([
        callback("flow", "mode, t, xp, pp, dxp", xp_view + "    dx = carray(dxp, NX)\n", code.flow, ["return"],
                 ("dx", "MODE_DIM[mode]")),
        callback("threshold", "mode, k, xp, xep, tau, pp", thr_view, code.threshold, ["return 0.0"]),
        callback("when", "mode, k, xp, xep, tau, pp", thr_view, code.when, ["return 1"]),
        callback("reset", "mode, k, xp, pp, xnp", xp_view + "    xn = carray(xnp, NX)\n", code.reset,
                 ["for i in range(MODE_DIM[mode]):", "    xn[i] = x[i]"], ("xn", "NMAX")),
        callback("closed_form", "mode, tau, xep, pp, xp", cf_view + "    x = carray(xp, NX)\n", code.closed_form,
                 ["return"], ("x", "MODE_DIM[mode]")),
        callback("closed_form_step", "mode, xep, pp", cf_view, code.closed_form_step, ["return 1.0"]),
        callback("lift", "sec, zp, pp, sp, xp", sec_view, code.lift, ["return -1"], ("x", "NMAX"), var="sec"),
        callback("reduce", "sec, xp, pp, sp, zp", sec_view, code.reduce, ["return"], ("z", "SEC_DIM[sec]"),
                 var="sec"),
    ])


def _specialised_source(model: Model, col: _Collector, specialised: list[int]) -> str:
    """Each specialised mode's own stages (specialised.py), then their dispatch."""
    modes = model.modes
    closed = [i for i in specialised if modes[i].closed_form is not None]
    parts = []
    for i in specialised:
        m = modes[i]
        thresholds = [f"_threshold_m{i}_e{k}" if ev.args else col.name_of(ev.threshold)
                      for k, ev in enumerate(m.events)]
        directions = [int(ev.direction) for ev in m.events]
        parts.append(step_source(i, col.name_of(m.flow), m.dim))
        parts.append(dense_source(i, col.name_of(m.flow), m.dim))
        parts.append(turn_source(i, m.dim, thresholds))
        parts.append(dense_threshold_source(i, m.dim, thresholds))
        parts.append(scan_source(i, m.dim, thresholds, directions))
        if i in closed:
            parts.append(closed_form_turn_source(i, col.name_of(m.closed_form), thresholds))
            parts.append(closed_form_scan_source(i, col.name_of(m.closed_form), thresholds, directions))
    parts.append(dispatch_source(specialised, closed))
    return "".join(parts)


def generate_source(model: Model, specialise: bool = True, debug: bool = False) -> str:
    """The complete source of the model's compiled module; with
    ``specialise``, small modes get their own DOP853 stages (specialised.py);
    with ``debug``, outputs are filled with NaN before each call (debug_enabled)."""
    col = _Collector(model)
    code = _collect(model, col, specialise)
    specialised = [i for i, m in enumerate(model.modes) if specialise and m.dim <= MAX_SPECIALISED_DIM]
    return "".join([
        _header_source(model),
        "".join("@njit(cache=True)\n" + src + "\n\n" for src in col.sources.values()),
        "".join(code.event_wrappers),
        _tables_source(model, code, debug),
        _callbacks_source(code, debug),
        _specialised_source(model, col, specialised),
        f"SPECIALISED = np.array({[int(i in specialised) for i in range(len(model.modes))]!r}, dtype=np.int64)\n"
        "CALLBACKS = np.array([\n"
        + "".join(f"    model_{name}.address,\n" for name in CALLBACK_ORDER)
        + "], dtype=np.int64)\n"
        "TABLES = ModelTables(CALLBACKS, MODE_DIM, N_EVENTS, EV_DIRECTION, EV_TARGET, EV_HAS_WHEN,\n"
        "                     HAS_CLOSED_FORM, NMAX, MAXEV, SPECIALISED)\n",
    ])


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_").lower() or "model"


def _digest(source: str) -> str:
    return hashlib.sha256(
        "\0".join([source, _ENGINE_SOURCES, numba.__version__, sys.version]).encode()
    ).hexdigest()[:20]


def _load(name: str, source: str, what: str | None = None) -> ModuleType:
    """Write ``source`` once under a content-hashed name and import it (the
    cache's rules: :mod:`locomotor.engine.cache`); a compile on the way is
    announced on stderr as ``what`` (:mod:`locomotor.engine.notice`; by
    default, what the module's name says)."""
    digest = _digest(source)
    if digest in _loaded:
        return _loaded[digest]
    stem = f"{_slug(name)}_{digest}"
    for attempt in (1, 2):
        path = cache.prepare_entry(cache_dir(), stem, source)
        spec = importlib.util.spec_from_file_location(f"locomotor_generated_{stem}", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        try:
            notice.install(cache_dir)
            with notice.announce(what or notice.describe_module(spec.name)):
                spec.loader.exec_module(module)
            break
        except numba.core.errors.TypingError as exc:
            sys.modules.pop(spec.name, None)
            missing = re.search(r"NameError: name '(\w+)' is not defined", str(exc))
            if missing:
                raise ModelError(
                    f"model {name!r}: a model function uses {missing.group(1)!r}, which the generated "
                    "module does not have; list it in the model's helpers (a function) or constants"
                ) from None
            raise ModelError(f"model {name!r} does not compile with numba ({path}):\n{exc}") from None
        except Exception as exc:
            # what numba read back from the cache was unusable: rebuild once
            sys.modules.pop(spec.name, None)
            if attempt == 2 and isinstance(exc, numba.core.errors.NumbaError):
                raise ModelError(f"model {name!r} does not compile with numba ({path}):\n{exc}") from None
            if attempt == 2:
                raise cache.CacheError(
                    f"the compiled-code cache entry {path} fails to load even after a rebuild "
                    f"({type(exc).__name__}: {exc}); delete {path.parent} and retry"
                ) from exc
            cache.discard_entry(path.parent, stem)
    cache.fix_modes(path.parent, stem)
    _loaded[digest] = module
    return module


def engine_module() -> ModuleType:
    """The compiled engine, shared by all models."""
    notice.install(cache_dir)  # its entry points compile on their first call, each announced
    return _load("engine", (_ENGINE_DIR / "kernel.py").read_text() + "\n\n" + steppers_source()
                 + "\n\n" + batch_source(), "the engine")


# Fields the generated module never reads: Python-side validation, drawing,
# defaults and text.  Every other field (a new one too) is part of a model's
# structure, so leaving one out here can only cost a regeneration.
_PYTHON_ONLY = {
    "Model": {"x0", "presets", "initial_conditions", "doc", "no_gait_reason", "symmetric_orbit", "drawing"},
    "Section": {"check", "check_fixed", "doc", "warm_up"},
    "Mode": {"doc", "symmetry"},
    "Event": {"doc"},
    "Param": {"default", "unit", "low", "high", "closed", "doc"},
}


def _frozen(value):
    """``value`` as a hashable tree: dataclasses by the fields the generator
    reads, mappings by their sorted items (``derived`` parameters by name:
    they are computed in Python), sequences as tuples; functions stay
    themselves (by identity: a redefined function is a new key).  TypeError
    where some leaf cannot be hashed."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        skip = _PYTHON_ONLY.get(type(value).__name__, ())
        return (type(value), tuple(
            (f.name, tuple(getattr(value, f.name)) if f.name == "derived" else _frozen(getattr(value, f.name)))
            for f in dataclasses.fields(value) if f.name not in skip))
    if isinstance(value, Mapping):
        return tuple(sorted(((k, _frozen(v)) for k, v in value.items()), key=lambda kv: repr(kv[0])))
    if isinstance(value, (tuple, list)):
        return tuple(_frozen(v) for v in value)
    hash(value)
    return value


# structure (as _frozen makes it) -> a small token: dict look-ups by token
# cost nothing, while hashing a hexapod's whole tree again would not
_structure_tokens: dict[tuple, int] = {}


def structure_key(model: Model) -> int | None:
    """A token equal for models that generate the same module: equal in
    every declared field (parameter *values* are never part of a Model, so
    all parameter sets of one model share it), or None where a field cannot
    be hashed (such a model is generated afresh each time).  Kept on the
    model object, so it is computed once per model."""
    try:
        return model.__dict__["_structure_key"]
    except KeyError:
        pass
    try:
        token = _structure_tokens.setdefault(_frozen(model), len(_structure_tokens))
    except TypeError:
        token = None
    object.__setattr__(model, "_structure_key", token)
    return token


# (structure token, specialise, debug) -> module: the generated source
# depends only on the model's structure, so a new parameter set, options or
# section constants never generate or hash the source again
_modules: dict[tuple, ModuleType] = {}


def background_enabled() -> bool:
    """False when ``LOCOMOTOR_BACKGROUND_COMPILE=0``: a model's own stages
    then compile in the process that asks for them, which waits (the test
    suite does that, so that its default-path tests run the own stages)."""
    return os.environ.get("LOCOMOTOR_BACKGROUND_COMPILE", "1").strip().lower() not in ("0", "false", "no", "off")


def entry_compiled(path: Path) -> bool:
    """Whether numba's cache holds every callback of the generated module
    at ``path`` (importing it then loads them and compiles nothing): the
    callbacks are compiled at import, the functions they call into them."""
    folder = cache.numba_cache_path(path)
    stem = path.stem
    return all(any(folder.glob(f"{stem}.model_{name}-*.nbi")) for name in CALLBACK_ORDER)


# A background compile whose lock is older than this is taken to have died
# (the hexapod's own stages take minutes on a loaded machine, not hours).
_STALE_LOCK_S = 3600.0


def _start_background(path: Path, what: str) -> bool:
    """Compile the generated module at ``path`` in a background process,
    unless one is at it already or failed on it before; True if one runs."""
    lock = path.with_suffix(".compiling")
    if lock.with_suffix(".failed").exists():
        return False
    try:
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, cache.FILE_MODE)
    except FileExistsError:
        try:
            if time.time() - lock.stat().st_mtime < _STALE_LOCK_S:
                return True
            lock.unlink()
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, cache.FILE_MODE)
        except OSError:
            return True  # another process took it over
    except OSError:
        return False  # a folder we cannot write: no tier, the generic path stays
    import subprocess

    package_parent = str(Path(__file__).resolve().parents[2])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [package_parent] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    try:
        proc = subprocess.Popen([sys.executable, "-m", "locomotor.engine.background", str(path), str(lock)],
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                env=env, start_new_session=True)
    except OSError:
        os.close(fd)
        lock.unlink()
        return False
    os.write(fd, f"{proc.pid}\n".encode())
    os.close(fd)
    notice.say(f"compiling {what} in a background process (once: the compiled code is cached in "
               f"{path.parent}); until it is done, runs take the generic path, which gives the same bits")
    return True


# model structure memo -> the own-stages module file compiling in the
# background while the generic module serves (see compiled_module)
_pending: dict[tuple, Path] = {}


def pending(model: Model) -> Path | None:
    """The file of ``model``'s own-stages module while it compiles in the
    background (its runs take the generic path meanwhile), else None."""
    key = structure_key(model)
    return None if key is None else _pending.get((key, True, False))


def forget_pending(model: Model) -> None:
    """The background compile of ``model``'s own stages is over (done or
    failed): the next :func:`compiled_module` looks at the cache afresh."""
    key = structure_key(model)
    if key is not None:
        _pending.pop((key, True, False), None)


def compiled_module(model: Model, specialise: bool | None = None, debug: bool | None = None) -> ModuleType:
    """The generated, imported module of ``model``'s callbacks and tables
    (``specialise=None``: unless ``LOCOMOTOR_SPECIALISE=0``; ``debug=None``:
    ``LOCOMOTOR_DEBUG``; a debug module has no own stages).  Generated once
    per model structure and process (:func:`structure_key`).

    Two tiers: when the model's own stages (the specialised module) are
    not in the cache yet, they compile in a background process
    (:mod:`locomotor.engine.background`) and the generic module, seconds
    to compile where the own stages take tens of seconds to minutes,
    answers meanwhile: the same arithmetic, so the same bits
    (tests/test_compile_tiers.py).  A later call, or a later process,
    takes the own stages once they are cached (:func:`pending`).
    ``LOCOMOTOR_BACKGROUND_COMPILE=0`` compiles them here instead."""
    if debug is None:
        debug = debug_enabled()
    if specialise is None:
        specialise = specialisation_enabled()
    key = structure_key(model)
    memo = None if key is None else (key, bool(specialise), bool(debug))
    if memo is not None and memo in _modules:
        return _modules[memo]
    own = specialise and not debug
    source = generate_source(model, own, debug)
    has_own = any(m.dim <= MAX_SPECIALISED_DIM for m in model.modes)
    what = f"model {model.name!r}" + (" with its own DOP853 stages" if own and has_own else "")
    if own and has_own and memo is not None and background_enabled() and _digest(source) not in _loaded:
        stem = f"{_slug('model_' + model.name)}_{_digest(source)}"
        path = cache.prepare_entry(cache_dir(), stem, source)
        if not entry_compiled(path) and _start_background(path, f"model {model.name!r}'s own DOP853 stages"):
            _pending[memo] = path
            return compiled_module(model, False, debug)
        _pending.pop(memo, None)
    module = _load(f"model_{model.name}", source, what)
    if memo is not None:
        _modules[memo] = module
    return module
