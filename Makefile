# Two commands for a fresh machine with Python 3.11: `make run` (paper pipeline) and `make test`.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
CORES ?= 2
# make bench's options, e.g. --reference-revision <commit> or --stride 4 (python -m exobalance.bsb.bench --help)
BENCH_ARGS ?=

.PHONY: setup run run-slurm smoke study test test-fast verify bench clean

$(STAMP): requirements.lock pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --disable-pip-version-check -r requirements.lock
	$(BIN)/pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $(STAMP)

setup: $(STAMP)

run: setup
	$(BIN)/snakemake --profile profiles/local --configfile config/config.yaml --cores $(CORES)

# The paper run on a SLURM cluster (set SBATCH_PARTITION / SBATCH_ACCOUNT first: docs/cluster.md)
run-slurm: setup
	$(BIN)/snakemake --profile profiles/slurm --configfile config/config.yaml

smoke: setup
	$(BIN)/snakemake --profile profiles/local --configfile config/smoke.yaml --cores $(CORES)

# One study beyond the papers (config/studies/$(STUDY).yaml; docs/studies.md), e.g. make study STUDY=friction
study: setup
	$(if $(STUDY),,$(error set STUDY to one of: $(basename $(notdir $(wildcard config/studies/*.yaml)))))
	$(BIN)/snakemake results/studies/$(STUDY)/MANIFEST.study.sha256 --profile profiles/local --cores $(CORES) \
		--configfile config/config.yaml config/studies/$(STUDY).yaml

# The whole suite on $(CORES) pytest-xdist workers (a test group that shares a run stays on one worker)
test: setup
	$(BIN)/pytest -n $(CORES) --dist loadgroup

# The edit loop's tier: every module's unit tests, without the workflow runs and long solves (pytest -m slow)
test-fast: setup
	$(BIN)/pytest -n $(CORES) -m "not slow"

verify: setup
	$(BIN)/snakemake --cores 1 verify

# The BSB sweep, baseline versus the pipeline's method, on the paper grid (needs the workspace stage)
bench: setup
	$(BIN)/snakemake --configfile config/config.yaml --cores $(CORES) results/workspace/MANIFEST.single.sha256 \
		results/workspace/MANIFEST.double.sha256
	$(BIN)/python -m exobalance.bsb.bench --config config/config.yaml $(BENCH_ARGS)

clean:
	rm -rf results logs .snakemake
