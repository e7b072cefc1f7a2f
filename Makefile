# plumeforge — the two entry points of the README.
#   make run    set up .venv/ and run the main job: the embedded stack (SQLite,
#               in-process Zenoh router, local workers) evolving configs/experiments/quick.yaml
#   make test   set up .venv/ and run the whole test suite (what CI runs)
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: run test lint setup clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

run: $(STAMP)
	$(VENV)/bin/plumeforge up --db plumeforge.db --submit quick --exit-when-done

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy
	$(VENV)/bin/pytest

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache
