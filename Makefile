# Quick start: `make demo` (the flagship job) and `make test` (the test suite).
# Both create the local virtual environment .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test chromium bench bench-sweep bench-loop bench-robustness clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test,sweep]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/locomotor demo --plot out/slip_gait.png

# The browser tests of the report pages need Chromium (Debian's package).
# As root, `make test` installs it when missing; anyone else is told how
# (`sudo make chromium`), and the browser tests are skipped, never sudo'd.
CHROMIUM := /usr/bin/chromium

chromium:
	@echo "installing chromium for the browser tests (apt-get)"
	@apt-get update -qq >/dev/null
	@env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null

test: $(STAMP)
	$(BIN)/ruff check .
	@if [ ! -x $(CHROMIUM) ] && [ "$$(id -u)" = 0 ]; then $(MAKE) --no-print-directory chromium; fi
	@if [ -x $(CHROMIUM) ]; then \
		LOCOMOTOR_BROWSER_TESTS=required $(BIN)/python -m pytest; \
	else \
		echo "chromium is not installed: the browser tests are skipped (sudo make chromium installs it)"; \
		$(BIN)/python -m pytest; \
	fi

# The physics and contract tests on small models, without the slow kinds
# (pyproject's markers: browser, dask, app_a_grid, fit, cold_compile,
# kill_resume): under a minute of CPU on a warm cache (test_akh_models, the
# AKH models' physics on slip-pitch, lls and the hexapod template, is left
# out: it was half of the time).  `make test` and CI run everything.
.PHONY: test-fast bench-compile
FAST_TESTS := tests/test_tableaus.py tests/test_events.py tests/test_event_guarantee.py tests/test_models.py \
	tests/test_akh_closed_forms.py tests/test_differences.py tests/test_inputs.py \
	tests/test_engine_interface.py tests/test_objects.py tests/test_specialised.py tests/test_callback_order.py \
	tests/test_states_by_name.py tests/test_parameter_loop.py tests/test_compile_notice.py
SLOW_MARKERS := browser or dask or app_a_grid or fit or cold_compile or kill_resume

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not ($(SLOW_MARKERS))" $(FAST_TESTS)

bench: $(STAMP)
	$(BIN)/python bench/bench_stride.py

# the first result with an empty cache, engine cold and warm, beside the
# previous main (BENCH_COMPILE_ARGS: e.g. --models slip --engine-cold first --no-base)
bench-compile: $(STAMP)
	$(BIN)/python bench/bench_compile.py $(BENCH_COMPILE_ARGS)

# The documentation site (docs/_build/html), warnings as errors.  Incremental:
# Sphinx reads again a page whose source changed or whose documented module did
# (autodoc records the module's file), and every page when the docs' extensions
# or stylesheet change (their hash is a config value: locomotor_pages.setup);
# the model pages and gallery are cached in docs/_build/cache.  A failed build
# forgets its environment, so that the next one reads every page again and
# shows the same warnings.  `make docs-fresh` reads every page afresh.
DOCS_STAMP := $(VENV)/.docs-installed
SPHINX := $(BIN)/python -m sphinx -b html -W --keep-going -d docs/_build/doctrees docs docs/_build/html
.PHONY: docs docs-fresh docs-check

$(DOCS_STAMP): $(STAMP) pyproject.toml
	$(BIN)/pip install --quiet -e '.[test,sweep,docs]'
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	$(SPHINX) || { rm -f docs/_build/doctrees/environment.pickle; exit 1; }

docs-fresh: $(DOCS_STAMP)
	$(SPHINX) -E || { rm -f docs/_build/doctrees/environment.pickle; exit 1; }

# internal links of the built site, then every page in headless Chromium
docs-check: docs
	$(BIN)/python docs/check_site.py docs/_build/html

bench-sweep: $(STAMP)
	$(BIN)/python bench/bench_sweep.py

# the Python loop over parameter sets a user writes first, beside its parts and the sweep
bench-loop: $(STAMP)
	$(BIN)/python bench/bench_loop.py

clean:
	rm -rf $(VENV) out docs/_build docs/generated

bench-robustness: $(STAMP)
	$(BIN)/python bench/bench_robustness.py
