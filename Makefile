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
# text files and subprocess output are UTF-8 whatever the machine's locale (CI may have none)
export PYTHONUTF8 := 1

.PHONY: env browser-env slurm-env reproduce cohort conformance osim-study docs lint test test-fast coverage bench bench-cohort view view-web gallery baselines clean lock

$(UV):
	$(PYTHON) -m venv $(TOOLS)
	$(TOOLS)/bin/pip install --quiet --disable-pip-version-check uv==$(UV_VERSION)

$(VENV)/.synced: $(UV) uv.lock pyproject.toml
	$(UV) sync --frozen --compile-bytecode --extra viz --extra fast --extra workflow --extra test --extra cluster --extra peers --extra bench --extra docs
	@touch $@

# The project's own bytecode (the environment may turn off writing it, and every workflow job would then compile
# bonepose's sources again), the solver's C library and Numba's cache of its fallback (so that no first run waits for a compile).
env: $(VENV)/.synced
	@$(VENV)/bin/python -m compileall -q src
	@$(VENV)/bin/python -m bonepose.methods.warm
	@$(VENV)/bin/python -m bonepose.osim.warm

## Reproduce the paper with the default config.yaml.
reproduce: env
	$(VENV)/bin/snakemake --cores $(CORES)
	$(VENV)/bin/snakemake --report results/report.html

## The cohort workflow on the example cohort (subject01, the Vicon sample and 8 synthetic subjects of 5 trials), and its report.
COHORT_ARGS ?=
cohort: env
	$(VENV)/bin/python -m bonepose.cohort.example results/cohort_example $(COHORT_ARGS)
	$(VENV)/bin/snakemake --configfile config/cohort.yaml --cores $(CORES)
	$(VENV)/bin/snakemake --configfile config/cohort.yaml --report results/cohort/report.html

## bonepose's Plug-in Gait against Nexus's own outputs on the corpus's Nexus sets (config/conformance.yaml; the corpus is
## ../shared/data/corpus, never in the repository: skipped with a message where it is absent): results/conformance/, and the
## site's conformance table (docs/gallery/conformance_summary.csv).
conformance: env
	$(VENV)/bin/python -m bonepose._workflow.conformance --out results/conformance --docs docs/gallery/conformance_summary.csv

## bonepose's own model against OpenSim IK on each corpus subject's own OpenSim model (config/osim_study.yaml): results/osim_study/,
## and the site's table (docs/gallery/osim_study.csv); skipped with a message where the corpus is absent.
osim-study: env
	$(VENV)/bin/python -m bonepose._workflow.osim_study --out results/osim_study --docs docs/gallery/osim_study.csv

## The documentation site (docs/mkdocs.yml), offline and --strict: results/site/. The tests build it too (tests/system/test_docs.py).
docs: env
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build -f docs/mkdocs.yml --strict

## Debian's chromium and tesseract, and the locked playwright-core, for the browser test.
browser-env: tests/browser/node_modules/.installed

tests/browser/node_modules/.installed: tests/browser/package-lock.json
	@command -v chromium >/dev/null && command -v tesseract >/dev/null || \
	  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium tesseract-ocr >/dev/null; }
	cd tests/browser && npm ci --no-audit --no-fund --loglevel=error
	@touch $@

## Debian's slurm-wlm and munge, for the SLURM test (root; skipped where they cannot be had).
slurm-env:
	@command -v slurmctld >/dev/null && command -v munged >/dev/null || \
	  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null; } || \
	  echo "slurm-wlm could not be installed: the SLURM test will be skipped"

## Lint: ruff (E, F, W, I, B, UP and no eval/exec/unsafe YAML), ruff's formatting (120 columns), mypy over the whole
## package (every definition typed), the layers of src/bonepose (import-linter's contract in pyproject.toml) and
## Snakemake's own lint, all clean (.pre-commit-config.yaml runs the first four before a commit).
lint: env
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy
	$(VENV)/bin/lint-imports --no-cache
	@out=$$($(VENV)/bin/snakemake --lint 2>&1); status=$$?; \
	  echo "$$out" | grep -q "Congratulations, your workflow is in a good condition" || { echo "$$out"; exit 1; }; \
	  [ $$status -eq 0 ] || { echo "$$out"; exit $$status; }; echo "snakemake --lint: no findings"
	@d=$$(mktemp -d); $(VENV)/bin/python -m bonepose.cohort.example $$d --subjects 1 --trials 1 --no-real >/dev/null && \
	  out=$$($(VENV)/bin/snakemake --lint --configfile config/cohort.yaml --config "cohort={subjects: $$d/subjects.tsv, trials: $$d/trials.tsv, results: $$d/out, method: gom}" 2>&1); status=$$?; rm -rf $$d; \
	  echo "$$out" | grep -q "Congratulations, your workflow is in a good condition" || { echo "$$out"; exit 1; }; \
	  [ $$status -eq 0 ] || { echo "$$out"; exit $$status; }; echo "snakemake --lint (the cohort workflow): no findings"

## Run the whole test suite (slow, browser and SLURM groups included), after the lint: the fast tiers on both cores
## with their line coverage of src/bonepose (a floor of 85%, pyproject's [tool.coverage]), then the slow group.
test: env browser-env slurm-env lint
	$(VENV)/bin/python -m pytest -m "not slow" -n 2 --cov=bonepose --cov-report=term
	@$(VENV)/bin/coverage report --fail-under=85 > /dev/null || { echo "the fast tiers' line coverage is under its floor of 85%"; exit 1; }
	$(VENV)/bin/python -m pytest -m slow

## The whole suite's coverage, the slow group's subprocesses included (about 8 minutes; `make test` floors the fast tiers').
coverage: env
	$(VENV)/bin/python -m pytest --cov=bonepose --cov-report=term

## The unit tier only, for the edit loop (about 30 s on 2 cores): the library's tests, without the slow group and
## without tests/system (the command line, the docs, the wheel) and tests/workflow (Snakemake runs).
test-fast: env
	$(VENV)/bin/python -m pytest -m "not slow" -n 2 --ignore=tests/system --ignore=tests/workflow

## Benchmarks (never part of the tests): results/bench/*.csv, scaling.png, summary.csv
bench: env
	$(VENV)/bin/python benchmarks/bench_gom.py
	$(VENV)/bin/python benchmarks/bench_workflow.py --cores 2
	$(VENV)/bin/python benchmarks/bench_io.py
	$(VENV)/bin/python benchmarks/bench_parallel.py
	$(VENV)/bin/python benchmarks/bench_cli.py
	$(VENV)/bin/python benchmarks/bench_ik.py

## The cohort workflow at 10, 40 and 200 trials, in two layouts (about 10 minutes): results/bench/cohort.csv
bench-cohort: env
	$(VENV)/bin/python benchmarks/bench_cohort.py --cores 2

## Open a trial's recording in the native viewer (TRIAL=01), building it first if needed.
TRIAL ?= 01
WEB_PORT ?= 9090
GRPC_PORT ?= 9876
view: env
	$(VENV)/bin/snakemake --cores $(CORES) --quiet all -- results/recordings/trial$(TRIAL).rrd
	$(VENV)/bin/rerun results/recordings/trial$(TRIAL).rrd

## Serve it through the wheel's web viewer on 127.0.0.1 instead.
view-web: env
	$(VENV)/bin/snakemake --cores $(CORES) --quiet all -- results/recordings/trial$(TRIAL).rrd
	@echo "open http://127.0.0.1:$(WEB_PORT)/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A$(GRPC_PORT)%2Fproxy"
	$(VENV)/bin/rerun --serve-web --bind 127.0.0.1 --web-viewer-port $(WEB_PORT) --port $(GRPC_PORT) results/recordings/trial$(TRIAL).rrd

## Regenerate the README gallery (docs/gallery/) from real viewer captures.
gallery: env browser-env
	$(VENV)/bin/snakemake --cores $(CORES) --quiet all -- results/recordings/trial01.rrd results/realdata/subject01/recording.rrd
	$(VENV)/bin/python docs/gallery/capture.py

## Regenerate the default workflow and write its tables, figures and recording
## hashes as the new regression baselines (tests/baselines/). Only for a deliberate
## change of method or figure; review the diff before committing.
baselines: env
	$(VENV)/bin/snakemake --cores $(CORES)
	$(VENV)/bin/python -m bonepose._workflow.regression --update --results results --baselines tests/baselines
	$(VENV)/bin/python docs/readme_tables.py

## Refresh uv.lock after changing pyproject.toml.
lock: $(UV)
	$(UV) lock

clean:
	rm -rf results .snakemake
