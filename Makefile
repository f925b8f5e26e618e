# seatandem: two commands on a fresh machine (Python >= 3.11 and make):
#   make run    create .venv, install, run the main job
#   make test   create .venv with the dev extras, run the whole (default) suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
SEATANDEM := $(BIN)/seatandem
RUN_ARGS ?=

.PHONY: run test test-full bench clean venv install install-dev

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	@touch $@

$(VENV)/.installed-dev: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	@touch $@ $(VENV)/.installed

install: $(VENV)/.installed
install-dev: $(VENV)/.installed-dev

run: $(VENV)/.installed
	$(SEATANDEM) run $(RUN_ARGS)

test: $(VENV)/.installed-dev
	$(BIN)/python -m pytest -n 2 --dist loadfile -q

test-full: $(VENV)/.installed-dev
	$(BIN)/python -m pytest -n 2 --dist loadfile -q -m ''

bench: $(VENV)/.installed
	$(SEATANDEM) bench

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info .pytest_cache out
