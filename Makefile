# Two entry points for a fresh machine; each creates .venv and installs what it needs.
#   make bench   run every built-in case through every distributor (bench run --all) and print where the report is
#   make test    lint, then run every test
#   make test-fast  lint, then the tests not marked integration (the edit loop: a couple of minutes)
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: bench test test-fast lint system-packages clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -e '.[dev,solvers]'
	touch $(STAMP)

system-packages:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing Debian chromium for the browser test of the HTML report"; \
	  apt-get update -qq && apt-get install -y -qq chromium >/dev/null; }

bench: $(STAMP)
	$(VENV)/bin/bench run --all

test: $(STAMP) system-packages
	$(VENV)/bin/ruff check distributors benchmarks report run_format tests
	$(VENV)/bin/python -m pytest -q -n 2 --dist loadfile

test-fast: $(STAMP)
	$(VENV)/bin/ruff check distributors benchmarks report run_format tests
	$(VENV)/bin/python -m pytest -q -n 2 --dist loadfile -m "not integration"

lint: $(STAMP)
	$(VENV)/bin/ruff check distributors benchmarks report run_format tests

clean:
	rm -rf $(VENV)
