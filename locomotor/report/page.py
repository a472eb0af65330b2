"""The page: one self-contained HTML file (no network needed to view it).

Figures are inline SVG: static ones made by matplotlib (the same figures
as the PNGs elsewhere, text kept as text so the numbers are searchable),
interactive ones (heat maps, bifurcation diagrams, the mode timeline)
drawn here as SVG elements that carry their numbers in a ``data-info``
attribute, which the one small script below shows on hover and pins on
click.  Raster figures of a reproduction are embedded as data: URIs.
"""
from __future__ import annotations

import base64
import html
import io
import math
import re
from pathlib import Path

from ..outputs import write_text
from ..plots import pyplot

__all__ = ["page", "section", "table", "svg_of_figure", "png_data_uri", "fmt", "esc", "write_page"]

esc = html.escape

CSS = """
body{font:14px/1.45 system-ui,-apple-system,"Segoe UI",sans-serif;margin:0;color:#1d1d1f;background:#fafafa}
header{background:#23344d;color:#fff;padding:14px 28px}
header h1{margin:0;font-size:20px}
header p{margin:4px 0 0;opacity:.85}
main{max-width:1100px;margin:0 auto;padding:10px 28px 40px}
section{background:#fff;border:1px solid #e2e2e2;border-radius:6px;padding:12px 18px;margin:14px 0}
section h2{font-size:16px;margin:2px 0 10px}
table{border-collapse:collapse;font-size:13px;margin:6px 0}
th,td{border-bottom:1px solid #eee;padding:3px 9px;text-align:left;vertical-align:top}
th{background:#f3f4f6}
td.num{font-family:ui-monospace,Menlo,Consolas,monospace;text-align:right;white-space:nowrap}
tr.agree td.status{background:#d9f2dd;color:#17632a;font-weight:600}
tr.disagree td.status{background:#fbdcdc;color:#9b1c1c;font-weight:600}
.note{color:#555;font-size:13px}
.verdict{font-weight:600}
.figure{display:inline-block;vertical-align:top;margin:4px 10px 4px 0}
.figure svg{max-width:100%;height:auto}
.figure img{max-width:100%}
.lm-info{position:fixed;pointer-events:none;background:#fff;border:1px solid #888;border-radius:4px;
 padding:4px 8px;font:12px/1.4 ui-monospace,Menlo,Consolas,monospace;white-space:pre;display:none;z-index:10;
 box-shadow:0 2px 6px rgba(0,0,0,.2)}
.lm-pinned{font:12px/1.4 ui-monospace,Menlo,Consolas,monospace;white-space:pre;background:#f3f4f6;
 padding:6px 10px;border-radius:4px;min-height:1.4em}
[data-info]{cursor:pointer}
svg *:not([data-info]){pointer-events:none}
svg [data-info]{pointer-events:all}
"""

# hover shows a point's numbers beside the pointer; click pins them under the figure
SCRIPT = """
(function(){
  var tip=document.createElement('div');tip.className='lm-info';document.body.appendChild(tip);
  function info(e){var t=e.target;while(t&&t!==document&&!(t.getAttribute&&t.getAttribute('data-info')))t=t.parentNode;
    return t&&t!==document?t:null;}
  document.addEventListener('mousemove',function(e){var t=info(e);
    if(!t){tip.style.display='none';return;}
    tip.textContent=t.getAttribute('data-info');tip.style.display='block';
    tip.style.left=(e.clientX+14)+'px';tip.style.top=(e.clientY+14)+'px';});
  document.addEventListener('click',function(e){var t=info(e);if(!t)return;
    var fig=t.closest('[data-pin]');if(!fig)return;
    var out=document.getElementById(fig.getAttribute('data-pin'));
    if(out)out.textContent=t.getAttribute('data-info');});
})();
"""


def fmt(value, digits: int = 6) -> str:
    """A number for the page: ``digits`` significant digits; complex as a+bj; None/NaN as '—'."""
    if value is None:
        return "—"
    if isinstance(value, complex):
        return f"{value.real:.{digits}g}{value.imag:+.{digits}g}j"
    if isinstance(value, (int,)) and not isinstance(value, bool):
        return str(value)
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if math.isnan(v):
        return "—"
    return f"{v:.{digits}g}"


def table(header, rows, *, row_classes=None, numeric=None) -> str:
    """An HTML table; cells are escaped text unless given as ``Markup``."""
    numeric = set(numeric or ())
    out = ["<table><tr>" + "".join(f"<th>{esc(str(h))}</th>" for h in header) + "</tr>"]
    for i, row in enumerate(rows):
        cls = f' class="{esc(row_classes[i])}"' if row_classes else ""
        cells = []
        for j, cell in enumerate(row):
            attr = ' class="num"' if j in numeric else ""
            if isinstance(cell, Markup):
                cells.append(f"<td{cell.attrs or attr}>{cell}</td>")
            else:
                cells.append(f"<td{attr}>{esc(str(cell))}</td>")
        out.append(f"<tr{cls}>" + "".join(cells) + "</tr>")
    return "".join(out) + "</table>"


class Markup(str):
    """Text already HTML (not escaped again); ``attrs`` for its table cell."""

    def __new__(cls, text: str, attrs: str = ""):
        obj = super().__new__(cls, text)
        obj.attrs = attrs
        return obj


def section(title: str, body: str, anchor: str) -> str:
    return f'<section id="{esc(anchor)}"><h2>{esc(title)}</h2>{body}</section>'


_SVG_START = re.compile(r"<svg\b", re.S)


def svg_of_figure(fig, close: bool = True) -> str:
    """A matplotlib figure as an inline <svg> element (text as text, no
    metadata, no namespace declarations: none is needed inside HTML)."""
    import matplotlib  # matplotlib (~0.3 s at import) only when a figure is drawn

    buf = io.StringIO()
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "locomotor"}):
        fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None, "Format": None, "Type": None})
    if close:
        pyplot().close(fig)
    text = buf.getvalue()
    text = text[_SVG_START.search(text).start():]
    text = re.sub(r"<metadata>.*?</metadata>", "", text, flags=re.S)
    text = re.sub(r'\s+xmlns(:\w+)?="[^"]*"', "", text)
    # xlink:href is plain href in HTML's SVG
    text = text.replace("xlink:href", "href")
    return text


def png_data_uri(path) -> str:
    return "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def page(title: str, subtitle: str, sections: list[str], kind: str) -> str:
    """The whole HTML document; ``kind`` (model, reproduce, sweep, continuation) goes on <body>."""
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>{esc(title)}</title><style>{CSS}</style></head>"
            f"<body data-report=\"{esc(kind)}\"><header><h1>{esc(title)}</h1><p>{esc(subtitle)}</p></header>"
            f"<main>{''.join(sections)}</main><script>{SCRIPT}</script></body></html>\n")


def write_page(text: str, path) -> Path:
    """Write ``text`` to ``path`` under the rule of :mod:`locomotor.outputs`:
    through a symbolic link, onto a regular file or a new one only (else an
    OSError), atomically (a temporary file beside it, then a rename), so an
    existing page is never left half-written.

    Parameters
    ----------
    text : str
        The page.
    path : str or os.PathLike
        The file.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return write_text(path, text)
