# make demo: the 2-link demo, pictures in out/.   make test: the test suite.
# Both create .venv (with the python3 on PATH) and install the package if needed.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.drake_acrobot-installed

.PHONY: demo test test-all lint bench clean

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	@touch $(STAMP)

demo: $(STAMP)
	$(BIN)/python examples/demo_2link.py --out out/swingup_2link

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -m ''

lint: $(STAMP)
	$(BIN)/ruff check drake_acrobot tests examples benchmarks

bench: $(STAMP)
	$(BIN)/python benchmarks/swingup.py

clean:
	rm -rf out .pytest_cache
