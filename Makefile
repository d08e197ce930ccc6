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

.PHONY: setup test unit book bench clean check-book check-book-if-possible venv-owner

# Each checkout has its own .venv. A .venv that lies outside this checkout (a link to another
# checkout's, or VENV=...), or whose editable install of pneustudy is another checkout's src/,
# is refused before anything runs: `pip install -e .` would re-point it here (breaking the
# other checkout), and using it as it is would test and build the other checkout's code.
venv-owner:
	@here=$$(pwd -P); \
	if [ -e "$(VENV)" ]; then \
	  own=$$(cd "$(VENV)" && pwd -P); \
	  case "$$own/" in "$$here"/*) ;; *) echo "make: $(VENV) is $$own, outside this checkout ($$here); each checkout needs its own .venv: remove the link (or VENV=) and run make setup" >&2; exit 2;; esac; \
	  for pth in "$(VENV)"/lib/python3*/site-packages/__editable__*pneustudy*.pth; do \
	    [ -f "$$pth" ] || continue; \
	    src=$$(head -n 1 "$$pth"); \
	    case "$$src" in /*) [ "$$(cd "$$src" 2>/dev/null && pwd -P)" = "$$here/src" ] || { echo "make: $(VENV) runs the pneustudy of $$src, not of this checkout ($$here/src); rm -rf $(VENV) and run make setup" >&2; exit 2; };; esac; \
	  done; \
	fi

$(STAMP): environment.txt pyproject.toml | venv-owner
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --disable-pip-version-check -q -r environment.txt
	$(PY) -m pip install --disable-pip-version-check -q --no-deps -e .
	touch $@

setup: $(STAMP) | venv-owner

$(MATHJAX): $(STAMP)
	$(PY) -m pneustudy._mathjax book/_mathjax_static/mathjax

## test: set up, run the whole test suite (fast and slow tests together), the short portability
## check, the strict book build, then the browser check
test: unit-all portability-short book check-book-if-possible

## unit: the fast suite (every test not marked slow in tests/conftest.py) on two workers
## (pytest-xdist), the quick loop; UNIT_WORKERS=0 runs it in one process, UNIT_ARGS adds pytest
## options (e.g. UNIT_ARGS=tests/test_linear.py)
## unit-all: every test, the slow ones too (make test runs it); unit-slow: the slow ones only
UNIT_WORKERS ?= 2
UNIT_PYTEST = MPLBACKEND=Agg $(PY) -m pytest $(if $(filter 0,$(UNIT_WORKERS)),,-n $(UNIT_WORKERS))
.PHONY: unit-all unit-slow
unit: $(STAMP) | venv-owner
	$(UNIT_PYTEST) -m "not slow" $(UNIT_ARGS)

unit-all: $(STAMP) | venv-owner
	$(UNIT_PYTEST) $(UNIT_ARGS)

unit-slow: $(STAMP) | venv-owner
	$(UNIT_PYTEST) -m slow $(UNIT_ARGS)

## book: set up and build the HTML book, executing every chapter (a failing cell fails)
book: $(STAMP) $(MATHJAX) | venv-owner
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

.PHONY: portability portability-short
## portability: the numerically sensitive tests (designs, Kalman, LQR, H-infinity, MPC, export,
## stored tables, fits) and the active/own_controller chapters under every OpenBLAS kernel the CPU
## runs (Prescott, Nehalem, Sandybridge, Haswell, Zen, SkylakeX as its flags allow); any failure fails
portability: $(STAMP) $(MATHJAX) | venv-owner
	$(PY) tools/portability.py

## portability-short: the short form that make test runs (Riccati tests and a few designs per kernel)
portability-short: $(STAMP) | venv-owner
	$(PY) tools/portability.py --short

bench: $(STAMP) | venv-owner
	@for f in benchmarks/bench_*.py; do echo "== $$f"; $(PY) $$f || exit 1; done

clean:
	rm -rf book/_build book/_mathjax_static/mathjax .pytest_cache

.PHONY: chapter lab
## chapter: rerun one chapter alone, e.g. `make chapter CH=sim1 SET=baseline` (or PARAMS=file.toml, OUT=dir);
## writes OUT/CH.html (with figures) and OUT/CH.ipynb, default OUT=chapter-CH; the book's build is untouched
chapter: $(STAMP) $(MATHJAX) | venv-owner
	@test -n "$(CH)" || { echo "make chapter: give CH=NAME (one of: $$($(PY) -c 'from pneustudy import chapter; print(" ".join(chapter.chapters()))'))" >&2; exit 2; }
	env -u MPLBACKEND $(VENV)/bin/pneustudy chapter run $(CH) $(if $(SET),--set $(SET)) $(if $(PARAMS),--params $(PARAMS)) $(if $(OUT),--out $(OUT))

## lab: install the optional JupyterLab extra (environment-lab.txt) and open chapter CH as a notebook
lab: $(STAMP) | venv-owner
	$(PY) -m pip install --disable-pip-version-check -q -r environment-lab.txt
	env -u MPLBACKEND $(VENV)/bin/pneustudy chapter open $(or $(CH),intro) $(if $(SET),--set $(SET)) $(if $(PARAMS),--params $(PARAMS))

.PHONY: fuzz
## fuzz: the CLI fuzzer with a long budget (3000 random examples; make test runs 300 fixed ones);
## FUZZ_EXAMPLES=N to change it; a failure prints the blob that replays it
fuzz: $(STAMP) | venv-owner
	PNEUSTUDY_FUZZ_EXAMPLES=$(or $(FUZZ_EXAMPLES),3000) MPLBACKEND=Agg $(PY) -m pytest -q -x tests/test_fuzz_cli.py
