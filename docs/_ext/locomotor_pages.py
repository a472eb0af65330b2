"""Pages generated from the package at build time: one per registered model,
one per ``reproduce`` entry (the gallery) and the API reference.

Everything is listed from the code (``locomotor.models.REGISTRY``,
``locomotor.reproduce.ENTRIES``, ``locomotor.__all__``), so a new model,
entry or public name appears without editing the docs.  What takes time (a
model's fixed point and figure, an entry's run) is cached under
``docs/_build/cache/<kind>/<name>/<key>/``, the key a hash of the code the
item runs, docstrings and comments left out (``item_key``): a docstring edit
rebuilds only the pages, a code change recomputes the items that run it.

Run as a script (``python docs/_ext/locomotor_pages.py``) it fills the cache
without Sphinx and prints each item's time.
"""
from __future__ import annotations

import functools
import hashlib
import inspect
import json
import math
import os
import re
import shutil
import sys
import tempfile
import time
import traceback
from pathlib import Path

import code_keys

DOCS = Path(__file__).resolve().parent.parent
ROOT = DOCS.parent
PACKAGE = ROOT / "locomotor"
GENERATED = DOCS / "generated"
CACHE = Path(os.environ.get("LOCOMOTOR_DOCS_CACHE", DOCS / "_build" / "cache"))
# A build of part of the site while working on the docs: the models, gallery
# entries and guide pages ("guide/first-gait") named here, comma-separated;
# the others are left out (models, gallery) or shown without their outputs
# (guide).  Unset: everything.
code_keys.STORE = CACHE / "code-keys.json"
SUBSET = {s.strip() for s in os.environ.get("LOCOMOTOR_DOCS_SUBSET", "").split(",") if s.strip()}


def in_subset(name: str) -> bool:
    return not SUBSET or name in SUBSET


# -- the cache key ------------------------------------------------------------
_without_docstrings = code_keys.without_docstrings


def item_key(kind: str, name: str) -> str:
    """The cache key of a model page's or gallery entry's computed part: the
    code it runs (the package modules it depends on, ``code_keys``, and the
    source of the functions here that compute it), so that editing one
    reproduction recomputes its entry only and a docstring edit recomputes
    nothing.  (A guide page's key: ``guide_outputs._run_key``.)"""
    if kind == "models":
        from locomotor.models import REGISTRY

        fns, roots = (_diagram, _model_record), {REGISTRY[name][0]}
        extra = [repr(REGISTRY[name])]
    else:
        from locomotor.reproduce import ENTRIES

        entry = ENTRIES[name]
        fns, roots = (_entry_record,), {entry.target.split(":")[0], "locomotor.reproduce"}
        # a report read by name at run time (reproduce._lazy_report) is in the closure's cells
        for cell in getattr(entry.report, "__closure__", None) or ():
            if isinstance(cell.cell_contents, str) and ":" in cell.cell_contents:
                roots.add(cell.cell_contents.split(":")[0])
        if entry.report is not None:
            roots.add(entry.report.__module__)
        extra = [entry.target, repr(REDUCED.get(name))]
    sources = [_source_of(fn) for fn in fns]
    for source in sources:
        roots |= code_keys.roots_of_source(source)
    return code_keys.key_of(roots, *sources, *extra)


@functools.lru_cache(maxsize=None)
def _source_of(fn) -> str:
    return inspect.getsource(fn)


def _cached(kind: str, name: str, key: str, compute) -> tuple[dict, Path]:
    """(record, folder) of ``compute(folder)``, computed once per ``key``; a
    record of an older key of the same item is removed when it is replaced.
    A record is written last, so a build killed half way recomputes the item."""
    folder = CACHE / kind / name / key
    record = folder / "record.json"
    if record.is_file():
        return json.loads(record.read_text()), folder
    work = Path(tempfile.mkdtemp(prefix=f"locomotor-docs-{name}-"))
    start = time.perf_counter()
    try:
        result = compute(work)
        result["ok"] = True
    except Exception as exc:  # the page then says what failed; the build warns
        result = {"ok": False, "error": f"{type(exc).__name__}: {exc}",
                  "traceback": traceback.format_exc()}
    result["seconds"] = round(time.perf_counter() - start, 2)
    if folder.parent.exists():
        for older in folder.parent.iterdir():
            shutil.rmtree(older, ignore_errors=True)
    folder.parent.mkdir(parents=True, exist_ok=True)
    shutil.move(str(work), folder)
    if result["ok"]:
        (folder / "record.json").write_text(json.dumps(_clean(result), indent=1))
    return _clean(result), folder


def _clean(o):
    from locomotor.reproduce import _clean as clean

    return clean(o)


# -- models -------------------------------------------------------------------
def _diagram(model, path: Path) -> None:
    """Modes as boxes on a circle, transitions as labelled arrows (self-loops
    as arcs), terminal events as arrows to an end node: an SVG drawn by
    matplotlib, so it renders offline with no graph tool."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch

    matplotlib.rcParams["svg.hashsalt"] = model.name
    modes = [m.name for m in model.modes]
    terminals = [(m.name, e) for m in model.modes for e in m.events if e.kind == "terminal"]
    n = len(modes)
    radius = 0.0 if n == 1 else 1.6
    pos = {name: (radius * math.cos(math.pi / 2 - 2 * math.pi * i / n),
                  radius * math.sin(math.pi / 2 - 2 * math.pi * i / n)) for i, name in enumerate(modes)}
    end = (radius + 1.9, -radius - 1.0)
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    for mode in model.modes:
        x, y = pos[mode.name]
        observers = [e.name for e in mode.events if e.kind == "observer"]
        label = f"{mode.name}\n({mode.dim} states)"
        if observers:
            label += "\nobserves: " + ", ".join(observers)
        ax.text(x, y, label, ha="center", va="center", fontsize=9, zorder=3,
                bbox=dict(boxstyle="round,pad=0.5", fc="#e8f0fb", ec="#2c5aa0"))
    pair_count: dict = {}
    for mode in model.modes:
        for ev in mode.events:
            if ev.kind == "transition":
                a, b = pos[mode.name], pos[ev.target]
                k = pair_count[(mode.name, ev.target)] = pair_count.get((mode.name, ev.target), 0) + 1
                if mode.name == ev.target:
                    loop = 0.55 + 0.25 * (k - 1)
                    # a self-loop leaves the box outwards from the circle's centre
                    ux, uy = (a[0] / radius, a[1] / radius) if radius else (0.0, 1.0)
                    px, py = -uy, ux
                    s = (a[0] + 0.35 * ux + 0.3 * px, a[1] + 0.35 * uy + 0.3 * py)
                    t = (a[0] + 0.35 * ux - 0.3 * px, a[1] + 0.35 * uy - 0.3 * py)
                    arrow = FancyArrowPatch(s, t, connectionstyle=f"arc3,rad={-2.2 - 0.4 * (k - 1)}",
                                            arrowstyle="-|>", mutation_scale=12, color="#2c5aa0")
                    lx, ly = a[0] + (0.35 + loop + 0.2) * ux, a[1] + (0.35 + loop + 0.2) * uy
                else:
                    rad = 0.25 + 0.15 * (k - 1)
                    arrow = FancyArrowPatch(a, b, connectionstyle=f"arc3,rad={rad}", arrowstyle="-|>",
                                            mutation_scale=12, shrinkA=28, shrinkB=28, color="#2c5aa0")
                    mx, my = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2
                    dx, dy = b[0] - a[0], b[1] - a[1]
                    lx, ly = mx + rad * dy * 0.5, my - rad * dx * 0.5
                ax.add_patch(arrow)
                ax.text(lx, ly, ev.name, ha="center", va="center", fontsize=8, color="#1a3a6e",
                        bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.85))
    if terminals:
        # one dashed arrow per mode to a node outside the circle, naming its terminal events
        ax.text(*end, "end of run:\nfell", ha="center", va="center", fontsize=9, zorder=3,
                bbox=dict(boxstyle="round,pad=0.4", fc="#fbe8e8", ec="#a02c2c"))
        by_mode: dict = {}
        for mode_name, ev in terminals:
            by_mode.setdefault(mode_name, []).append(ev.name)
        for mode_name, names in by_mode.items():
            a = pos[mode_name]
            ax.add_patch(FancyArrowPatch(a, end, connectionstyle="arc3,rad=-0.15", arrowstyle="-|>",
                                         mutation_scale=10, shrinkA=30, shrinkB=22, color="#a02c2c",
                                         linestyle="--", alpha=0.8))
            ax.text(0.35 * a[0] + 0.65 * end[0], 0.35 * a[1] + 0.65 * end[1], ", ".join(names), fontsize=7,
                    color="#7a1f1f", ha="center", va="center",
                    bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.85))
    span = max(radius, 0.5) + 1.3
    ax.set_xlim(-span, max(span, end[0] + 0.7))
    ax.set_ylim(min(end[1] - 0.6, -span), span)
    ax.set_aspect("equal")
    ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, format="svg")
    plt.close(fig)


def _model_record(name: str, folder: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")

    import locomotor as lm
    from locomotor.plots import plot_trajectory, pyplot

    model = lm.get_model(name)
    _diagram(model, folder / "modes.svg")
    record: dict = {"model": name}
    if model.no_gait_reason or not model.sections:
        record["no_gait_reason"] = model.no_gait_reason or "the model declares no Poincare section"
        traj = lm.simulate(model, t_end=3.0)
    else:
        rm = lm.ReturnMap(name)
        start = time.perf_counter()
        guess = rm.default_guess()        # a warm-up run for some sections: once
        fp = lm.find_fixed_point(rm, guess)
        record["fixed_point"] = {"section": rm.section.name, "coords": list(rm.coords),
                                 "guess": guess.tolist(), "converged": fp.converged,
                                 "message": fp.message, "z": fp.z.tolist(), "residual": fp.residual,
                                 "iterations": fp.iterations, "period": fp.period,
                                 "fixed": dict(rm.fixed)}
        traj = None
        if fp.converged:
            st = lm.stability(rm, fp.z)
            record["stability"] = {"eigenvalues": [[e.real, e.imag] for e in st.eigenvalues],
                                   "abs_det": st.abs_det, "verdict": st.verdict,
                                   "characteristic_time": st.characteristic_time}
            record["fixed_point_seconds"] = round(time.perf_counter() - start, 2)
            mode, x0 = rm.lift(fp.z)
            traj = lm.simulate(model, x0, mode, rm.params, section=rm.section.name, crossings=2)
        if traj is None:
            traj = lm.simulate(model, t_end=3.0)
    record["trajectory"] = {"outcome": traj.outcome.status, "message": traj.outcome.message,
                            "t_final": traj.t_final, "events": len(traj.events)}
    states = list(dict.fromkeys(s for md in model.modes for s in md.states))[:6]
    axes = plot_trajectory(traj, states=states, dense=600)
    fig = axes[0].figure
    fig.set_size_inches(7.0, 1.4 * len(axes) + 0.6)
    fig.tight_layout()
    fig.savefig(folder / "trajectory.png", dpi=90)
    pyplot().close(fig)
    record["trajectory"]["states_drawn"] = states
    if model.drawing is not None:
        from locomotor.viz import frames, html_player

        # slowed so that a short run (two hops of a few hundredths of a second) plays over 4 s
        duration = float(traj.t[-1] - traj.t[0])
        movie = frames(traj, fps=25, speed=min(1.0, duration / 4.0) if duration > 0 else 1.0)
        (folder / "animation.html").write_text(html_player(movie, element_id=f"lm-player-{name}",
                                                           autoplay=False))
        record["animation"] = {"frames": len(movie), "speed": movie.speed}
    return record


def _handwritten_model_pages() -> dict[str, Path]:
    """docs/models/*.md by the model they describe: the file's name, or the
    name in backticks that opens its first heading (``# `rhex`: ...``)."""
    pages = {}
    for path in sorted((DOCS / "models").glob("*.md")):
        first = path.read_text().lstrip().splitlines()[0]
        named = first.split("`")[1] if first.startswith("#") and first.count("`") >= 2 else path.stem
        pages[named] = path
    return pages


def _references() -> list[tuple[str, str]]:
    """(short name, full citation) of every row of docs/references.md's tables."""
    rows = []
    for line in (DOCS / "references.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and len(cells) >= 2 and not set(cells[0]) <= set("-: ") \
                and cells[0] not in ("short name", "cited as"):
            rows.append((cells[0], cells[1]))
    return rows


def _cited(text: str) -> list[tuple[str, str]]:
    """The references a model's text cites: by short name (AKH-factored), or
    by the first author's name and the year (Seyfarth ... 2002)."""
    found = []
    for short, citation in _references():
        words = short.replace("&", " ").split()
        year = words[-1] if words[-1].isdigit() else None
        if short in text or (year and words[0] in text and year in text):
            found.append((short, citation))
    return found


_CODE_SPAN = re.compile(r"(``.+?``|`[^`]+`)")


def _md_escape(text: str) -> str:
    """``text`` for a Markdown table cell: markup characters escaped outside
    code spans, left as written inside them (where a backslash would show),
    but for the bar, which ends a cell even there.  RST's ``double`` backticks
    become Markdown's single ones."""
    parts = _CODE_SPAN.split(text)
    for k, part in enumerate(parts):
        if k % 2:
            parts[k] = "`" + part.strip("`").replace("|", "\\|") + "`"
        else:
            parts[k] = part.replace("|", "\\|").replace("*", "\\*").replace("_", "\\_").replace("<", "&lt;")
    return "".join(parts)


def _escape_rst_bars(text: str) -> str:
    """RST reads ``|lambda|`` as a substitution: bars are escaped, but not in
    inline literals, roles (``:math:`|x|```) or literal and directive blocks
    (a ``::`` paragraph's indented body, ``.. math::``), where a backslash would
    show or change the meaning."""
    out, block_indent = [], None
    for line in text.splitlines():
        indent = len(line) - len(line.lstrip())
        if block_indent is not None and (not line.strip() or indent > block_indent):
            out.append(line)
            continue
        block_indent = None
        parts = _CODE_SPAN.split(line)
        out.append("".join(part if k % 2 else part.replace("|", "\\|") for k, part in enumerate(parts)))
        if line.rstrip().endswith("::"):
            block_indent = indent
    return "\n".join(out)


_UNDERLINE = re.compile(r"^([-=~^]{3,})\s*$")


def _rst_sections(text: str, level: int) -> list[str]:
    """A docstring as page lines: its numpydoc-style sections (a title
    underlined with ``---``) as Markdown headings of ``level``, each body as
    reStructuredText (math, literal blocks, inline markup rendered)."""
    text = inspect.cleandoc(text)
    lines = text.splitlines()
    chunks, title, body = [], None, []
    i = 0
    while i < len(lines):
        if i + 1 < len(lines) and lines[i].strip() and _UNDERLINE.match(lines[i + 1]) \
                and len(lines[i + 1].strip()) >= len(lines[i].strip()) and not lines[i].startswith(" "):
            chunks.append((title, body))
            title, body = lines[i].strip(), []
            i += 2
            continue
        body.append(lines[i])
        i += 1
    chunks.append((title, body))
    page = []
    for title, body in chunks:
        if title:
            page += ["#" * level + " " + title, ""]
        rst = "\n".join(body).strip()
        if rst:
            page += ["```{eval-rst}", _escape_rst_bars(rst), "```", ""]
    return page


def _num(v, fmt=".10g") -> str:
    return "-" if v is None else format(v, fmt)


def _time_unit(name: str) -> str:
    import locomotor as lm
    from locomotor.plots import time_unit

    return time_unit(lm.get_model(name))


def _e_folding(ct, unit: str) -> str:
    """A signed characteristic time (period / ln max|lambda|) in words: a
    bare negative number reads as a defect."""
    if ct is None or not math.isfinite(ct):
        return "max |lambda| = 1: a perturbation neither grows nor decays to first order"
    return (f"a perturbation along the slowest mode {'decays' if ct < 0 else 'grows'} by a factor e in "
            f"{abs(ct):.6g} {unit} (period / |ln max|lambda||)")


def _model_page(name: str, record: dict, folder: Path, handwritten: Path | None) -> str:
    import locomotor as lm
    from locomotor.models import REGISTRY

    model = lm.get_model(name)
    module, factory, *options = REGISTRY[name]
    mod = sys.modules[module]
    summary = " ".join((model.doc or "").split("\n\n")[0].split())
    lines = [f"(model-{name})=", f"# `{name}`", "", _md_escape(summary) if summary else "", ""]
    lines += [f"Declared by `{module}.{factory}`"
              + (f" with options `{options[0]}`" if options else "") + "; "
              "`locomotor models --json` lists the same declaration; the papers it cites by short name "
              "are in the [references](../../references.md).", ""]
    cited = _cited((model.doc or "") + "\n" + (mod.__doc__ or ""))
    if cited:
        lines += ["**Sources** (from the model's and its file's docstrings):", ""]
        lines += [f"- {short}: {citation}" for short, citation in cited]
        lines.append("")
    rest = "\n\n".join(inspect.cleandoc(model.doc or "").split("\n\n")[1:]).strip()
    if rest:
        lines += ["## The model", ""] + _rst_sections(rest, 3)
    lines += ["## Modes and events", "",
              f"![Modes of {name}]({name}/modes.svg)", "",
              "| mode | states | event | kind | direction | goes to | doc |", "|---|---|---|---|---|---|---|"]
    for md in model.modes:
        for i, ev in enumerate(md.events or [None]):
            head = f"`{md.name}` | {', '.join(md.states)}" if i == 0 else " | "
            if ev is None:
                lines.append(f"| {head} | | | | | {_md_escape(md.doc)} |")
                continue
            goes = ev.target or (f"fell: {ev.terminal}" if ev.terminal else "")
            extra = " (guarded: `when`)" if ev.when is not None else ""
            lines.append(f"| {head} | `{ev.name}` | {ev.kind}{extra} | {ev.direction:+d} | {_md_escape(goes)} "
                         f"| {_md_escape(ev.doc)} |")
    lines.append("")
    features = [f"`{md.name}`: closed-form flow" for md in model.modes if md.closed_form is not None]
    features += [f"`{md.name}`: time-reversal symmetry {tuple(md.symmetry)}" for md in model.modes
                 if md.symmetry is not None]
    if features:
        lines += ["Declared structure: " + "; ".join(features) + ".", ""]
    if model.sections:
        lines += ["## Poincare sections", "", "| section | at | coordinates | constants | doc |",
                  "|---|---|---|---|---|"]
        for s in model.sections:
            fixed = ", ".join(f"{q.name} = {q.default:g} {q.unit}".strip() for q in s.fixed) or "-"
            lines.append(f"| `{s.name}` | `{s.mode}.{s.event}` | {', '.join(s.coords)} | {_md_escape(fixed)} "
                         f"| {_md_escape(s.doc)} |")
        lines.append("")
    lines += ["## Parameters", "", "| name | default | unit | allowed | doc |", "|---|---|---|---|---|"]
    for p in model.params:
        lines.append(f"| `{p.name}` | {p.default:.8g} | {_md_escape(p.unit) or '-'} | {_md_escape(p.range_text())} "
                     f"| {_md_escape(p.doc)} |")
    lines.append("")
    if model.derived:
        lines += ["Derived parameters (computed once per parameter set, read as `p.NAME`): "
                  + ", ".join(f"`{k}`" for k in model.derived) + ".", ""]
    if model.presets:
        lines += ["## Presets", "", "| preset | overrides |", "|---|---|"]
        for key, over in model.presets.items():
            lines.append(f"| `{key}` | {', '.join(f'{k} = {v:.8g}' for k, v in over.items())} |")
        lines.append("")
    if model.initial_conditions:
        lines += ["## Initial conditions", "", "| name | mode | state |", "|---|---|---|"]
        for key, (md, vals) in model.initial_conditions.items():
            lines.append(f"| `{key}` | `{md}` | {', '.join(f'{k} = {v:.6g}' for k, v in vals.items())} |")
        lines.append("")
    lines += ["## Gait (computed when the docs were built)", ""]
    if not record.get("ok"):
        lines += [f"The computation failed: `{record.get('error')}`.", ""]
    elif "no_gait_reason" in record:
        lines += [f"No gait is computed: {_md_escape(record['no_gait_reason'])}", ""]
    else:
        fp = record["fixed_point"]
        guess = ", ".join(f"{c} = {v:.6g}" for c, v in zip(fp["coords"], fp["guess"]))
        fixed = "".join(f", {k} = {v:.8g}" for k, v in fp["fixed"].items())
        lines += [f"`lm.find_fixed_point(lm.ReturnMap({name!r}), rm.default_guess())` on section "
                  f"`{fp['section']}` (defaults{fixed}), from {guess}: "
                  + ("converged" if fp["converged"] else f"**not converged** ({_md_escape(str(fp['message']))})")
                  + f" after {fp['iterations']} iterations, residual {_num(fp['residual'], '.3g')}.", ""]
        if fp["converged"]:
            st = record["stability"]
            lines += ["| coordinate | fixed point |", "|---|---|"]
            lines += [f"| `{c}` | {v:.12g} |" for c, v in zip(fp["coords"], fp["z"])]
            lines += ["", "| eigenvalue | modulus |", "|---|---|"]
            lines += [f"| {re:.10g} {im:+.10g}j | {math.hypot(re, im):.10g} |" for re, im in st["eigenvalues"]]
            lines += ["", f"Period {_num(fp['period'], '.10g')}, |det| {_num(st['abs_det'], '.6g')}, "
                      f"verdict **{st['verdict']}** (finite-difference Jacobian); "
                      f"{_e_folding(st['characteristic_time'], _time_unit(name))}; "
                      f"computed in {record.get('fixed_point_seconds')} s.", ""]
    tr = record.get("trajectory")
    if tr:
        what = "two returns from the fixed point" if record.get("stability") else "a run from the defaults"
        lines += ["## Figure", "",
                  f"![{name}: {what}]({name}/trajectory.png)", "",
                  f"The states ({', '.join(tr['states_drawn'])}) over {what}: outcome `{tr['outcome']}`, "
                  f"t = {tr['t_final']:.6g}, {tr['events']} events.", ""]
    if record.get("animation") and (folder / "animation.html").is_file():
        movie = record["animation"]
        lines += ["## Animation", "",
                  f"The same run drawn by `locomotor.viz` (`frames` + `html_player`, as `locomotor animate` "
                  f"writes it): {movie['frames']} frames, {movie['speed']:.3g} model time units per second of "
                  "playback; press play or drag the slider.", "",
                  "```{raw} html", (folder / "animation.html").read_text(), "```", ""]
    # a model whose file's docstring is its own says it once
    if mod.__doc__ and inspect.cleandoc(mod.__doc__) != inspect.cleandoc(model.doc or ""):
        lines += ["## The model file", "", f"The docstring of `{module}`:", ""] + _rst_sections(mod.__doc__, 3)
    if handwritten is not None:
        rel = os.path.relpath(handwritten, GENERATED / "models")
        lines += ["## Notes", "", f"```{{include}} {rel}", ":heading-offset: 2", ":relative-images:",
                  ":relative-docs: ../", "```", ""]
    return "\n".join(lines)


# -- the gallery --------------------------------------------------------------
# Entries too heavy for a docs build run a reduced configuration here, said on
# their page: (the entry's options, why, where the full numbers are).
REDUCED = {
    "akh-clock-grid": ({"grid_size": (1, 2, 3, 3), "executor": "serial"},
                       "the full grid is 1815 hexapod runs of 10 s (about 16 min on 2 cores); this page runs "
                       "18 of them (t_c 0.24 s; d_f 0.52, 0.60; phi_s 0.84, 0.94, 1.04; phi_o -0.16, -0.06, 0.04)",
                       "[the full grid's numbers](../../akh_clock.md)"),
    "steinkamp-damping": ({"first_steps": 2},
                          "each of the 12 damping steps refits the gait to the observed period, stance and "
                          "speed (about 2 min a step on 2 cores); this page runs the first 2 and the b = -1 check",
                          "`locomotor reproduce steinkamp-damping`"),
}


def _entry_record(name: str, folder: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    from locomotor.reproduce import ENTRIES, with_comparisons

    entry = ENTRIES[name]
    out = folder / "out"
    out.mkdir()
    options = REDUCED.get(name, ({},))[0]
    result = with_comparisons(name, entry.function()(out, **options))
    report = entry.report(result) if entry.report is not None else json.dumps(_clean(result), indent=1)
    figures = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.suffix in (".png", ".svg", ".gif"))
    return {"entry": name, "title": entry.title, "report": report, "figures": figures,
            "result": _clean(_relative_paths(result, str(out)))}


def _relative_paths(value, base: str):
    if isinstance(value, str) and value.startswith(base):
        return value[len(base) + 1:]
    if isinstance(value, dict):
        return {k: _relative_paths(v, base) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_relative_paths(v, base) for v in value]
    return value


def _entry_page(name: str, record: dict) -> str:
    from locomotor.reproduce import ENTRIES

    entry = ENTRIES[name]
    lines = [f"(gallery-{name})=", f"# {name}", "", _md_escape(entry.title), "",
             f"`locomotor reproduce {name} --out out/` (or `--json`); this page ran it at build time "
             f"in {record['seconds']} s.", ""]
    if name in REDUCED:
        options, why, full = REDUCED[name]
        lines += [f"**A reduced configuration** ({', '.join(f'`{k}={v}`' for k, v in options.items())}): {why}. "
                  f"See {full}.", ""]
    if not record.get("ok"):
        lines += [f"The run failed: `{record.get('error')}`", ""]
        return "\n".join(lines)
    comparisons = record["result"].get("comparisons", [])
    lines += [f"**{_verdict(record)}**" + (": every row of the table below is within its tolerance."
                                           if comparisons and _verdict(record).startswith("agrees") else "."), ""]
    if comparisons:
        lines += ["## Paper vs computed", "", "| | paper | computed | tolerance | agrees | note |",
                  "|---|---|---|---|---|---|"]
        for c in comparisons:
            cells = [_md_escape(x) for x in (c["name"], _cell(c["paper"]), _cell(c["computed"]),
                                             _cell(c["tolerance"]))]
            cells += ["yes" if c["agrees"] else "**no**", _md_escape(c["note"])]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    # the reports are written for a terminal; RST's inline-literal marks are noise on a page
    report = re.sub(r"``([^`]+)``", r"\1", record["report"].rstrip())
    lines += ["## Report", "", "```text", report, "```", ""]
    if record["figures"]:
        lines += ["## Figures", ""]
    for fig in record["figures"]:
        lines += [f"![{name}: {fig}]({name}/{fig})", ""]
    return "\n".join(lines)


def _verdict(record: dict) -> str:
    """Whether an entry's run agrees with its paper, in words, from its
    paper-vs-computed rows."""
    if not record.get("ok"):
        return "failed to run"
    comparisons = record["result"].get("comparisons", [])
    if not comparisons:
        return "no paper numbers compared"
    agree = sum(1 for c in comparisons if c["agrees"])
    if agree == len(comparisons):
        return f"agrees ({agree} of {agree})"
    return f"disagrees ({len(comparisons) - agree} of {len(comparisons)} rows outside tolerance)"


def _cell(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return " to ".join(_cell(v) for v in value)
    return "-" if value is None else str(value)


# -- the API reference --------------------------------------------------------
# The reference by task, as a reader looks for a name: (heading, what it is
# for, the modules whose names it holds).  A public name is placed by the
# module that defines it, so a new one lands in its task's table unasked.
API_TASKS = [
    ("Models", "Declaring a hybrid model (modes, events, sections, parameters) and finding the registered ones.",
     ("locomotor.model", "locomotor.models")),
    ("Running", "Integrating a model: the run, its trajectory and outcome, the solver's options and errors.",
     ("locomotor.simulate", "locomotor.engine")),
    ("Maps and stability", "Return maps, fixed points, Jacobians, eigenvalues and verdicts; fitting a gait to "
     "observed numbers.", ("locomotor.analysis.returnmap", "locomotor.analysis.stability",
                           "locomotor.analysis.iterated", "locomotor.analysis.descent", "locomotor.analysis.identify")),
    ("Continuation", "Following a gait as a parameter changes: branches, special points, branch switching and "
     "two-parameter curves.", ("locomotor.analysis.continuation",)),
    ("Sweeps", "Grids of parameter sets run in parallel, stored as xarray datasets.", ("locomotor.sweep",)),
    ("Plots and reports", "Figures, animations, report pages, the papers' reproductions and the files they write.",
     ("locomotor.plots", "locomotor.viz", "locomotor.report", "locomotor.reproduce", "locomotor.outputs")),
]
# names that a module defines but that belong to another task
API_TASK_OF = {"LocomotorRuntimeError": "Running", "plot_sweep": "Sweeps"}
# re-exported modules: the reader wants matplotlib's own documentation
API_LEFT_OUT = {("locomotor.plots", "pyplot")}


def api_names() -> list[tuple[str, str, str]]:
    """(task, module it is documented under, name) of every public name: those
    of ``locomotor.__all__`` under ``locomotor``, then the public submodules'
    own ``__all__``; classes and functions only (a constant such as
    ``INT64_MAX`` or a vocabulary dict has no docstring of its own), never a
    re-exported module or a name defined outside the package."""
    import importlib
    import inspect as _inspect
    import pkgutil

    import locomotor

    listed = [("locomotor", n) for n in locomotor.__all__]
    for info in pkgutil.iter_modules(locomotor.__path__):
        if info.name.startswith("_") or info.name in ("engine", "cli"):
            continue
        mod = importlib.import_module(f"locomotor.{info.name}")
        listed += [(mod.__name__, n) for n in getattr(mod, "__all__", []) if n not in locomotor.__all__]
    rows = []
    for where, name in listed:
        obj = getattr(importlib.import_module(where), name)
        defined = getattr(obj, "__module__", None) or ""
        if (where, name) in API_LEFT_OUT or not (_inspect.isclass(obj) or _inspect.isfunction(obj)) \
                or not defined.startswith("locomotor") or name.startswith("_"):
            continue
        task = API_TASK_OF.get(name)
        if task is None:
            task = next((heading for heading, _, modules in API_TASKS
                         if any(defined == m or defined.startswith(m + ".") for m in modules)), "Plots and reports")
        rows.append((task, where, name))
    return rows


def _api_page() -> str:
    lines = ["# API reference", "",
             "The public names by task.  Each table says the module a name is read from: `locomotor` "
             "(`import locomotor as lm`, then `lm.simulate`) or a submodule (`locomotor.viz.frames`). "
             "Generated from the docstrings; the command line has [its own page](../guide/cli.md).", ""]
    rows = api_names()
    for heading, purpose, _ in API_TASKS:
        mine = [(where, name) for task, where, name in rows if task == heading]
        if not mine:
            continue
        lines += [f"## {heading}", "", purpose, ""]
        for where in dict.fromkeys(w for w, _ in mine):
            lines += [f"In `{where}`:", ""]
            lines += ["```{eval-rst}", f".. currentmodule:: {where}", "", ".. autosummary::", "   :toctree: api",
                      "   :nosignatures:", ""]
            lines += [f"   {name}" for w, name in mine if w == where]
            lines += ["```", ""]
    return "\n".join(lines)


# -- writing ------------------------------------------------------------------
def _write(path: Path, text: str) -> None:
    """Write only a changed page, so that Sphinx rebuilds only what changed."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)


def _copy_assets(src: Path, dest: Path, names) -> None:
    for n in names:
        target = dest / n
        target.parent.mkdir(parents=True, exist_ok=True)
        if not target.is_file() or target.read_bytes() != (src / n).read_bytes():
            shutil.copyfile(src / n, target)


def generate(warn=print, progress=lambda item, seconds: None) -> dict[str, float]:
    """Write docs/generated/ and docs/_static/{models,gallery}; returns each
    computed item's seconds (from the cache where it was cached)."""
    from locomotor.models import REGISTRY
    from locomotor.reproduce import ENTRIES

    timings = {}

    def built(kind, label, name, make):
        """A model page's or gallery entry's record from the cache (made on a
        miss), its time noted and shown, a warning (so the build fails) if it failed."""
        record, folder = _cached(kind, name, item_key(kind, name), make)
        timings[f"{label} {name}"] = record["seconds"]
        progress(f"{label} {name}", record["seconds"])
        if not record.get("ok"):
            warn(f"{label} {name}: {record['error']}\n{record.get('traceback', '')}")
        return record, folder

    handwritten = _handwritten_model_pages()
    for name in handwritten:
        if name not in REGISTRY:
            warn(f"docs/models: {handwritten[name].name} describes {name!r}, which is not a registered model")
    model_rows = []
    models = [name for name in REGISTRY if in_subset(name)]
    entries = [name for name in ENTRIES if in_subset(name)]
    for name in models:
        record, folder = built("models", "model", name, lambda f, n=name: _model_record(n, f))
        _copy_assets(folder, GENERATED / "models" / name, [p.name for p in folder.iterdir() if p.suffix in (".svg", ".png")])
        _write(GENERATED / "models" / f"{name}.md", _model_page(name, record, folder, handwritten.get(name)))
        import locomotor as lm

        doc = " ".join((lm.get_model(name).doc or "").split("\n\n")[0].split())
        verdict = record.get("stability", {}).get("verdict") or ("no gait" if "no_gait_reason" in record else "-")
        model_rows.append(f"| [`{name}`]({name}.md) | {_md_escape(doc)} | {verdict} |")
    _write(GENERATED / "models" / "index.md", "\n".join(
        ["# Models", "", "One page per registered model (`locomotor models`), generated from its declaration; "
         "the verdict is that of the default gait, computed when these pages were built.", "",
         "| model | description | default gait |", "|---|---|---|", *model_rows, "", "```{toctree}", ":hidden:", "",
         *models, "```", ""]))
    cards = []
    for name in entries:
        record, folder = built("gallery", "reproduce", name, lambda f, n=name: _entry_record(n, f))
        if record.get("ok"):
            _copy_assets(folder / "out", GENERATED / "gallery" / name, record["figures"])
        _write(GENERATED / "gallery" / f"{name}.md", _entry_page(name, record))
        thumb = (f"![{name}]({name}/{record['figures'][0]}){{width=260px}}"
                 if record.get("ok") and record["figures"] else "")
        verdict = _verdict(record)
        verdict = verdict if verdict.startswith(("agrees", "no paper")) else f"**{verdict}**"
        cards.append(f"| [{name}]({name}.md) | {_md_escape(ENTRIES[name].title)} | {verdict} | {record['seconds']} "
                     f"| {thumb} |")
    _write(GENERATED / "gallery" / "index.md", "\n".join(
        ["# Gallery: the papers' results", "",
         "Each `locomotor reproduce` entry, run when these pages were built: its figures and its "
         "paper-vs-computed report. The time is that entry's run on the build machine "
         "(cached between builds until the code it runs changes); *paper vs computed* says whether every "
         "number the entry compares with its paper is within its tolerance.", "",
         "| entry | result | paper vs computed | seconds | figure |", "|---|---|---|---|---|", *cards, "",
         "```{toctree}", ":hidden:", "", *entries, "```", ""]))
    _write(GENERATED / "api.md", _api_page())
    code_keys.save_records()
    for kind, names in (("models", models), ("gallery", entries)):
        for page in (GENERATED / kind).glob("*.md"):   # of a model or entry no longer built
            if page.stem not in names and page.stem != "index":
                page.unlink()
    forget_stale(CACHE, {"models": REGISTRY, "gallery": ENTRIES})
    return timings


def forget_stale(cache: Path, current: dict) -> None:
    """Remove the cache's folders of the older layout (one per hash of the
    whole package) and of the models and entries (``current``: kind ->
    names) that no longer exist; other folders (``math/``, mathtext_math's)
    are left alone."""
    cache.mkdir(parents=True, exist_ok=True)
    for stale in cache.iterdir():
        if stale.is_dir() and re.fullmatch(r"[0-9a-f]{16}", stale.name):
            shutil.rmtree(stale, ignore_errors=True)
    for kind, names in current.items():
        for stale in (cache / kind).glob("*"):
            if stale.name not in names:
                shutil.rmtree(stale, ignore_errors=True)


def _escape_bars(app, what, name, obj, options, lines):
    """Docstrings write moduli as |lambda| and residuals as |R(z) - z|; reST
    would read those as substitutions.  Bars outside inline literals are
    escaped (docstrings here use no reST tables)."""
    for i, line in enumerate(lines):
        parts = line.split("``")
        lines[i] = "``".join(p if k % 2 else p.replace("|", "\\|") for k, p in enumerate(parts))


def _escape_bars_in_help(app, ctx, lines):
    """The same for the command line's help texts (sphinx-click)."""
    _escape_bars(app, None, None, None, None, lines)


def _escape_bars_in_option_help(app, ctx, lines):
    """Only in an option's help (indented), not in its signature."""
    for i, line in enumerate(lines):
        if line.startswith(" "):
            lines[i] = "``".join(p if k % 2 else p.replace("|", "\\|") for k, p in enumerate(line.split("``")))


def _docs_code_key() -> str:
    h = hashlib.sha256()
    for path in sorted([*(DOCS / "_ext").glob("*.py"), *(DOCS / "_static").glob("*")]):
        h.update(path.name.encode() + path.read_bytes())
    return h.hexdigest()[:16]


def setup(app):
    from sphinx.util import logging

    app.connect("autodoc-process-docstring", _escape_bars, priority=100)
    if "sphinx_click" in app.extensions or "sphinx_click" in app.config.extensions:
        for part in ("description", "epilog"):
            app.connect(f"sphinx-click-process-{part}", _escape_bars_in_help)
        for part in ("options", "arguments"):
            app.connect(f"sphinx-click-process-{part}", _escape_bars_in_option_help)

    # Sphinx reads every page again when an "env" config value changes: this one
    # changes with the docs' own code and styles, which shape every page
    app.add_config_value("locomotor_docs_code", _docs_code_key(), "env")
    logger = logging.getLogger(__name__)

    def on_init(app, config):
        start = time.perf_counter()
        timings = generate(warn=logger.warning)
        logger.info(f"locomotor pages: {len(timings)} model pages and gallery entries in "
                    f"{time.perf_counter() - start:.1f} s (first computed in {sum(timings.values()):.1f} s; "
                    f"cache {CACHE})")

    # before Sphinx lists the source files, so that autosummary finds the API page
    app.connect("config-inited", on_init)
    # with the guide pages' records, read after on_init
    app.connect("build-finished", lambda app, exc: code_keys.save_records())
    return {"parallel_read_safe": True, "parallel_write_safe": True}


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    start = time.perf_counter()
    timings = generate(progress=lambda item, seconds: print(f"{seconds:8.1f} s  {item}", flush=True))
    print(f"{sum(timings.values()):8.1f} s  computed ({time.perf_counter() - start:.1f} s wall)")
