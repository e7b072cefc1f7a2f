# plumeforge — the two entry points of the README.
#   make run    set up .venv/ and run the main job: the embedded stack (SQLite,
#               in-process Zenoh router, local workers) evolving configs/experiments/quick.yaml
#   make test   set up .venv/ (and Debian's chromium and postgresql for the tests) and run the
#               whole test suite (what CI runs)
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

CHROMIUM ?= /usr/bin/chromium
# the store's tests start a throwaway PostgreSQL server from Debian's package (tests/postgres.py)
POSTGRES ?= $(firstword $(wildcard /usr/lib/postgresql/*/bin/initdb) /usr/lib/postgresql/15/bin/initdb)
# the browser tests drive Debian's chromium; apt needs root (sudo when not root)
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: run test lint setup clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

run: $(STAMP)
	$(VENV)/bin/plumeforge up --db plumeforge.db --submit quick --exit-when-done

$(CHROMIUM):
	@echo "installing Debian's chromium for the dashboard's browser tests"
	$(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null || \
	  { $(SUDO) apt-get update -qq && \
	    $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }

$(POSTGRES):
	@echo "installing Debian's postgresql for the store's tests"
	$(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql >/dev/null || \
	  { $(SUDO) apt-get update -qq && \
	    $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql >/dev/null; }

# The numba kernels compile (about a minute on a fresh checkout, in two processes) while the
# linters run;
# pytest then finds them cached (tests/warm_kernels.py; its conftest hook, for pytest run by
# hand, is skipped here: PLUMEFORGE_WARM=0).
test: $(STAMP) $(CHROMIUM) $(POSTGRES)
	@$(VENV)/bin/python -m tests.warm_kernels runs > /dev/null & runs=$$!; \
	  $(VENV)/bin/python -m tests.warm_kernels rest > /dev/null & rest=$$!; \
	  $(VENV)/bin/ruff check . && $(VENV)/bin/mypy && PYTHONPATH=. $(VENV)/bin/lint-imports; \
	  linted=$$?; wait $$runs; warmed=$$?; wait $$rest; warmed=$$((warmed + $$?)); \
	  [ $$warmed = 0 ] || echo "warming the numba kernels failed (python -m tests.warm_kernels)"; \
	  [ $$linted = 0 ] && [ $$warmed = 0 ]
	PLUMEFORGE_WARM=0 $(VENV)/bin/pytest -n 3 --dist loadfile --no-loadscope-reorder --durations=15

# make screenshots   run the browser tests, which take the dashboard's pictures in
#                    build/screenshots/ (git-ignored), and copy them into docs/screenshots/
#                    (the README and docs/dashboard.md show them); commit those by hand
.PHONY: screenshots
screenshots: $(STAMP) $(CHROMIUM)
	rm -rf build/screenshots
	$(VENV)/bin/pytest -q tests/dashboard
	cp build/screenshots/*.png docs/screenshots/

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache
