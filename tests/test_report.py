"""Report pages without a browser: the computed numbers are on the page,
nothing is fetched from the network, the reproduce table marks a value
outside its tolerance red, the CLI's exit codes and atomic writes."""
import math
import os
import re
from pathlib import Path
from html.parser import HTMLParser

import numpy as np
import pytest
from click.testing import CliRunner

import report_pages as pages

import locomotor as lm
from locomotor.cli import main
from locomotor.report import comparison_table, write_page
from locomotor.report.page import CSS, fmt
from locomotor.reproduce import ENTRIES
from locomotor.reproduce.comparisons import COMPARISONS, QUALITATIVE, Comparison, comparisons_of


class _Rows(HTMLParser):
    """(row class, [cell texts]) of every table row; elements with data-info."""

    def __init__(self):
        super().__init__()
        self.rows, self.infos, self._row, self._cell = [], [], None, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "data-info" in a:
            self.infos.append((tag, a))
        if tag == "tr":
            self._row = (a.get("class", ""), [])
        elif tag == "td" and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag == "td" and self._cell is not None:
            self._row[1].append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self.rows.append(self._row)
            self._row = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def parsed(text):
    p = _Rows()
    p.feed(text)
    return p


def assert_self_contained(text):
    """No address to fetch: no http(s) anywhere, every src a data: URI, no stylesheet or import."""
    assert not re.search(r"https?://", text)
    assert all(v.startswith("data:") for v in re.findall(r'\bsrc="([^"]*)"', text))
    assert "<link" not in text and "@import" not in text
    assert all(v.startswith("#") for v in re.findall(r"url\(([^)]*)\)", text))   # only the page's own clip paths


# ------------------------------------------------------------------ model pages
def test_the_model_page_shows_the_computed_gait_and_its_stability():
    rep, path = pages.model_page()
    text = path.read_text()
    # an independent computation of what the page must show
    rm = lm.ReturnMap("slip")
    fp = lm.find_fixed_point(rm, [0.96])
    st = lm.stability(rm, fp.z)
    assert fp.converged and abs(rep.fixed_point["y"] - fp.z[0]) < 1e-9
    assert fmt(fp.z[0], 12)[:10] in text                    # 0.940267144...
    assert fmt(complex(st.eigenvalues[0]), 10)[:8] in text  # -0.16130...
    assert f'data-verdict="{st.verdict}"' in text and st.verdict == "stable"
    # the characteristic time as what it is, never as a bare negative number
    ct = st.characteristic_time
    assert ct < 0 and f"{-ct:.6g} s (a perturbation along the slowest mode decays by a factor e" in text
    assert fmt(ct, 6) not in text
    # the parameters with units and where each default comes from
    for q in rm.model.params:
        assert f"<td>{q.name}</td>" in text and q.doc in text
    assert "N/m" in text and "touchdown angle" in text
    # the cobweb draws the map itself; the timeline has a band per mode visit and a tick per event
    assert 'data-figure="cobweb"' in text and "return map R(y)" in text
    assert text.count('class="lm-event"') == 9 and 'class="lm-mode"' in text
    assert 'class="lm-player"' in text
    assert_self_contained(text)


def test_a_section_of_several_coordinates_draws_one_coordinate_with_the_others_on_the_fixed_point():
    rep, path = pages.walker_page()
    text = path.read_text()
    assert rep.converged and rep.verdict == "stable"
    assert "with the others (theta_dot) held on the fixed point" in text
    assert fmt(rep.fixed_point["theta_dot"], 12) in text


def test_a_model_without_a_gait_says_so_and_shows_its_simulation():
    rep, path = pages.no_gait_page()
    text = path.read_text()
    model = lm.get_model("bar-robot")
    assert rep.fixed_point is None and rep.outcome == "fell"
    assert "has no default gait" in text and model.no_gait_reason.split(";")[0] in text.replace("&#x27;", "'")
    assert 'data-figure="timeline"' in text and "outcome <b>fell</b>" in text


# ------------------------------------------------------------------ reproduce pages
def test_the_reproduce_table_marks_a_value_outside_its_tolerance_red():
    made_up = [
        Comparison("inside", 1.03, 1.034, 0.005),
        Comparison("outside", 1.03, 1.04, 0.005),
        Comparison("inside the range", (0.45, 0.55), 0.5, 0.0),
        Comparison("above the range", (0.45, 0.55), 0.6, 0.0),
        Comparison("claim that holds", "it hops", "it hops", QUALITATIVE, True),
        Comparison("claim that fails", "it hops", "it falls", QUALITATIVE, False),
        Comparison("not computed", 2.0, None, 0.1),
    ]
    rows = [r for r in parsed(comparison_table([c.as_dict() for c in made_up])).rows if r[1]]
    status = {cells[0]: (cls, cells[5]) for cls, cells in rows}
    assert status == {"inside": ("agree", "agrees"), "outside": ("disagree", "differs"),
                      "inside the range": ("agree", "agrees"), "above the range": ("disagree", "differs"),
                      "claim that holds": ("agree", "agrees"), "claim that fails": ("disagree", "differs"),
                      "not computed": ("disagree", "differs")}
    assert made_up[3].difference == pytest.approx(0.05) and made_up[2].difference == 0.0
    assert made_up[1].difference == pytest.approx(0.01)
    red = re.search(r"tr\.disagree td\.status\{([^}]*)\}", CSS)
    assert red and "#fbdcdc" in red.group(1)


def test_every_reproduction_declares_its_comparisons():
    assert set(COMPARISONS) == set(ENTRIES)


def test_the_comparisons_of_a_reproduction_come_from_its_own_numbers():
    result, _, code = pages.reproduce_page()
    assert code == 0
    by_name = {c.name: c for c in comparisons_of("dilmac-ch2", result)}
    assert [c["name"] for c in result["comparisons"]] == list(by_name)
    theta = by_name["theta at slope 0.004"]
    assert theta.paper == 0.1534 and theta.computed == result["fixed_point"]["theta"] and theta.ok
    # the thesis's phi = 0.33 is not 2 theta: red, with the reason
    phi = by_name["phi at slope 0.004"]
    assert not phi.ok and abs(phi.computed - 2 * result["fixed_point"]["theta"]) < 1e-12 and "2 theta" in phi.note


@pytest.mark.app_a_grid
def test_the_akh_comparisons_hold_on_a_small_grid():
    from locomotor.reproduce.akh import akh_table1, slip_policy_map

    table = akh_table1(None, backend="reference", grid={"t_c": (2.0,), "duty": (0.45,), "phi_s": (0.3, 1.0),
                                                        "phi_o": (-0.4, -0.1, 0.0, 0.4)},
                       zeta_grid=[0.82, 0.85, 0.875], plots=False)
    c = {x.name: x for x in comparisons_of("akh-table1", table)}
    assert c["max | |det DR| - Table 1 |"].computed == table["max_abs_difference"] < 1e-7
    assert c["max | |det DR| - Table 1 |"].ok and c["pairs Table 2 disallows never occur"].ok
    policy = slip_policy_map(None, ks=(0.5, 2.0), omegas=(14.0,), backend="reference")   # scipy: nothing to compile
    assert all(x.ok for x in comparisons_of("slip-policy-map", policy))


def test_the_bar_robot_comparisons_read_table_5_3():
    result = ENTRIES["dilmac-ch5"].function()(None)
    c = {x.name: x for x in comparisons_of("dilmac-ch5", result)}
    beta = c["initial beta_f [deg]"]
    assert beta.paper == 151.97 and beta.computed == result["runs"]["table-5.3"]["beta_f0_deg"] and beta.ok


def test_reproduce_html_writes_the_table_and_the_figures():
    result, path, code = pages.reproduce_page()
    text = path.read_text()
    rows = {cells[0]: cls for cls, cells in parsed(text).rows if cells}
    assert rows["theta at slope 0.004"] == "agree" and rows["phi at slope 0.004"] == "disagree"
    assert len(rows) == len(result["comparisons"])
    for name in ("fig2.6_theta.png", "fig2.7_phi.png"):
        assert re.search(rf'<img alt="{re.escape(name)}" src="data:image/png;base64,[A-Za-z0-9+/=]{{1000,}}"', text)
    assert f"{result['fixed_point']['theta_dot']:.10g}" in text
    assert_self_contained(text)


# ------------------------------------------------------------------ sweep and continuation pages
def test_the_sweep_page_has_a_cell_per_point_with_its_numbers():
    ds, path = pages.sweep_page()
    text = path.read_text()
    infos = [a["data-info"] for tag, a in parsed(text).infos if a.get("class") == "lm-cell"]
    maps = re.findall(r'data-figure="([a-z_]+)" data-pin', text)
    assert maps[:2] == ["verdict", "max_modulus"] and len(infos) == len(maps) * ds["done"].size
    k, alpha = ds["k"].values, ds["alpha"].values
    fp = ds["fixed_point"].values[..., 0]
    verdict = ds["verdict"].values
    stable = np.argwhere(verdict == 0)
    assert len(stable) > 0 and np.any(verdict == 1) and np.any(verdict == -1)
    i, j = stable[0]
    cell = next(s for s in infos if f"k = {k[i]:.8g}" in s and f"alpha = {alpha[j]:.8g}" in s)
    assert "verdict: stable" in cell and f"y = {fp[i, j]:.10g}" in cell
    assert f"max |lambda| = {ds['max_modulus'].values[i, j]:.8g}" in cell
    assert f"abs_det = {ds['abs_det'].values[i, j]:.8g}" in cell and "outcome" not in maps
    failed = next(s for s in infos if "verdict: no fixed point" in s)
    assert "y = " not in failed and "max |lambda|" not in failed     # Newton's last iterate is not shown
    assert_self_contained(text)


def test_a_sweep_of_simulations_maps_their_outcomes_and_times():
    ds, path = pages.simulation_sweep_page()
    text = path.read_text()
    assert sorted(re.findall(r'data-figure="([a-z_]+)" data-pin', text)) == ["sim_outcome", "sim_time"]
    infos = [a["data-info"] for tag, a in parsed(text).infos if a.get("class") == "lm-cell"]
    meanings = dict(zip(ds["sim_outcome"].attrs["flag_values"], ds["sim_outcome"].attrs["flag_meanings"].split()))
    for j, alpha in enumerate(ds["alpha"].values):
        cell = next(s for s in infos if s.startswith(f"alpha = {alpha:.8g}"))
        assert f"sim_outcome: {meanings[int(ds['sim_outcome'].values[j])]}" in cell
        assert f"sim_time = {ds['sim_time'].values[j]:.8g}" in cell
    assert len(set(ds["sim_outcome"].values.tolist())) > 1       # some fall, some run on


def test_the_continuation_page_marks_the_period_doubling_with_its_numbers():
    branches, path = pages.continuation_page()
    text = path.read_text()
    pd = branches[0].special("period-doubling")[0]
    assert abs(pd.param - 0.0150884) < 1e-6      # Garcia et al. 1998: 0.0151
    assert fmt(pd.param, 12) in text
    # every point of every orbit has its numbers (points closer than a few pixels share one target)
    parts = [part for tag, a in parsed(text).infos for part in a["data-info"].split("\n\n")]
    assert sum(1 for s in parts if s.startswith("period-")) == sum(len(b.points) * b.period for b in branches)
    assert any(s.startswith("PD: period-doubling") and f"gamma = {pd.param:.12g}" in s for s in parts)
    assert_self_contained(text)


# ------------------------------------------------------------------ the command line
def test_report_cli_writes_the_page_and_exits_0(tmp_path):
    out = tmp_path / "deep" / "walker.html"
    res = CliRunner().invoke(main, ["report", "simplest-walker", "-p", "gamma=0.01", "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    assert out.exists() and '"verdict": "stable"' in res.stdout
    assert oct(out.stat().st_mode & 0o777) == "0o644"


def test_no_fixed_point_still_writes_the_page_and_exits_5(tmp_path):
    out = tmp_path / "steep.html"
    res = CliRunner().invoke(main, ["report", "slip", "-p", "alpha=85", "--out", str(out)])
    assert res.exit_code == 5, res.output
    text = out.read_text()
    assert "No fixed point found from the model's default guess" in text and 'data-figure="timeline"' in text
    assert "data-verdict" not in text


def test_continue_and_report_sweep_write_their_pages(tmp_path):
    out = tmp_path / "walker.html"
    res = CliRunner().invoke(main, ["continue", "simplest-walker", "gamma", "--from", "0.012", "--to", "0.0155",
                                    "--guess", "theta=0.22", "--guess", "theta_dot=-0.22", "--html", str(out), "--json"])
    assert res.exit_code == 0, res.output
    text = out.read_text()
    assert "PD: period-doubling" in text and 'data-figure="bifurcation"' in text
    _, store = pages.sweep_store()
    res = CliRunner().invoke(main, ["report-sweep", str(store), "--x", "k", "--out", str(tmp_path / "map.html")])
    assert res.exit_code == 0, res.output
    assert "k [N/m]" in (tmp_path / "map.html").read_text()


@pytest.mark.parametrize("args, message", [
    (["report", "slip", "-p", "k=-1"], "'k' = -1.0 is out of range"),
    (["report", "nothing"], "unknown model"),
    (["report", "slip", "--section", "nowhere"], "nowhere"),
    (["report", "slip", "--returns", "0"], "--returns"),
    (["report-sweep", ".", "--select", "k"], "must look like NAME=VALUE"),
])
def test_report_bad_input_is_one_line_and_exit_2(tmp_path, args, message):
    res = CliRunner().invoke(main, args + ["--out", str(tmp_path / "r.html")])
    assert res.exit_code == 2, res.output
    assert message in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "r.html").exists()


def test_an_output_path_that_cannot_be_written_is_refused_before_computing(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    res = CliRunner().invoke(main, ["report", "slip", "--out", str(blocker / "r.html")])
    assert res.exit_code == 2 and "--out" in res.stderr


def test_a_page_that_cannot_be_written_is_kept_and_the_exit_is_6(tmp_path, monkeypatch):
    import locomotor.cli as cli

    target = tmp_path / "r.html"

    def full_disk(text, path):
        # the page is written to a temporary file beside its target, then renamed
        if Path(path).parent == target.parent:
            raise OSError(28, "No space left on device")
        return write_page(text, path)

    monkeypatch.setattr(cli, "write_page", full_disk)
    res = CliRunner().invoke(main, ["report", "simplest-walker", "--out", str(target)])
    assert res.exit_code == 6, res.output
    kept = res.stderr.rsplit("kept the output in ", 1)[1].strip()
    assert "locomotor report: simplest-walker" in open(kept).read()
    os.unlink(kept)


def test_reproduce_html_is_written_when_the_figures_cannot_be(tmp_path, monkeypatch):
    import shutil

    real_copy = shutil.copyfile

    def no_room_for_figures(src, dst, *args, **kwargs):
        if str(dst).endswith(".png"):
            raise OSError(28, "No space left on device")
        return real_copy(src, dst, *args, **kwargs)

    monkeypatch.setattr(shutil, "copyfile", no_room_for_figures)
    page_path = tmp_path / "ch2.html"
    res = CliRunner().invoke(main, ["reproduce", "dilmac-ch2", "--out-dir", str(tmp_path / "out"), "--html",
                                    str(page_path)])
    assert res.exit_code == 6, res.output
    kept = Path(res.stderr.split("kept in ", 1)[1].split()[0].rstrip(";"))
    text = page_path.read_text()
    assert 'class="disagree"' in text and "phi at slope 0.004" in text   # the numbers are on the page
    assert sorted(p.name for p in kept.rglob("*.png")) == ["fig2.6_theta.png", "fig2.7_phi.png"]
    shutil.rmtree(kept)


def test_write_page_replaces_atomically_and_leaves_nothing_behind(tmp_path, monkeypatch):
    path = tmp_path / "page.html"
    write_page("old", path)

    def no_rename(src, dst):
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(os, "replace", no_rename)
    with pytest.raises(OSError):
        write_page("new", path)
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["page.html"]


def test_fmt_marks_missing_numbers():
    assert fmt(None) == fmt(math.nan) == "—" and fmt(complex(1, -2), 3) == "1-2j" and fmt(3) == "3"


def test_model_description_shows_no_raw_markup():
    from locomotor.report.model_page import _description_html

    html = _description_html("Flight (``x``, ``y``):\n\n.. math::\n\n    \\ddot{y} = -g\n\n"
                             "Stance::\n\n    m y'' = k (L0 - l) y / l\n\nthen <lift-off>.")
    assert "``" not in html and ".. math::" not in html and "::" not in html
    assert "<p>Flight (<code>x</code>, <code>y</code>):</p>" in html
    assert '<pre style="white-space: pre-wrap">\\ddot{y} = -g</pre>' in html
    assert "<p>Stance:</p>" in html and "m y&#x27;&#x27; = k (L0 - l) y / l</pre>" in html
    assert "<p>then &lt;lift-off&gt;.</p>" in html
