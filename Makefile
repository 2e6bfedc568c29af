# bonepose: the two commands a new user needs are `make reproduce` and `make test`.
# Both build the environment from the lock file (uv.lock) on a machine that has
# only Python 3.11 and pip: uv is bootstrapped, pinned, into .tools/.

PYTHON      ?= python3.11
UV_VERSION  := 0.13.8
TOOLS       := .tools
UV          := $(TOOLS)/bin/uv
VENV        := .venv
CORES       ?= all
export UV_PYTHON := $(PYTHON)
export UV_PYTHON_DOWNLOADS := never
export UV_PROJECT_ENVIRONMENT := $(VENV)

.PHONY: env reproduce test test-fast bench baselines clean lock

$(UV):
	$(PYTHON) -m venv $(TOOLS)
	$(TOOLS)/bin/pip install --quiet --disable-pip-version-check uv==$(UV_VERSION)

$(VENV)/.synced: $(UV) uv.lock pyproject.toml
	$(UV) sync --frozen --compile-bytecode --extra test
	@touch $@

env: $(VENV)/.synced

## Reproduce the paper with the default config.yaml.
reproduce: env
	$(VENV)/bin/snakemake --cores $(CORES)
	$(VENV)/bin/snakemake --report results/report.html

## Run the whole test suite (slow end-to-end group included).
test: env
	$(VENV)/bin/python -m pytest

## The fast tests only, for the edit loop.
test-fast: env
	$(VENV)/bin/python -m pytest -m "not slow"

## Benchmarks (never part of the tests): results/bench/*.csv
bench: env
	$(VENV)/bin/python benchmarks/bench_workflow.py --cores 2

## Regenerate the default workflow and write its tables, figures and recording
## hashes as the new regression baselines (tests/baselines/). Only for a deliberate
## change of method or figure; review the diff before committing.
baselines: env
	$(VENV)/bin/snakemake --cores $(CORES)
	$(VENV)/bin/python -m bonepose.regression --update --results results --baselines tests/baselines

## Refresh uv.lock after changing pyproject.toml.
lock: $(UV)
	$(UV) lock

clean:
	rm -rf results .snakemake
