"""The page of a reproduction: paper against computed, green or red, and the entry's figures."""
from __future__ import annotations

from pathlib import Path

from ..reproduce.comparisons import Comparison
from .page import Markup, esc, fmt, page, png_data_uri, section, table

__all__ = ["reproduce_report", "comparison_table", "figure_paths"]


def _value(v) -> str:
    if isinstance(v, (tuple, list)) and len(v) == 2 and all(isinstance(u, (int, float)) for u in v):
        return f"{fmt(v[0], 10)} to {fmt(v[1], 10)}"
    if isinstance(v, (int, float)) or v is None:
        return fmt(v, 10)
    return str(v)


def comparison_table(comparisons) -> str:
    """The table: name, paper, computed, difference, tolerance, agrees (a green or red cell), note.

    Parameters
    ----------
    comparisons : sequence of dict
        The result's ``"comparisons"`` (:func:`~locomotor.reproduce.with_comparisons`).

    Returns
    -------
    str
        An HTML table.
    """
    rows, classes = [], []
    for c in comparisons:
        c = c if isinstance(c, Comparison) else Comparison.from_dict(c)
        numeric = not c.qualitative
        rows.append([c.name, Markup(esc(_value(c.paper)), ' class="num"' if numeric else ""),
                     Markup(esc(_value(c.computed)), ' class="num"' if numeric else ""),
                     Markup(fmt(c.difference, 3), ' class="num"') if numeric else "—",
                     Markup(fmt(c.tolerance, 3), ' class="num"') if numeric else "qualitative",
                     Markup("agrees" if c.ok else "differs", ' class="status"'), c.note or ""])
        classes.append("agree" if c.ok else "disagree")
    if not rows:
        return "<p>This entry declares no comparison with a paper.</p>"
    return table(["quantity", "paper", "computed", "difference", "tolerance", "", "note"], rows,
                 row_classes=classes)


def figure_paths(result: dict) -> list[Path]:
    """The PNG files a result names (its ``figure``, ``figures`` and ``files``) that exist."""
    found = []
    for key in ("figure", "figures", "files"):
        v = result.get(key)
        for item in ([v] if isinstance(v, (str, Path)) else v or []):
            p = Path(item)
            if p.suffix.lower() == ".png" and p.is_file() and p not in found:
                found.append(p)
    return found


def reproduce_report(name: str, title: str, result: dict, text: str | None = None) -> str:
    """The page of entry ``name``: the comparisons, its printed report and its figures (inlined PNGs).

    Parameters
    ----------
    name : str
        The entry.
    title : str
        The entry's title.
    result : dict
        Its result, with comparisons.
    text : str, optional
        Its printed report.

    Returns
    -------
    str
        A standalone HTML page.
    """
    comparisons = result.get("comparisons", [])
    ok = sum(1 for c in comparisons if c["agrees"])
    parts = [section("Paper against computed",
                     f"<p>{ok} of {len(comparisons)} comparisons agree within their tolerance.</p>"
                     + comparison_table(comparisons), "comparisons")]
    if text:
        parts.append(section("The entry's report", f"<pre>{esc(text)}</pre>", "text"))
    figures = figure_paths(result)
    if figures:
        body = "".join(f'<div class="figure" data-figure="{esc(p.stem)}"><img alt="{esc(p.name)}" '
                       f'src="{png_data_uri(p)}"><div class="note">{esc(p.name)}</div></div>' for p in figures)
        parts.append(section("Figures", body, "figures"))
    return page(f"locomotor reproduce {name}", title, parts, "reproduce")
