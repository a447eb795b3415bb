# Two commands do all the set-up (see README):
#   make report   install into .venv and regenerate the paper's experiments into report/
#   make test     install into .venv (with test tools) and run the test suite
PYTHON ?= python3
VENV ?= .venv
BIN = $(VENV)/bin

.PHONY: report test lint bench fuzz validate clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $@

report: $(BIN)/.installed
	MPLBACKEND=Agg $(BIN)/mvreach reproduce --out report

test: $(BIN)/.installed
	MPLBACKEND=Agg $(BIN)/python -m pytest -q

lint: $(BIN)/.installed
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples
	$(BIN)/mypy src

fuzz: $(BIN)/.installed
	MPLBACKEND=Agg MVREACH_FUZZ=1 $(BIN)/python -m pytest -q -m fuzz

validate: $(BIN)/.installed
	MPLBACKEND=Agg $(BIN)/mvreach validate-human ../shared/data/ue-adl --out report/human

bench: $(BIN)/.installed
	$(BIN)/python -m pip install --quiet -e ".[dev,bench]"
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) report
