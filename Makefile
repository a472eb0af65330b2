# Quick start: `make demo` (the flagship job) and `make test` (the test suite).
# Both create the local virtual environment .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench bench-sweep clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test,sweep]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/locomotor demo --plot slip_gait.png

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python bench/bench_stride.py

bench-sweep: $(STAMP)
	$(BIN)/python bench/bench_sweep.py

clean:
	rm -rf $(VENV) out slip_gait.png
