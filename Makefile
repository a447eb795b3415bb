# Two commands do all the set-up (see README):
#   make report   install into .venv and regenerate the paper's experiments into report/
#   make test     install into .venv (with test tools) and run the test suite
# Both install mvreach with every extra and the test tools (`.[all,dev]`), at the exact versions of
# constraints.txt (pyproject.toml keeps the ranges).
PYTHON ?= python3
VENV ?= .venv
BIN = $(VENV)/bin

.PHONY: report test lint bench fuzz validate clean

$(BIN)/.installed: pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e ".[all,dev]"
	touch $@

report: $(BIN)/.installed
	MPLBACKEND=Agg $(BIN)/mvreach reproduce --out report

# Debian's chromium, for the viewer's browser test (tests/view/test_browser.py: headless, network disabled);
# installed once, through apt, when the machine lets us (root or passwordless sudo); else that test skips.
# `make test SKIP_CHROMIUM=1` installs nothing, and the browser test skips (it reads SKIP_CHROMIUM as well).
SKIP_CHROMIUM ?=
export SKIP_CHROMIUM
CHROMIUM_NOTE = make test: installing Debian's chromium with apt-get, for the viewer's browser test \
(skip it with: make test SKIP_CHROMIUM=1)
ifeq ($(filter-out 0,$(SKIP_CHROMIUM)),)
$(VENV)/.chromium: | $(BIN)/.installed
	@command -v chromium >/dev/null || { \
		if [ "$$(id -u)" = 0 ]; then echo "$(CHROMIUM_NOTE)"; \
			apt-get update -qq && apt-get install -y -qq --no-install-recommends chromium; \
		elif sudo -n true 2>/dev/null; then echo "$(CHROMIUM_NOTE)"; \
			sudo apt-get update -qq && sudo apt-get install -y -qq --no-install-recommends chromium; \
		else echo "chromium not installed (needs root): the viewer's browser test will be skipped"; fi; }
	touch $@
else
.PHONY: $(VENV)/.chromium
$(VENV)/.chromium:
	@echo "SKIP_CHROMIUM=$(SKIP_CHROMIUM): chromium is not installed by make; the viewer's browser test is skipped"
endif

test: $(BIN)/.installed $(VENV)/.chromium
	MPLBACKEND=Agg $(BIN)/python -m pytest -q -n 2  # two workers (pytest-xdist): the two cores of CI

lint: $(BIN)/.installed
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples
	$(BIN)/mypy src
	$(BIN)/lint-imports  # the layer contracts of pyproject.toml [tool.importlinter]

fuzz: $(BIN)/.installed
	MPLBACKEND=Agg MVREACH_FUZZ=1 $(BIN)/python -m pytest -q -m fuzz

# UE_DATA: the UE-ADL folder, the development copy beside the repository or a clone of the public dataset
UE_DATA ?= ../shared/data/ue-adl
validate: $(BIN)/.installed
	@if [ ! -d "$(UE_DATA)" ]; then \
		echo "make validate: no UE-ADL data at $(UE_DATA). Get the public dataset (MIT licence) with"; \
		echo "  git clone https://github.com/MiaH-kin/UE_ADLdatabase"; \
		echo "and run: make validate UE_DATA=UE_ADLdatabase"; \
		exit 2; \
	fi
	MPLBACKEND=Agg $(BIN)/mvreach validate-human "$(UE_DATA)" --out report/human

bench: $(BIN)/.installed
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) report

# The documentation site (Sphinx + numpydoc + myst-parser, the `docs` extra), offline, warnings are errors.
.PHONY: docs
docs: $(BIN)/.installed
	MPLBACKEND=Agg $(BIN)/sphinx-build -W --keep-going -b html docs docs/_build/html

# The timings and sizes README.md and docs/ quote: measured (several minutes; the commands run, the benchmarks with
# busy loops) into docs/measured.json, then rendered into the pages' generated regions (tests/test_docs.py checks them).
.PHONY: measured
measured: $(BIN)/.installed
	MPLBACKEND=Agg $(BIN)/python benchmarks/measure_docs.py --data "$(UE_DATA)"
