"""The documentation site's checker (docs/check_site.py) on small sites made
here: it must find a broken link, a missing fragment and a console error,
and pass a clean site."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("check_site", ROOT / "docs" / "check_site.py")
check_site = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check_site)


def make_site(folder: Path, pages: dict[str, str]) -> Path:
    for name, body in pages.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"<!doctype html><html><head><title>{name}</title></head><body>{body}</body></html>")
    return folder


def test_links_clean_site_passes(tmp_path):
    site = make_site(tmp_path, {
        "index.html": '<a href="guide/a.html#part">a</a> <a href="https://example.org/x">out</a> '
                      '<a href="#top" id="top">top</a> <img src="img/x.png"> <a href="guide/">guide</a>',
        "guide/a.html": '<h2 id="part">part</h2><a href="../index.html">home</a>',
        "guide/index.html": "guide",
    })
    (tmp_path / "img").mkdir()
    (tmp_path / "img" / "x.png").write_bytes(b"\x89PNG")
    assert check_site.broken_links(site) == []


def test_links_broken_file_fragment_and_escape_are_found(tmp_path):
    site = make_site(tmp_path / "site", {
        "index.html": '<a href="missing.html">m</a> <a href="b.html#nowhere">f</a> '
                      '<img src="../outside.png"> <a href="b.html#here">ok</a>',
        "b.html": '<p id="here">here</p>',
    })
    (tmp_path / "outside.png").write_bytes(b"")
    problems = check_site.broken_links(site)
    assert len(problems) == 3
    assert any("no file missing.html" in p for p in problems)
    assert any("has no id 'nowhere'" in p for p in problems)
    assert any("leaves the site" in p for p in problems)


def test_theme_templates_in_static_are_not_pages(tmp_path):
    site = make_site(tmp_path, {"index.html": "ok", "_static/macros.html": '<a href="{{ pathto(x) }}">t</a>'})
    assert [p.name for p in check_site.site_pages(site)] == ["index.html"]
    assert check_site.broken_links(site) == []


@pytest.mark.browser
def test_browser_reports_console_errors_exceptions_and_failed_loads(tmp_path):
    chromium = check_site.find_chromium()
    if chromium is None:
        pytest.skip("no Chromium on this machine (apt-get install chromium); `make docs-check` needs it too")
    site = make_site(tmp_path, {
        "index.html": "<p>clean</p><script>console.log('fine'); console.warn('also fine')</script>",
        "bad.html": "<script>console.error('broken page')</script>",
        "throws.html": "<script>undefinedFunction()</script>",
        "missing.html": '<img src="nothere.png">',
    })
    problems = check_site.console_errors(site, chromium)
    by_page = {name: [p for p in problems if p.startswith(name + ":")] for name in
               ("index.html", "bad.html", "throws.html", "missing.html")}
    assert by_page["index.html"] == []
    assert any("console.error: broken page" in p for p in by_page["bad.html"])
    assert any("undefinedFunction" in p for p in by_page["throws.html"])
    assert any("nothere.png" in p for p in by_page["missing.html"])


def test_browser_reports_what_runs_past_its_card(tmp_path):
    """A long unwrapped line, a wide table and a wide image in the article
    are each found (the outermost element only); wrapped text and a figure
    scaled to its column pass."""
    chromium = check_site.find_chromium()
    if chromium is None:
        pytest.skip("no Chromium on this machine (apt-get install chromium); `make docs-check` needs it too")
    article = '<article class="bd-article" style="width: 600px">{}</article>'
    long_line = "x = " + "1 + " * 200 + "1"
    site = make_site(tmp_path, {
        "clean.html": article.format(f'<pre style="white-space: pre-wrap; overflow-wrap: anywhere">{long_line}</pre>'
                                     '<img src="data:," style="width: 2000px; max-width: 100%; height: 10px">'
                                     '<table style="width: 100%"><tr><td>a</td><td>b</td></tr></table>'),
        "pre.html": article.format(f'<div class="highlight"><pre style="overflow-x: auto">{long_line}</pre></div>'),
        "table.html": article.format('<table><tr>' + '<td style="white-space: nowrap">a wide cell of text</td>' * 12
                                     + '</tr></table>'),
        "image.html": article.format('<p><img src="data:," style="width: 900px; height: 10px"></p>'),
    })
    problems = check_site.console_errors(site, chromium)
    by_page = {name: [p for p in problems if p.startswith(name + ":")]
               for name in ("clean.html", "pre.html", "table.html", "image.html")}
    assert by_page["clean.html"] == []
    assert len(by_page["pre.html"]) == 1 and "scrolls or is cut" in by_page["pre.html"][0]
    assert "pre" in by_page["pre.html"][0]
    assert len(by_page["table.html"]) == 1 and "table" in by_page["table.html"][0]
    assert "past its card" in by_page["table.html"][0]
    assert len(by_page["image.html"]) == 1 and "img" in by_page["image.html"][0]
    assert "runs 300 px past its card" in by_page["image.html"][0]
