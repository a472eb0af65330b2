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

import numpy as np
import pytest

import report_pages as pages
from browser import Chromium, chromium_path
from locomotor.analysis.robustness import BASIN_LABELS
from locomotor.report.robustness_pages import BASIN_COLOURS

pytestmark = pytest.mark.browser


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
    # every point of every orbit has a target (those a few pixels apart share one, their numbers joined)
    parts = tab.evaluate("""Array.from(document.querySelectorAll('[data-figure="bifurcation"] [data-info]'))
        .flatMap(p => p.getAttribute('data-info').split('\\n\\n'))""")
    assert sum(p.startswith("period-") for p in parts) == sum(len(b.points) * b.period for b in branches)
    info, pinned, hover = click_shows(tab, ".lm-special", "pin-bifurcation")
    assert ": " in info.splitlines()[0] and "gamma = " in info and pinned == info == hover


def test_the_cascade_page_draws_what_the_png_draws_and_every_target_is_reachable(tab):
    """The issue's walker cascade (period 1, 2, 4): the page draws as many curves as the PNG, every
    point of each orbit (checked against the orbit run afresh), filled special-point squares, labels
    that do not overlap, and a pointer at the centre of any hover target reaches that target."""
    branches, path, ax = pages.cascade_page()
    assert [b.period for b in branches] == [1, 2, 4]
    opened(tab, path, "continuation_cascade")
    png_curves = [line for line in ax.lines if line.get_gid() == "lm-curve"]
    page_curves = tab.evaluate("document.querySelectorAll('polyline.lm-curve').length")
    assert page_curves == len(png_curves) >= 1 + 2 + 4
    for b, branch in enumerate(branches):
        colour = {1: "#111", 2: "#36c", 4: "#c63"}[branch.period]
        last = branch.points[-1]
        orbit = branch.rmap.with_params(gamma=last.param).orbit(last.z)[:, 0] if branch.period > 1 else [last.z[0]]
        ends = [line.get_ydata()[-1] for line in png_curves if line.get_color() == colour
                and line.get_xdata()[-1] == last.param]
        assert len(orbit) == branch.period
        for theta in orbit:     # every point of the orbit ends a curve of its branch's colour
            assert min(abs(e - theta) for e in ends) < 1e-9, (branch.period, theta, ends)
        svg_ends = tab.evaluate(f"""Array.from(document.querySelectorAll('polyline.lm-curve'))
            .filter(p => p.getAttribute('stroke') === {colour!r}).length""")
        assert svg_ends == len([line for line in png_curves if line.get_color() == colour])
    fills = tab.evaluate("Array.from(document.querySelectorAll('.lm-special')).map(r => r.getAttribute('fill'))")
    n_special = sum(len(b.special_points) * b.period for b in branches)
    assert 0 < len(fills) <= n_special and "none" not in fills
    assert tab.overlapping(".lm-label") == []
    assert tab.evaluate("document.querySelectorAll('.lm-label').length") == n_special
    assert tab.unreachable() == []
    assert tab.overflowing() == []
    info, pinned, hover = click_shows(tab, ".lm-special", "pin-bifurcation")
    assert pinned == info == hover


def test_the_walker_cobweb_converges_and_says_where_it_starts(tab):
    """``report simplest-walker``: stable (|lambda| 0.589); its cobweb starts on the slowest eigenvector
    close enough that all 12 returns stay defined and converge (it showed a fall after 2 returns)."""
    import locomotor as lm

    rep, path = pages.walker_default_page()
    assert rep.verdict == "stable" and abs(max(abs(e) for e in rep.eigenvalues) - 0.589) < 1e-3
    opened(tab, path, "model_walker_default")
    assert drawn(tab, '[data-figure="cobweb"]') == 1
    words = tab.evaluate("document.querySelector('#cobweb .note').textContent")
    assert "all 12 returns stay defined" in words and "(the iterates converge)" in words
    c = rep.cobweb
    assert c["returns"] == 12 and c["last_distance"] < 1e-3 * c["first_distance"]
    # the start, rebuilt from the page's numbers, converges when iterated afresh
    rm = lm.ReturnMap("simplest-walker")
    st = lm.stability(rm, list(rep.fixed_point.values()))
    values, vectors = np.linalg.eig(st.jacobian)
    v = np.real(vectors[:, np.argmax(np.abs(values))])
    v = v / np.max(np.abs(v)) * (1 if v[0] >= 0 else -1)
    assert abs(complex(values[np.argmax(np.abs(values))]) - c["eigenvalue"]) < 1e-9
    it = rm.iterate(st.z + c["delta"] * v, 12)
    assert it.completed == 12 and np.max(np.abs(it.z[-1] - st.z)) < 1e-3 * c["delta"]
    assert tab.overflowing() == []


def test_the_sweep_maps_have_a_colour_bar_centred_on_one(tab):
    """max |lambda| and |det DR| on a log scale centred on 1: a colour bar with its unit, cells below 1
    blue and above 1 red (a linear scale from the minimum painted the map one colour)."""
    ds, path = pages.sweep_page()
    opened(tab, path, "sweep_colour_bar")
    for figure in ("max_modulus", "abs_det"):
        bar = tab.evaluate(f"""(() => {{ const f = document.querySelector('[data-figure="{figure}"]');
            const b = f.querySelector('.lm-colour-bar'); if (!b) return null;
            const r = b.getBoundingClientRect();
            return [r.width, r.height, Array.from(f.querySelectorAll('text')).map(t => t.textContent)]; }})()""")
        assert bar is not None and bar[0] > 10 and bar[1] > 100
        assert "1" in bar[2] and any("log scale, white at 1" in t for t in bar[2])
    cells = tab.evaluate("""Array.from(document.querySelectorAll('[data-figure="max_modulus"] .lm-cell'))
        .map(c => [c.getAttribute('data-info'), c.getAttribute('fill')])""")
    below = above = 0
    for info, fill in cells:
        line = next((s for s in info.splitlines() if s.startswith("max |lambda| = ")), None)
        if line is None:
            continue
        value = float(line.split("= ")[1])
        r, b = int(fill[1:3], 16), int(fill[5:7], 16)
        if value < 0.95:
            assert b > r, (value, fill)
            below += 1
        elif value > 1.05:
            assert r > b, (value, fill)
            above += 1
    assert below and above
    titles = tab.evaluate("Array.from(document.querySelectorAll('section h2')).map(h => h.textContent)")
    assert not any(t in ("max_modulus", "abs_det") for t in titles)
    assert tab.overflowing() == []
    assert tab.unreachable() == []


def test_the_model_page_has_reachable_targets_round_ticks_and_no_overflow(tab):
    _, path = pages.model_page()
    opened(tab, path, "model_slip")
    assert tab.unreachable() == []
    assert tab.overflowing() == []
    ticks = tab.evaluate("""Array.from(document.querySelectorAll('[data-figure="timeline"] text'))
        .map(t => t.textContent)""")
    assert "t [s]" in ticks and "0.2" in ticks and "0.1515" not in ticks
    for lane in ("touchdown", "liftoff", "apex"):
        assert lane in ticks


def test_the_reproduce_and_continuation_pages_fit_their_cards(tab):
    _, path, _ = pages.reproduce_page()
    opened(tab, path, "reproduce_dilmac_ch2")
    assert tab.overflowing() == []
    _, path = pages.continuation_page()
    opened(tab, path, "continuation")
    assert tab.overflowing() == []
    assert tab.unreachable() == []


def test_a_page_without_a_gait_opens_cleanly_too(tab):
    _, path = pages.no_gait_page()
    opened(tab, path, "model_bar_robot")
    assert drawn(tab, '[data-figure="timeline"]') == 1
    assert tab.evaluate("document.querySelector('.no-gait').textContent").startswith("bar-robot has no default gait")
    assert tab.overflowing() == [] and tab.unreachable() == []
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


def test_the_basin_page_draws_its_map_legend_and_fixed_point_and_shows_a_cell_on_click(tab):
    b, path = pages.basin_page()
    opened(tab, path, "basin_walker")
    assert tab.evaluate("document.body.dataset.report") == "basin"
    assert drawn(tab, '[data-figure="basin"], [data-figure="returns"]') == 2
    assert tab.evaluate("document.querySelectorAll('[data-figure=\"basin\"] .lm-cell').length") == b.label.size
    # the legend as the reader sees it: the outcomes the grid has, each with its count, and no other
    shown = tab.evaluate("""Object.fromEntries(Array.from(document.querySelectorAll('#basin .lm-legend'))
        .map(s => [s.dataset.label, s.textContent.trim()]))""")
    present = {k: v for k, v in b.counts().items() if v}
    assert set(shown) == set(present) and "undecided" not in shown
    assert all(text.endswith(f"({present[k]})") for k, text in shown.items())
    # the cells of each colour are as many as the legend says
    colours = tab.evaluate("""Array.from(document.querySelectorAll('[data-figure="basin"] .lm-cell'))
        .map(c => c.getAttribute('fill'))""")
    for k, name in BASIN_LABELS.items():
        assert colours.count(BASIN_COLOURS[k]) == present.get(name, 0), name
    # the star sits inside the map's frame, on the cell of the grid point nearest the fixed point
    star, cell = tab.evaluate("""(() => {
        const s = document.querySelector('[data-figure="basin"] .lm-fixed-point').getBoundingClientRect();
        const x = s.x + s.width / 2, y = s.y + s.height / 2;
        const under = Array.from(document.querySelectorAll('[data-figure="basin"] .lm-cell')).find(c => {
            const r = c.getBoundingClientRect(); return x >= r.left && x < r.right && y >= r.top && y < r.bottom; });
        return [[x, y], under ? under.getAttribute('data-info') : null]; })()""")
    i = int(np.argmin(np.abs(b.axes[0] - b.fixed_point[0])))
    j = int(np.argmin(np.abs(b.axes[1] - b.fixed_point[1])))
    assert cell is not None and cell.startswith(f"theta = {b.axes[0][i]:.8g}\ntheta_dot = {b.axes[1][j]:.8g}\n")
    info, pinned, hover = click_shows(tab, '[data-figure="basin"] .lm-cell', "pin-basin")
    assert info.startswith("theta = ") and ("converges" in info or "fails at return" in info)
    assert pinned == info == hover
    assert tab.errors == []


def test_the_viability_page_draws_its_maps_and_shows_a_cell_on_click(tab):
    v, path = pages.viability_page()
    opened(tab, path, "viability_slip")
    assert tab.evaluate("document.body.dataset.report") == "viability"
    assert drawn(tab, '[data-figure="actions"], [data-figure="kernel"]') == 2
    assert tab.evaluate("document.querySelectorAll('[data-figure=\"actions\"] .lm-cell').length") == v.next_index.size
    shown = tab.evaluate("""Array.from(document.querySelectorAll('#actions .lm-legend')).map(s => s.dataset.label)""")
    assert "viable: leads into the kernel" in shown and "fails at once" in shown and "leaves the grid" in shown
    info, pinned, hover = click_shows(tab, '[data-figure="kernel"] .lm-cell', "pin-kernel")
    assert info.startswith("y = ") and "kernel" in info and pinned == info == hover
    assert tab.errors == []
