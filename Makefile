# Every target does its own set-up: `make demo` and `make test` work on a fresh clone.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TORCH_VERSION ?= 2.13.0
# empty: pip's configured index; set it to PyTorch's CPU wheel index for the CPU-only build
TORCH_INDEX_URL ?=

.PHONY: setup demo test test-slow lint bench clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	# torch first, before the project's range could pull another build. Where pip is pointed
	# at a local wheel directory (this project's machines) this is the CPU wheel; elsewhere on
	# Linux pip's default index serves the CUDA build (several GB): give the CPU index with
	# `make setup TORCH_INDEX_URL=...` (the README says which).
	$(BIN)/pip install --quiet torch==$(TORCH_VERSION) $(if $(TORCH_INDEX_URL),--index-url $(TORCH_INDEX_URL))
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
