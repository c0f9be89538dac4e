# Everything a fresh clone needs: `make install` then `make test` (or `make precompute`, `make grasp`).
# `make install` installs the versions pinned in requirements.txt, the lock file (the ones CI tested);
# `make lock` re-resolves pyproject.toml's ranges in a scratch venv and rewrites the lock.
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.installed
LOCK    = requirements.txt

.PHONY: install test test-fast precompute grasp bench docs lock clean

install: $(STAMP)

$(STAMP): pyproject.toml $(LOCK)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet -c $(LOCK) --upgrade pip
	$(BIN)/pip install --quiet -c $(LOCK) -e '.[test]'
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

# docs/objects.md's reference part, from the object.yaml schema (a test fails when it is stale)
docs: install
	$(BIN)/python -m rrg_cli.report.objects_doc

lock:
	rm -rf .lock-venv
	$(PYTHON) -m venv .lock-venv
	.lock-venv/bin/pip install --quiet --upgrade pip
	.lock-venv/bin/pip install --quiet '.[test]'
	{ echo "# The lock file: every package pinned to the version CI tested (written by 'make lock'; Python 3.11, Linux x86_64). 'make install' installs with it as pip constraints."; \
	  .lock-venv/bin/pip freeze --all --exclude rrg | grep -v '^setuptools=\|^wheel=' | LC_ALL=C sort -f; } > $(LOCK)
	rm -rf .lock-venv

clean:
	rm -rf cache .pytest_cache
