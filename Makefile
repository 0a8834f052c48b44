# The README's commands. `make install` builds .venv in the repo from pyproject.toml.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install test test-fast lint gait tune clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	# torch first, pinned: the CPU build lies on these machines; an unpinned torch (pulled in
	# by optuna's GPSampler users) would download a multi-GB CUDA build.
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

test: install
	$(BIN)/pytest

test-fast: install
	$(BIN)/pytest -m "not slow"

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

gait: install
	$(BIN)/allibot terrains
	$(BIN)/allibot gait --terrain flat-high-friction --plot gait.png

tune: install
	$(BIN)/allibot tune --terrain flat-high-friction --backend sim --db allibot.db

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
