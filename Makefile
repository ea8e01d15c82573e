# make demo | make test | make bench | make lint | make format | make clean
# Each target creates the virtual environment $(VENV) when it is missing and installs the project
# into it (editable, with the test extra, at the versions of constraints.txt); the stamp file
# re-runs the install when pyproject.toml or constraints.txt changes.

VENV ?= .venv
PYTHON := $(VENV)/bin/python
MISSION := $(VENV)/bin/mission
STAMP := $(VENV)/.installed

.PHONY: install demo test browser-deps bench lint format clean

install: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	test -x $(PYTHON) || python3 -m venv $(VENV)
	$(PYTHON) -m pip install --quiet --upgrade pip
	$(PYTHON) -m pip install --quiet -c constraints.txt -e '.[test]'
	touch $@

# The paper's comparison on the built-in scenario (the exhaustive tensor's entries on 2 workers).
demo: $(STAMP)
	mkdir -p out
	$(MISSION) plan --scenario table1 --method all --workers 2 --report out/report.json --plot out/plan.png

# Debian's chromium for the browser tests (marker `browser`). Without apt (or without root) this
# prints a warning and goes on; the browser tests then fail with a message saying what is missing.
browser-deps:
	@command -v chromium >/dev/null 2>&1 || \
	  (command -v apt-get >/dev/null 2>&1 && apt-get update -qq && \
	   DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) || \
	  echo "warning: could not install Debian's chromium; the browser tests will fail" >&2

test: $(STAMP) browser-deps
	$(PYTHON) -m pytest -q

# Each benchmark exits 1 when it misses a target: all three run, then the status says whether any did.
bench: $(STAMP)
	status=0; \
	$(PYTHON) benchmarks/legs.py || status=1; \
	$(PYTHON) benchmarks/table1.py || status=1; \
	$(PYTHON) benchmarks/captures.py || status=1; \
	exit $$status

# ruff is pinned in the test extra (pyproject.toml), so CI and every checkout lint alike.
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: $(STAMP)
	$(VENV)/bin/ruff check --fix .
	$(VENV)/bin/ruff format .

clean:
	rm -rf out build *.egg-info .pytest_cache .ruff_cache
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +
