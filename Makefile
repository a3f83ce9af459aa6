# Glint: every target creates the virtual environment first when it is missing.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: setup test test-slow test-all test-matrix lint demo package bench bench-quick clean

setup: $(STAMP)

$(STAMP): requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -r requirements.txt
	touch $(STAMP)

# The default run: everything but the converged reference checks.
test: setup
	$(PY) -m ruff check addon tests tools blend_files
	$(PY) -m pytest -q -m "not slow"

# The converged brute-force reference comparisons (minutes).
test-slow: setup
	$(PY) -m pytest -q -s -m slow

test-all: setup
	$(PY) -m pytest -q -s

# The same suite on Blender 4.2 LTS, the oldest version the manifest allows.
LTS_VENV := .venv-4.2
$(LTS_VENV)/.installed: requirements.txt
	$(PYTHON) -m venv $(LTS_VENV)
	$(LTS_VENV)/bin/pip install --quiet --upgrade pip
	sed 's/^bpy==.*/bpy==4.2.23/' requirements.txt > $(LTS_VENV)/requirements.txt
	$(LTS_VENV)/bin/pip install --quiet -r $(LTS_VENV)/requirements.txt
	touch $@

test-matrix: setup $(LTS_VENV)/.installed
	$(PY) -m pytest -q -m "not slow"
	$(LTS_VENV)/bin/python -m pytest -q -m "not slow" -p no:cacheprovider

# Error against time, Glint against supersampling (tests/bench/results/).
bench: setup
	$(PY) -m tests.bench.bench

bench-quick: setup
	$(PY) -m tests.bench.bench --quick

package: setup
	$(PY) tools/package.py

lint: setup
	$(PY) -m ruff check addon tests tools blend_files

demo: setup
	$(PY) -m addon.demo

clean:
	rm -rf $(VENV) $(LTS_VENV) .pytest_cache .ruff_cache .hypothesis out dist
