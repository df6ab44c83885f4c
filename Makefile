# marse — file-based pipeline. Targets are the files they make; `make help` lists the main ones.
# Everything runs inside a local virtual environment that the first target creates.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
MARSE  := $(BIN)/marse
STAMP  := $(VENV)/.installed

PERIOD ?= 16
RATE   ?= 1000

.PHONY: help venv test test-all lint reproduce-thesis clean
.DEFAULT_GOAL := help

help: ## List the documented targets
	@grep -E '^[a-zA-Z0-9_./-]+:.*## ' $(MAKEFILE_LIST) | awk -F ':.*## ' '{printf "  %-38s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@

venv: $(STAMP) ## Create or update the local virtual environment (.venv)

test: $(STAMP) ## Run the test suite (what CI runs)
	$(BIN)/python -m pytest -q

lint: $(STAMP) ## ruff check and format check
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

# ---- the pipeline: each target is an artifact with its real prerequisites -------------------
SOURCES := $(shell find marsecli -name '*.py') pyproject.toml

models/marse.urdf: $(STAMP) $(SOURCES) ## URDF of the ETS-MARSE nominal model
	$(MARSE) model export-urdf --out $@

reports/model.json: $(STAMP) $(SOURCES) ## Model description and self-check (FK, URDF, M, gravity)
	@mkdir -p reports
	$(MARSE) model show --json > $@.part && mv $@.part $@

data/processed/infinity_targets.csv: $(STAMP) $(SOURCES) ## Infinity exercise (2.44), adapted to T4.1
	$(MARSE) trajectory infinity --period $(PERIOD) --rate $(RATE) --out $@

data/processed/infinity_joints.h5: data/processed/infinity_targets.csv ## HIK of the infinity exercise
	@mkdir -p reports
	$(MARSE) ik $< --out $@ --json > reports/infinity_ik.json.part
	mv reports/infinity_ik.json.part reports/infinity_ik.json

data/processed/infinity_fk.csv: data/processed/infinity_joints.h5 ## FK of it (retraces the targets)
	$(MARSE) fk $< --out $@

reproduce-thesis: models/marse.urdf reports/model.json data/processed/infinity_fk.csv ## Run every stage that exists so far
	@echo "done: models/marse.urdf, reports/model.json, reports/infinity_ik.json, data/processed/"

clean: ## Remove generated data, models and reports (keeps placeholders)
	find data/raw data/processed models reports -type f ! -name '.gitkeep' ! -name 'README.md' -delete
