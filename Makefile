# Everything a fresh clone needs: `make install` then `make test` (or `make precompute`, `make grasp`).
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.installed

.PHONY: install test test-fast precompute grasp bench clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

test: install
	$(BIN)/python -m pytest -q -n 2

test-fast: install
	$(BIN)/python -m pytest -q -n 2 -m "not slow"

precompute: install
	$(BIN)/rrg precompute --object powerdrill

grasp: install
	$(BIN)/rrg grasp --object powerdrill

bench: install
	$(BIN)/rrg bench precompute

clean:
	rm -rf cache .pytest_cache
