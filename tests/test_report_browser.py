"""The report pages in a real browser (headless Chromium, one process for
every test): each kind of page opens without a console error and asks for
nothing but itself, its figures are drawn, the animation advances and its
scrubber moves it, hover and click show a point's numbers.  A screenshot of
each page is kept in tests/screenshots/ for a person to look at.

``make test`` installs Debian's chromium when it is missing and sets
LOCOMOTOR_BROWSER_TESTS=required, so there a missing browser is a failure;
elsewhere these tests are skipped when no chromium is installed."""
import os
from pathlib import Path

import pytest

import report_pages as pages
from browser import Chromium, chromium_path

SCREENSHOTS = Path(__file__).resolve().parent / "screenshots"


@pytest.fixture(scope="module")
def browser():
    if chromium_path() is None:
        if os.environ.get("LOCOMOTOR_BROWSER_TESTS") == "required":
            pytest.fail("chromium is not installed (make test installs it: apt-get install chromium)")
        pytest.skip("chromium is not installed (make test installs it)")
    with Chromium() as b:
        yield b


@pytest.fixture(scope="module")
def tab(browser):
    return browser.new_page()


def opened(tab, path, shot: str):
    """Open ``path``, fail on any console error or request for anything else, keep a screenshot."""
    tab.open(path)
    tab.evaluate("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    assert tab.errors == []
    fetched = [u for u in tab.requests if not u.startswith("data:")]
    assert fetched == [Path(path).resolve().as_uri()]
    tab.screenshot(SCREENSHOTS / f"{shot}.png")
    assert (SCREENSHOTS / f"{shot}.png").stat().st_size > 10_000
    return tab


def drawn(tab, selector: str) -> int:
    """How many of the figures ``selector`` finds have a drawn, visible SVG of several elements."""
    return tab.evaluate(f"""Array.from(document.querySelectorAll({selector!r})).filter(f => {{
        const s = f.querySelector('svg'); if (!s) return false;
        const r = s.getBoundingClientRect();
        return r.width > 100 && r.height > 50 && s.querySelectorAll('*').length > 10; }}).length""")


def click_shows(tab, selector: str, pin: str) -> tuple[str, str]:
    """Click the middle element of ``selector``: (its data-info, what the pinned panel then says)."""
    return tuple(tab.evaluate(f"""(() => {{
        const all = document.querySelectorAll({selector!r}), el = all[Math.floor(all.length / 2)];
        const box = el.getBoundingClientRect(), x = box.x + box.width / 2, y = box.y + box.height / 2;
        el.dispatchEvent(new MouseEvent('mousemove', {{bubbles: true, clientX: x, clientY: y}}));
        const tip = document.querySelector('.lm-info');
        const shown = tip.style.display === 'block' ? tip.textContent : '';
        el.dispatchEvent(new MouseEvent('click', {{bubbles: true, clientX: x, clientY: y}}));
        return [el.getAttribute('data-info'), document.getElementById({pin!r}).textContent, shown];
    }})()"""))


def test_the_model_page_draws_its_figures_and_plays_the_gait(tab):
    _, path = pages.model_page()
    opened(tab, path, "model_slip")
    assert tab.evaluate("document.body.dataset.report") == "model"
    assert drawn(tab, '[data-figure="eigenvalues"], [data-figure="cobweb"], [data-figure="timeline"]') == 3
    assert tab.evaluate("document.querySelectorAll('.lm-player canvas').length") >= 1
    # the canvas has something drawn on it
    assert tab.evaluate("""(() => { const c = document.querySelector('.lm-player canvas');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let ink = 0; for (let i = 3; i < d.length; i += 4) if (d[i] > 0) ink++; return ink; })()""") > 500
    first = int(tab.evaluate("document.querySelector('.lm-player').dataset.frame"))
    later = int(tab.evaluate("""new Promise(r => setTimeout(
        () => r(document.querySelector('.lm-player').dataset.frame), 500))"""))
    assert later != first                        # it plays by itself
    n = int(tab.evaluate("document.querySelector('.lm-player').dataset.frames"))
    scrubbed = tab.evaluate(f"""(() => {{ const s = document.querySelector('.lm-player .lm-scrub');
        s.value = '{n // 2}'; s.dispatchEvent(new Event('input')); 
        return document.querySelector('.lm-player').dataset.frame; }})()""")
    assert int(scrubbed) == n // 2
    paused = tab.evaluate("""new Promise(r => setTimeout(
        () => r(document.querySelector('.lm-player').dataset.frame), 300))""")
    assert int(paused) == n // 2                 # the scrubber pauses it
    info, pinned, hover = click_shows(tab, ".lm-event", "pin-timeline")
    assert info.startswith("event ") and pinned == info == hover
    assert tab.errors == []


def test_the_reproduce_page_shows_its_table_green_and_red_and_its_figures(tab):
    _, path, code = pages.reproduce_page()
    assert code == 0
    opened(tab, path, "reproduce_dilmac_ch2")
    colours = tab.evaluate("""Object.fromEntries(Array.from(document.querySelectorAll('tr.agree, tr.disagree'))
        .map(tr => [tr.cells[0].textContent, getComputedStyle(tr.querySelector('td.status')).backgroundColor]))""")
    assert colours["theta at slope 0.004"] == "rgb(217, 242, 221)"      # green
    assert colours["phi at slope 0.004"] == "rgb(251, 220, 220)"        # red
    assert tab.evaluate("""Array.from(document.querySelectorAll('[data-figure] img'))
        .filter(i => i.complete && i.naturalWidth > 300).length""") == 2


def test_the_sweep_page_draws_its_heat_maps_and_shows_a_cell_on_click(tab):
    ds, path = pages.sweep_page()
    opened(tab, path, "sweep")
    assert drawn(tab, '[data-figure="verdict"], [data-figure="max_modulus"]') == 2
    assert tab.evaluate("document.querySelectorAll('[data-figure=\"verdict\"] .lm-cell').length") == ds["done"].size
    info, pinned, hover = click_shows(tab, '[data-figure="verdict"] .lm-cell', "pin-verdict")
    assert info.startswith("alpha = ") and "\nk = " in info and pinned == info == hover
    _, runs = pages.simulation_sweep_page()
    opened(tab, runs, "sweep_simulations")
    assert drawn(tab, '[data-figure="sim_outcome"], [data-figure="sim_time"]') == 2


def test_the_continuation_page_draws_the_diagram_and_shows_a_point_on_click(tab):
    branches, path = pages.continuation_page()
    opened(tab, path, "continuation")
    assert drawn(tab, '[data-figure="bifurcation"]') == 1
    assert tab.evaluate("document.querySelectorAll('.lm-point').length") == sum(len(b.points) for b in branches)
    info, pinned, hover = click_shows(tab, ".lm-special", "pin-bifurcation")
    assert ": " in info.splitlines()[0] and "gamma = " in info and pinned == info == hover


def test_a_page_without_a_gait_opens_cleanly_too(tab):
    _, path = pages.no_gait_page()
    opened(tab, path, "model_bar_robot")
    assert drawn(tab, '[data-figure="timeline"]') == 1
    assert tab.evaluate("document.querySelector('.no-gait').textContent").startswith("bar-robot has no default gait")
    first = tab.evaluate("document.querySelector('.lm-player').dataset.frame")
    assert tab.evaluate("""new Promise(r => setTimeout(
        () => r(document.querySelector('.lm-player').dataset.frame), 400))""") != first


def test_the_harness_sees_console_errors_exceptions_and_requests(tab, tmp_path):
    bad = tmp_path / "bad.html"
    bad.write_text("<!DOCTYPE html><html><body><img src='http://127.0.0.1:9/x.png'>"
                   "<script>console.error('boom'); throw new Error('oops');</script></body></html>")
    tab.open(bad)
    assert any("boom" in e for e in tab.errors) and any("oops" in e for e in tab.errors)
    assert "http://127.0.0.1:9/x.png" in tab.requests
