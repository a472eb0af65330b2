"""The documentation's generated pages (docs/_ext/locomotor_pages.py): the
cache key, the citations and a model page built from a computed record."""
from __future__ import annotations

import ast
import importlib.util
import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "docs" / "_ext"))     # the extensions import each other
spec = importlib.util.spec_from_file_location("locomotor_pages", ROOT / "docs" / "_ext" / "locomotor_pages.py")
pages = importlib.util.module_from_spec(spec)
sys.modules["locomotor_pages"] = pages
spec.loader.exec_module(pages)


def _key(source: str) -> str:
    return ast.dump(pages._without_docstrings(ast.parse(source)))


def test_cache_key_ignores_docstrings_and_comments_but_not_code():
    base = 'def f(x):\n    """Doc."""\n    return x + 1\n'
    assert _key(base) == _key('def f(x):\n    """Other words |lambda|."""\n    # a comment\n    return x + 1\n')
    assert _key(base) == _key("def f(x):\n    return x + 1\n")
    assert _key(base) != _key('def f(x):\n    """Doc."""\n    return x + 2\n')
    assert _key('class A:\n    """Doc."""\n') == _key("class A:\n    pass\n")


def test_citations_by_short_name_and_by_author_and_year():
    refs = dict(pages._references())
    assert {"AKH-factored", "AKH-clock", "Dilmac-thesis", "RHex", "Steinkamp-hopper"} <= set(refs)
    cited = [short for short, _ in pages._cited("Seyfarth, Geyer, Guenther & Blickhan (J. Biomech. 2002); "
                                                 "AKH-factored sec. 3")]
    assert cited == ["AKH-factored", "Seyfarth et al. 2002"]
    assert pages._cited("Seyfarth 1999") == []


def test_model_page_from_a_computed_record(tmp_path):
    import locomotor as lm

    record = json.loads(json.dumps(pages._clean({**pages._model_record("rimless-wheel", tmp_path), "ok": True})))
    assert (tmp_path / "modes.svg").read_text().lstrip().startswith("<?xml")
    assert (tmp_path / "trajectory.png").stat().st_size > 1000
    rm = lm.ReturnMap("rimless-wheel")
    fp = lm.find_fixed_point(rm, rm.default_guess())
    assert record["fixed_point"]["converged"]
    assert math.isclose(record["fixed_point"]["z"][0], fp.z[0], rel_tol=1e-12)
    text = pages._model_page("rimless-wheel", record, tmp_path, None)
    model = lm.get_model("rimless-wheel")
    for p in model.params:                             # every parameter with its unit and range
        assert f"| `{p.name}` | {p.default:.8g} |" in text and pages._md_escape(p.range_text()) in text
    eig = record["stability"]["eigenvalues"][0]
    assert f"{eig[0]:.10g} {eig[1]:+.10g}j" in text
    assert f"verdict **{record['stability']['verdict']}**" in text
    assert "McGeer 1990" in text                       # its sources, from references.md
    # the run drawn by locomotor.viz, inline (the site stays self-contained)
    n = record["animation"]["frames"]
    assert n > 10 and f'data-frames="{n}"' in text and '<script type="application/json" class="lm-frames">' in text
    assert text.index("## Animation") > text.index("## Figure") and "```{raw} html" in text


def test_gallery_page_says_a_reduced_run_and_shows_the_comparisons():
    from locomotor.reproduce.comparisons import QUALITATIVE, Comparison

    rows = [Comparison("share of runs passing A1", 0.2876, 0.0, 0.005, note="a|b").as_dict(),
            Comparison("apex correlation above 0.85", "r > 0.85", "z 0.919", QUALITATIVE, True).as_dict()]
    record = {"ok": True, "seconds": 4.1, "report": "the report", "figures": [], "result": {"comparisons": rows}}
    text = pages._entry_page("akh-clock-grid", record)
    assert "**A reduced configuration** (`grid_size=(1, 2, 3, 3)`" in text and "(../../akh_clock.md)" in text
    assert "| share of runs passing A1 | 0.2876 | 0 | 0.005 | **no** | a\\|b |" in text
    assert "| apex correlation above 0.85 | r > 0.85 | z 0.919 | qualitative | yes |  |" in text
    assert "A reduced configuration" not in pages._entry_page("dilmac-ch2", record)
    # the verdict, from the rows: one of the two is outside its tolerance
    assert "**disagrees (1 of 2 rows outside tolerance)**." in text
    rows[0]["agrees"] = True
    assert "**agrees (2 of 2)**: every row" in pages._entry_page("dilmac-ch2", record)
    assert pages._verdict({"ok": True, "result": {}}) == "no paper numbers compared"
    assert pages._verdict({"ok": False}) == "failed to run"


def test_report_text_loses_rst_literal_marks():
    record = {"ok": True, "seconds": 1.0, "report": "fixed point of ``slip`` on ``apex``: |lambda| 0.5",
              "figures": [], "result": {}}
    text = pages._entry_page("dilmac-ch2", record)
    assert "fixed point of slip on apex: |lambda| 0.5" in text and "``slip``" not in text


def test_table_cells_escape_markup_outside_code_spans_only():
    assert pages._md_escape("k_rec in ``slip(policy=...)``, |x| <= 1") == "k\\_rec in `slip(policy=...)`, \\|x\\| &lt;= 1"
    assert pages._md_escape("`x_new.psi` *a*") == "`x_new.psi` \\*a\\*"


def test_docstring_becomes_headings_and_rst_with_math_and_escaped_bars():
    doc = """Intro with |lambda| and ``|x|``.

    Equations
    ---------
    Stance:

    .. math::

        |v| = \\sqrt{x^2}

    Literal::

        a | b
    """
    page = pages._rst_sections(doc, 3)
    text = "\n".join(page)
    assert page[:2] == ["```{eval-rst}", "Intro with \\|lambda\\| and ``|x|``."]
    assert "### Equations" in page
    assert "\n    |v| = \\sqrt{x^2}\n" in text and "\n    a | b\n" in text   # blocks untouched
    assert text.count("```{eval-rst}") == 2


def test_model_page_typesets_the_docstring_equations(tmp_path):
    record = {"model": "slip", "ok": True, "no_gait_reason": "not computed here"}
    text = pages._model_page("slip", record, tmp_path, None)
    assert "## The model" in text and "```{eval-rst}" in text and "```text" not in text
    assert ".. math::" in text and "m \\ddot{x} = k (L_0 - l) \\frac{x - x_f}{l}" in text
    # slip's file docstring is the model's: said once
    assert "## The model file" not in text and text.count("Flight (ballistic)") == 1


def test_model_without_a_gait_states_its_reason(tmp_path):
    import locomotor as lm

    reason = lm.get_model("bar-robot").no_gait_reason
    record = {"model": "bar-robot", "ok": True, "no_gait_reason": reason}
    text = pages._model_page("bar-robot", record, tmp_path, None)
    assert "No gait is computed: " in text and "Fixed point" not in text
    # a hand-written page is merged in (rhex's, here with a record that has no gait)
    record = {"model": "rhex", "ok": True, "no_gait_reason": reason}
    text = pages._model_page("rhex", record, tmp_path, pages._handwritten_model_pages().get("rhex"))
    assert "```{include} ../../models/rhex.md" in text


def test_api_reference_by_task_without_constants_or_reexported_modules():
    import locomotor as lm

    rows = pages.api_names()
    where = {(w, n): task for task, w, n in rows}
    assert len(where) == len(rows)                       # each name once
    assert {task for task, _, _ in rows} == {heading for heading, _, _ in pages.API_TASKS}
    assert ("locomotor.plots", "pyplot") not in where and ("locomotor.model", "INT64_MAX") not in where
    assert not any(n.isupper() for _, _, n in rows)      # no constants or vocabularies
    assert where[("locomotor", "simulate")] == "Running" and where[("locomotor", "Model")] == "Models"
    assert where[("locomotor", "stability")] == "Maps and stability"
    assert where[("locomotor", "continuation")] == "Continuation"
    assert where[("locomotor", "plot_sweep")] == "Sweeps" and where[("locomotor", "sweep")] == "Sweeps"
    assert where[("locomotor.viz", "frames")] == "Plots and reports"
    assert where[("locomotor", "LocomotorRuntimeError")] == "Running"
    assert {n for w, n in where if w == "locomotor"} == set(lm.__all__)
    text = pages._api_page()
    assert text.index("## Models") < text.index("## Running") < text.index("## Plots and reports")
    assert "   pyplot\n" not in text and "INT64_MAX" not in text


def test_guide_examples_show_their_output_and_figures(tmp_path, monkeypatch):
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    import guide_outputs

    monkeypatch.setattr(pages, "CACHE", tmp_path / "cache")
    monkeypatch.setattr(pages, "GENERATED", tmp_path / "docs" / "generated")
    monkeypatch.setattr(pages, "DOCS", tmp_path / "docs")
    text = ("# Page\n\n```python\nx = 6 * 7\nprint('x is', x)\n```\n\nthen\n\n```python\n"
            "import matplotlib.pyplot as plt\nplt.plot([0, 1], [x, x])\nprint(x + 1)\n```\n\n```sh\necho no\n```\n")
    warnings = []
    page = guide_outputs.with_outputs("guide/page", text, warnings.append)
    assert warnings == []
    first, second = page.split("then")
    assert "```{code-block} text" in first and "\nx is 42\n" in first     # the block's own output, after it
    assert "\n43\n" in second and "x is 42" not in second                  # the namespace carries over
    image = "../generated/guide/guide-page/figure-1-1.png"
    assert f"![figure-1-1.png]({image})" in second
    assert (tmp_path / "docs" / "guide" / image).resolve().stat().st_size > 1000
    assert page.endswith("```sh\necho no\n```\n")                          # other languages do not run
    broken = guide_outputs.with_outputs("guide/broken", "```python\nraise ValueError('no')\n```\n", warnings.append)
    assert broken.startswith("```python") and "ValueError: no" in warnings[0]
    # cached: a second build runs nothing (the record is read back)
    monkeypatch.setattr(guide_outputs, "_run_page", lambda *a: (_ for _ in ()).throw(AssertionError("ran")))
    assert guide_outputs.with_outputs("guide/page", text, warnings.append) == page


def _code_keys():
    import code_keys

    return code_keys


def test_code_read_through_an_alias_is_traced_to_the_module_that_defines_it():
    keys = _code_keys()
    assert keys.roots_of_source("import locomotor as lm\nrm = lm.ReturnMap('slip')\nlm.plots.save\n") == \
        {"locomotor.analysis.returnmap", "locomotor.plots"}
    assert keys.roots_of_source("from locomotor import simulate, find_fixed_point\nsimulate\nfind_fixed_point\n") \
        == {"locomotor.simulate", "locomotor.analysis.stability"}
    # imported only to be re-exported: no dependency
    assert keys.roots_of_source("from locomotor import simulate\n__all__ = ['simulate']\n") == set()


def test_an_entry_depends_on_its_own_reproduction_not_on_the_others():
    keys = _code_keys()
    dilmac = keys.closure({"locomotor.reproduce.dilmac"})
    assert {"locomotor.engine.codegen", "locomotor.model", "locomotor.models.slip"} <= set(dilmac)
    # get_model imports every registered model by name
    assert {f"locomotor.models.{m}" for m in ("rhex", "bslip", "steinkamp_hopper")} <= set(dilmac)
    assert not {"locomotor.reproduce.steinkamp", "locomotor.reproduce.akh", "locomotor.cli"} & set(dilmac)


def test_cache_keys_change_with_the_code_an_item_runs_only(monkeypatch):
    keys = _code_keys()
    names = [("gallery", "steinkamp-fig9"), ("gallery", "dilmac-ch2"), ("gallery", "akh-fig2"),
             ("models", "slip")]
    before = {n: pages.item_key(*n) for n in names}
    real = keys._module_record

    def edited(module):
        def record(name):
            r = real(name)
            return {**r, "code": r["code"] + "edited"} if name == module else r
        return record

    monkeypatch.setattr(keys, "_module_record", edited("locomotor.reproduce.steinkamp"))
    after = {n: pages.item_key(*n) for n in names}
    assert [n for n in names if after[n] != before[n]] == [("gallery", "steinkamp-fig9")]
    monkeypatch.setattr(keys, "_module_record", edited("locomotor.engine.kernel"))
    after = {n: pages.item_key(*n) for n in names}
    assert all(after[n] != before[n] for n in names)
    # the engine's kernel is read as text by codegen, imported by no one
    assert "locomotor.engine.kernel" in keys.closure({"locomotor.analysis.returnmap"})


def test_a_docstring_edit_keeps_a_modules_code_hash():
    keys = _code_keys()
    code = 'def f(x):\n    """Doc."""\n    return x + 1\n'
    first = keys._record(code, "locomotor")["code"]
    assert keys._record(code.replace("Doc.", "Other words."), "locomotor")["code"] == first
    assert keys._record(code.replace("x + 1", "x + 2"), "locomotor")["code"] != first


def test_stale_cache_folders_go_and_the_math_cache_stays(tmp_path):
    for folder in ("math", "0123456789abcdef", "models/slip/k1", "models/gone/k2", "gallery/akh-fig2/k3"):
        (tmp_path / folder).mkdir(parents=True)
    pages.forget_stale(tmp_path, {"models": {"slip"}, "gallery": {"akh-fig2"}})
    left = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_dir())
    assert left == ["gallery", "gallery/akh-fig2", "gallery/akh-fig2/k3", "math", "models", "models/slip",
                    "models/slip/k1"]


def test_model_page_says_the_characteristic_time_in_words(tmp_path):
    # period / ln max|lambda| is negative for a stable gait: the page says what it means
    record = {"model": "slip", "ok": True,
              "fixed_point": {"section": "apex", "coords": ["y"], "guess": [1.0], "converged": True,
                              "message": "converged", "z": [0.94], "residual": 1e-12, "iterations": 3,
                              "period": 0.25, "fixed": {}},
              "stability": {"eigenvalues": [[-0.16, 0.0]], "abs_det": 0.16, "verdict": "stable",
                            "characteristic_time": -0.1384}}
    text = pages._model_page("slip", record, tmp_path, None)
    assert "decays by a factor e in 0.1384 s" in text and "characteristic time -" not in text
