# Every target does its own set-up: `make demo` and `make test` work on a fresh clone.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup demo test test-slow lint bench clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	# The CPU wheel of torch first: a plain requirement would pull a multi-GB CUDA build.
	$(BIN)/pip install --quiet torch==2.13.0
	# constraints.txt: the versions the docs' numbers were measured with
	$(BIN)/pip install --quiet -e ".[all]" -c constraints.txt
	touch $(STAMP)

setup: $(STAMP)

demo: setup
	$(BIN)/tsc pipeline --scenario arterial5 --out runs/demo

test: setup
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --durations=25

# the runs marked slow (a real Ray cluster): kept out of `make test` for CI's time budget
test-slow: setup
	$(BIN)/python -m pytest -q -m slow

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

bench: setup
	$(BIN)/python benchmarks/env_speed.py

clean:
	rm -rf $(VENV) runs .pytest_cache
