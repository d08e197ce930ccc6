# pneustudy: every target installs what it needs into .venv first.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
MATHJAX := book/_mathjax_static/mathjax/tex-chtml.js
export PYTHONHASHSEED := 0
# No global MPLBACKEND: exported, it reaches the Jupyter kernel of `make book` and turns the
# inline backend off (cells run, no figure is saved). Only the unit suite is headless (Agg);
# tests/conftest.py sets Agg too, for a bare `pytest`.
unexport MPLBACKEND

.PHONY: setup test unit book bench clean check-book check-book-if-possible

$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --disable-pip-version-check -q -r environment.txt
	$(PY) -m pip install --disable-pip-version-check -q --no-deps -e .
	touch $@

setup: $(STAMP)

$(MATHJAX): $(STAMP)
	$(PY) -m pneustudy._mathjax book/_mathjax_static/mathjax

## test: set up, run the whole test suite, the strict book build, then the browser check
test: unit book check-book-if-possible

unit: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest

## book: set up and build the HTML book, executing every chapter (a failing cell fails)
book: $(STAMP) $(MATHJAX)
	$(VENV)/bin/jupyter-book build --all -W -n --keep-going book/

## check-book: open every built page in headless Chromium (apt-get installs it as root if missing),
## screenshots in book/_build/screenshots; fails on a missing image, a MathJax error or a traceback
check-book: book
	$(PY) tools/check_book.py --install book/_build/html
	$(PY) tools/check_explorer.py book/_build/html

## check-book-if-possible: as check-book, but skips (with the reason) when no Chromium can be had
check-book-if-possible: book
	$(PY) tools/check_book.py --install --if-possible book/_build/html
	$(PY) tools/check_explorer.py --if-possible book/_build/html

bench: $(STAMP)
	@for f in benchmarks/bench_*.py; do echo "== $$f"; $(PY) $$f || exit 1; done

clean:
	rm -rf book/_build book/_mathjax_static/mathjax .pytest_cache

.PHONY: chapter lab
## chapter: rerun one chapter alone, e.g. `make chapter CH=sim1 SET=baseline` (or PARAMS=file.toml, OUT=dir);
## writes OUT/CH.html (with figures) and OUT/CH.ipynb, default OUT=chapter-CH; the book's build is untouched
chapter: $(STAMP) $(MATHJAX)
	@test -n "$(CH)" || { echo "make chapter: give CH=NAME (one of: $$($(PY) -c 'from pneustudy import chapter; print(" ".join(chapter.chapters()))'))" >&2; exit 2; }
	env -u MPLBACKEND $(VENV)/bin/pneustudy chapter run $(CH) $(if $(SET),--set $(SET)) $(if $(PARAMS),--params $(PARAMS)) $(if $(OUT),--out $(OUT))

## lab: install the optional JupyterLab extra (environment-lab.txt) and open chapter CH as a notebook
lab: $(STAMP)
	$(PY) -m pip install --disable-pip-version-check -q -r environment-lab.txt
	env -u MPLBACKEND $(VENV)/bin/pneustudy chapter open $(or $(CH),intro) $(if $(SET),--set $(SET)) $(if $(PARAMS),--params $(PARAMS))

.PHONY: fuzz
## fuzz: the CLI fuzzer with a long budget (3000 random examples; make test runs 300 fixed ones);
## FUZZ_EXAMPLES=N to change it; a failure prints the blob that replays it
fuzz: $(STAMP)
	PNEUSTUDY_FUZZ_EXAMPLES=$(or $(FUZZ_EXAMPLES),3000) MPLBACKEND=Agg $(PY) -m pytest -q -x tests/test_fuzz_cli.py
