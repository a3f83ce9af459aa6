# Glint: every target creates the virtual environment first when it is missing.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: setup test test-slow test-all lint demo clean

setup: $(STAMP)

$(STAMP): requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -r requirements.txt
	touch $(STAMP)

# The default run: everything but the converged reference checks.
test: setup
	$(PY) -m ruff check addon tests
	$(PY) -m pytest -q -m "not slow"

# The converged brute-force reference comparisons (minutes).
test-slow: setup
	$(PY) -m pytest -q -s -m slow

test-all: setup
	$(PY) -m pytest -q -s

lint: setup
	$(PY) -m ruff check addon tests

demo: setup
	$(PY) -m addon.demo

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis out
