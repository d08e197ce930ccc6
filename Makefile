# pneustudy: every target installs what it needs into .venv first.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
MATHJAX := book/_static/mathjax/tex-chtml.js
export PYTHONHASHSEED := 0
export MPLBACKEND := Agg

.PHONY: setup test unit book bench clean check-book

$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --disable-pip-version-check -q -r environment.txt
	$(PY) -m pip install --disable-pip-version-check -q --no-deps -e .
	touch $@

setup: $(STAMP)

$(MATHJAX): $(STAMP)
	$(PY) -m pneustudy._mathjax book/_static/mathjax

## test: set up, run the whole test suite, then the strict book build
test: unit book

unit: $(STAMP)
	$(PY) -m pytest

## book: set up and build the HTML book, executing every chapter (a failing cell fails)
book: $(STAMP) $(MATHJAX)
	$(VENV)/bin/jupyter-book build --all -W -n --keep-going book/

bench: $(STAMP)
	@for f in benchmarks/bench_*.py; do echo "== $$f"; $(PY) $$f || exit 1; done

clean:
	rm -rf book/_build book/_static/mathjax .pytest_cache
