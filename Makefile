# The workbench's two commands: `make lab` and `make test`. Both set up what they
# need (a venv in .venv with the package and its test extra; the node tools from
# package-lock.json in .node/; for the tests, Debian's chromium) and can be run
# again: each step is skipped once done. A step that cannot install what the
# tests need stops the command with an error.
SHELL := /bin/bash
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
VENV := $(ROOT)/.venv
PY := $(VENV)/bin/python
PYTHON ?= python3
STAMP := $(VENV)/.installed-$(shell cat $(ROOT)/pyproject.toml | cksum | cut -d' ' -f1)
LAB_ARGS ?=
PYTEST_ARGS ?=

.PHONY: lab test venv browser node-tools unit bench mutation clean

venv: $(STAMP)

$(STAMP): $(ROOT)/pyproject.toml
	@bash $(ROOT)/.ci/setup-venv.sh "$(PYTHON)" "$(VENV)"
	$(PY) -m pip install --disable-pip-version-check -q -e "$(ROOT)[test]"
	@rm -f $(VENV)/.installed-* && touch $@

# Opens notebooks/00_workbench.ipynb on localhost with JupyterLab's token.
# On a remote machine: make lab LAB_ARGS="--no-browser --port 8899"
lab: venv node-tools
	cd $(ROOT) && $(VENV)/bin/workbench lab $(LAB_ARGS)

node-tools:
	@bash $(ROOT)/.ci/install-node-tools.sh

browser:
	@bash $(ROOT)/.ci/install-chromium.sh

# Unit tests, notebooks (nbval), the wheel installed in a fresh venv, and browser
# tests, in one pytest run. A skip whose reason tests/allowed_skips.txt does not
# list fails it, and so does a process the run started and left running.
# Recordings made by the notebooks and the app during the tests go to a fresh
# folder, not to the user's own (~/.local/share/cartoon-motion-workbench).
test: venv browser node-tools
	rm -rf $(ROOT)/test-artifacts/recordings
	cd $(ROOT) && WORKBENCH_RECORDINGS=$(ROOT)/test-artifacts/recordings $(PY) -m pytest tests notebooks \
		--nbval --nbval-sanitize-with notebooks/sanitize.cfg --allowed-skips=tests/allowed_skips.txt $(PYTEST_ARGS)

unit: venv
	cd $(ROOT) && WORKBENCH_RECORDINGS=$(ROOT)/test-artifacts/recordings $(PY) -m pytest tests -m "not browser" $(PYTEST_ARGS)

bench: venv
	cd $(ROOT) && $(VENV)/bin/workbench bench

# Mutation testing of the core stages (mutmut, one module at a time, each against
# its own fast tests; CPU-heavy, not part of `make test`). Prints the kill rate per
# module and writes the survivors to build/mutation/report.md; docs/mutation.md
# lists the ones that cannot change behaviour. One module: make mutation MUTATION_ARGS=caf
MUTATION_ARGS ?=
mutation: venv
	cd $(ROOT) && nice -n 10 $(PY) tools/mutation.py $(MUTATION_ARGS)

clean:
	rm -rf $(VENV) $(ROOT)/.pytest_cache $(ROOT)/test-artifacts
