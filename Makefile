# Two commands for a fresh clone: `make demo` and `make test` (see README.md).
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip install --disable-pip-version-check -q -c constraints.txt

.PHONY: demo test study report docs install install-test generate clean mutation

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

$(VENV)/.installed: pyproject.toml constraints.txt | $(VENV)/bin/python
	$(PIP) -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml constraints.txt | $(VENV)/bin/python
	$(PIP) -e '.[test]'
	touch $@ $(VENV)/.installed

install: $(VENV)/.installed
install-test: $(VENV)/.installed-test

# Execute every notebook into reports/NAME.html (a document: no code) and reports/NAME.ipynb
# (+ the 3-D view). `make report REPORT_ARGS=--with-code` keeps the code, collapsed.
REPORT_ARGS ?=
report: install-test
	$(PY) -m drillrivet.reports.build $(REPORT_ARGS)

# API reference (pdoc, from the docstrings), user guide and CLI reference into build/docs/.
docs: install-test
	$(PY) -m drillrivet.docs.site

demo: install
	$(VENV)/bin/drillrivet ik

# The suite on TEST_JOBS pytest-xdist workers (default: the cores, at most 4: each worker holds
# Drake and sympy in memory); a test module stays on one worker (--dist loadscope), so its
# module fixtures (the docs build, a derivation) run once. `make test TEST_JOBS=0`: one process.
TEST_JOBS ?= $(shell $(PYTHON) -c "import os; print(min(4, len(os.sched_getaffinity(0))))" 2>/dev/null || echo 2)
test: install-test
	$(PY) -m pytest -q -n $(TEST_JOBS) --dist loadscope

# The long studies (issue 25/26: 30 random machines, near-singular targets; the robot adjustment's
# 1000-trial coverage; tens of minutes), outside `make test`.
study: install-test
	$(PY) -m pytest -q -m study

# Mutation testing of the runtime modules (not part of `make test`: ~20 min on 2 cores).
# Scores per module; equivalent survivors are listed in tests/mutation/equivalents.txt.
mutation: install-test
	$(PIP) -e '.[test,mutation]'
	$(PY) tests/mutation/run.py

# Regenerate the shipped machines' modules (drillrivet/generated/) from the sympy derivation.
generate: install
	$(PY) -m drillrivet.symbolic.codegen

clean:
	rm -rf $(VENV) build *.egg-info
