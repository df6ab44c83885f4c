# marse — file-based pipeline. Targets are the files they make; `make help` lists the main ones.
# Everything runs inside a local virtual environment that the first target creates.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
MARSE  := $(BIN)/marse
STAMP  := $(VENV)/.installed

# make -j2 and pytest -n 2 run two processes at a time on two cores: one BLAS/OpenMP thread each.
# The matrices are small, and idle BLAS threads spin: with two threads a process, the disturbance
# model's training took six times the CPU time under load for the same bits. Set them to override.
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1

PERIOD ?= 16
RATE   ?= 1000
REACH_S ?= 60
REPS    ?= 9
# The quick variant (make reproduce-quick): the same chain on small sets and short trials (the
# chapter-3 trials on one motion with and without subject-1, a smaller fault campaign and sweep).
ifdef QUICK
REACH_S    := 12
REPS       := 3
DURATION   := 2
CH3_WHO    := none subject-1
CH3_MOVES  := pick-and-place
FAULT_ARGS := --controllers fxt-sta-ppc --trajectories pick-and-place --duration 3
SWEEP_ARGS := --controllers mpc-ism,fxt-sta-ppc --trajectories elbow-flexion --subjects random --seeds 0-1 --duration 1
DISCOMFORT_ARGS := --points 100 --initial 20 --elite 2
EMG_ARGS   := --iterations 300
endif
SIMULATE = $(MARSE) simulate $(if $(DURATION),--duration $(DURATION))

.PHONY: help venv test test-all api-docs lint recordings learning-chain mirror-trials fault-campaign reproduce-thesis reproduce-quick reproduce-real clean
.DEFAULT_GOAL := help
# Keep every artifact, including those that only pattern rules mention.
.SECONDARY:

help: ## List the documented targets
	@grep -E '^[a-zA-Z0-9_./-]+:.*## ' $(MAKEFILE_LIST) | awk -F ':.*## ' '{printf "  %-38s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@

venv: $(STAMP) ## Create or update the local virtual environment (.venv)

test: $(STAMP) ## Run the test suite without the long runs marked slow (what CI runs; 2 workers)
	$(BIN)/python -m pytest -q -m "not slow" -n 2 --dist loadgroup --durations=20

test-all: $(STAMP) ## Run every test, the slow ones too
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup

api-docs: $(STAMP) ## The API reference (docs/api, Sphinx) in build/api/index.html; a warning fails it
	$(BIN)/sphinx-build -q -W -b html docs/api build/api

lint: $(STAMP) ## ruff check and format check
	$(BIN)/ruff check . && $(BIN)/ruff format --check .

# ---- the pipeline: each target is an artifact with its real prerequisites -------------------
SOURCES := $(shell find marsecli/ -name '*.py') pyproject.toml

models/marse.urdf: $(STAMP) $(SOURCES) ## URDF of the ETS-MARSE nominal model
	$(MARSE) model export-urdf --out $@

reports/model.json: $(STAMP) $(SOURCES) ## Model description and self-check (FK, URDF, M, gravity)
	@mkdir -p reports
	$(MARSE) model show --out $@

data/processed/infinity_targets.csv: $(STAMP) $(SOURCES) ## Infinity exercise (2.44), adapted to T4.1
	$(MARSE) trajectory infinity --period $(PERIOD) --rate $(RATE) --out $@

data/processed/infinity_joints.h5: data/processed/infinity_targets.csv ## HIK of the infinity exercise
	@mkdir -p reports
	$(MARSE) ik $< --out $@ --result reports/infinity_ik.json

data/processed/infinity_fk.csv: data/processed/infinity_joints.h5 ## FK of it (retraces the targets)
	$(MARSE) fk $< --out $@

# ---- recordings (synthetic stand-ins for the thesis's data; see README) ---------------------
# A recording is made only when it is missing (its prerequisites are order-only): a real one put
# in its place is used, whatever its modification time, and never replaced. `marse synth` itself
# refuses to replace a file it cannot prove it wrote. Remove a synthetic one to make it again.
INGEST_SRC  := $(wildcard marsecli/ingest/*.py marsecli/io/*.py marsecli/robot/*.py) $(STAMP)
SUBJECTS    := subject-1 subject-2 subject-3
MOTIONS     := pick-and-place diagonal-reaching elbow-flexion
KINECT_RAW  := $(foreach s,$(SUBJECTS),data/raw/kinect/$(s)_reaching.csv)
MOTION_RAW  := $(foreach m,$(MOTIONS),data/raw/kinect/subject-1_$(m).csv)
MOTION_SETS := $(foreach m,$(MOTIONS),data/processed/motions/$(m).h5)
seed_of = $(if $(findstring subject-1,$1),1,$(if $(findstring subject-2,$1),2,3))

data/raw/kinect/%_reaching.csv: | $(STAMP)
	$(MARSE) synth kinect --subject $* --motion reaching --duration $(REACH_S) --seed $(call seed_of,$*) --out $@

# A static pattern: only the test motions (make would otherwise prefer this rule, whose stem is
# shorter, for subject-1's reaching session too).
$(MOTION_RAW): data/raw/kinect/subject-1_%.csv: | $(STAMP)
	$(MARSE) synth kinect --subject subject-1 --motion $* --seed 11 --out $@

data/raw/myo/emg-training/labels.csv: | $(STAMP) ## Synthetic Myo session for the EMG classifier
	$(MARSE) synth myo --subject subject-ch45 --script emg-training --repetitions $(REPS) --seed 5 --out $(@D)

data/raw/myo/mirror/labels.csv: | $(STAMP) ## Synthetic 20 s mirror-therapy Myo session (ch. 5)
	$(MARSE) synth myo --subject subject-ch45 --script mirror --seed 6 --out $(@D)

data/processed/swivel.h5: $(KINECT_RAW) $(INGEST_SRC) ## Swivel training set: 3 subjects, split 333/300/rest (3.38)
	$(MARSE) ingest kinect $(KINECT_RAW) --split 333,300 --seed 0 --out $@

data/processed/motions/%.h5: data/raw/kinect/subject-1_%.csv $(INGEST_SRC)
	$(MARSE) ingest kinect $< --split none --out $@

data/processed/emg.h5: data/raw/myo/emg-training/labels.csv $(INGEST_SRC) ## EMG windows, features, 70/15/15 split
	$(MARSE) ingest myo $(<D) --seed 0 --out $@

data/processed/mirror.h5: data/raw/myo/mirror/labels.csv $(INGEST_SRC) ## Mirror session on common clocks
	$(MARSE) ingest myo $(<D) --seed 0 --out $@

# ---- chapter 3: human-like IK ----------------------------------------------------------------
SWIVEL_SRC := $(wildcard marsecli/swivel/*.py marsecli/learning/*.py marsecli/robot/*.py) $(STAMP)

models/swivel_gp.h5: data/processed/swivel.h5 $(SWIVEL_SRC) ## GP swivel model (T3.2)
	$(MARSE) train-gp $< --seed 0 --out $@

models/discomfort.h5: data/processed/swivel.h5 $(SWIVEL_SRC) ## Discomfort-index weights (T3.2)
	$(MARSE) tune-discomfort $< --seed 0 $(DISCOMFORT_ARGS) --out $@

reports/hik.json: models/swivel_gp.h5 models/discomfort.h5 $(MOTION_SETS) ## T3.3 and T3.6 on the test motions
	$(MARSE) eval-hik $(MOTION_SETS) --gp models/swivel_gp.h5 --discomfort models/discomfort.h5 --out $@

# ---- chapter 3: trials (simulated) -------------------------------------------------------------
SIM_SRC    := $(wildcard marsecli/sim/*.py marsecli/control/*.py marsecli/control/mpc/*.py marsecli/robot/*.py marsecli/human/motion.py marsecli/stages/trials.py) $(STAMP)
CH3_CTRL   := smc smc-erl mpc mpc-ism
CH3_WHO    ?= none subject-1 subject-2 subject-3
CH3_MOVES  ?= $(MOTIONS)
CH3_TRIALS := $(foreach c,$(CH3_CTRL),$(foreach w,$(CH3_WHO),$(foreach m,$(CH3_MOVES),reports/trials/ch3/$(c)_$(w)_$(m).h5)))
subject_arg = $(if $(filter none,$1),,--subject $1)

reports/trials/ch3/%.h5: pipelines/chapter3.toml models/mpc.h5 $(SIM_SRC)
	$(SIMULATE) --controller $(word 1,$(subst _, ,$*)) $(call subject_arg,$(word 2,$(subst _, ,$*))) --trajectory $(word 3,$(subst _, ,$*)) --config $< --mpc models/mpc.h5 --out $@

models/mpc.h5: pipelines/chapter3.toml $(SIM_SRC) ## Terminal ingredients; the published eta is repaired (docs/deviations.md)
	$(MARSE) tune-mpc --config $< --repair --out $@

reports/trials_ch3.json: $(CH3_TRIALS) ## T3.8/T3.9: every controller x wearer x motion (simulated)
	$(MARSE) evaluate $(CH3_TRIALS) --out $@

# T3.8/T3.9 again with the explicit switching terms (issue 17: the report sets them beside the
# implicit ones); mpc has no switching term, its trials are the same and are shared.
CH3X       := reports/trials/ch3-explicit
CH3X_TRIALS := $(foreach c,smc smc-erl mpc-ism,$(foreach w,$(CH3_WHO),$(foreach m,$(CH3_MOVES),$(CH3X)/$(c)_$(w)_$(m).h5)))

$(CH3X)/%.h5: pipelines/chapter3.toml models/mpc.h5 $(SIM_SRC)
	$(SIMULATE) --discretisation explicit --controller $(word 1,$(subst _, ,$*)) $(call subject_arg,$(word 2,$(subst _, ,$*))) --trajectory $(word 3,$(subst _, ,$*)) --config $< --mpc models/mpc.h5 --out $@

reports/trials_ch3_explicit.json: $(CH3X_TRIALS) $(filter reports/trials/ch3/mpc_%,$(CH3_TRIALS)) ## T3.8/T3.9 with the explicit switching terms (simulated)
	$(MARSE) evaluate $^ --out $@

# Regulation at rest, started 0.3 deg off on every joint (inside the MPC's feasible region, Fig. 3.9).
CH3_OFFSET := $(foreach c,$(CH3_CTRL),reports/trials/ch3-offset/$(c).h5)

reports/trials/ch3-offset/%.h5: pipelines/chapter3.toml models/mpc.h5 $(SIM_SRC)
	$(SIMULATE) --controller $* --trajectory rest --offset 0.3 --config $< --mpc models/mpc.h5 --out $@

reports/trials_ch3_offset.json: $(CH3_OFFSET) ## Settling time and overshoot from an initial offset (simulated)
	$(MARSE) evaluate $(CH3_OFFSET) --out $@

# ---- chapter 4: learning from trial to trial (simulated) ------------------------------------
# T1 mpc-ism -> learn on T1 -> T2 lbmpc-ism -> learn on T1+T2 -> T3 lbmpc-ism, the chapter-4
# subject pushing along +z0 on the 16 s infinity exercise; smc and smc-erl beside (T4.4).
CH4        := reports/trials/ch4
CH4_RUN     = $(SIMULATE) --subject subject-ch45 --trajectory infinity --config pipelines/chapter4.toml
DIST_SRC   := $(wildcard marsecli/disturbance/*.py marsecli/learning/*.py marsecli/stages/disturbance.py) $(SIM_SRC)
CH4_TRIALS := $(CH4)/T1.h5 $(CH4)/T2.h5 $(CH4)/T3.h5 $(CH4)/T2-cautious.h5 $(CH4)/smc-erl.h5 $(CH4)/smc.h5 \
              $(CH4)/mpc-T1.h5 $(CH4)/mpc-T2.h5 $(CH4)/mpc-T3.h5

models/mpc_ch4.h5: pipelines/chapter4.toml $(SIM_SRC) ## Terminal ingredients of chapter 4 (input box over T4.1)
	$(MARSE) tune-mpc --config $< --repair --out $@

$(CH4)/T1.h5: pipelines/chapter4.toml models/mpc_ch4.h5 $(SIM_SRC)
	$(CH4_RUN) --controller mpc-ism --mpc models/mpc_ch4.h5 --out $@

models/disturbance_T1.h5: $(CH4)/T1.h5 $(DIST_SRC) ## GP disturbance model learned on T1
	$(MARSE) train-disturbance $< --seed 0 --out $@

$(CH4)/T2.h5: pipelines/chapter4.toml models/mpc_ch4.h5 models/disturbance_T1.h5 $(DIST_SRC)
	$(CH4_RUN) --controller lbmpc-ism --mpc models/mpc_ch4.h5 --disturbance models/disturbance_T1.h5 --out $@

models/disturbance_T12.h5: $(CH4)/T1.h5 $(CH4)/T2.h5 $(DIST_SRC) ## GP disturbance model learned on T1 + T2
	$(MARSE) train-disturbance $(CH4)/T1.h5 $(CH4)/T2.h5 --seed 0 --out $@

$(CH4)/T3.h5: pipelines/chapter4.toml models/mpc_ch4.h5 models/disturbance_T12.h5 $(DIST_SRC)
	$(CH4_RUN) --controller lbmpc-ism --mpc models/mpc_ch4.h5 --disturbance models/disturbance_T12.h5 --out $@

$(CH4)/T2-cautious.h5: pipelines/chapter4.toml models/mpc_ch4.h5 models/disturbance_T1.h5 $(DIST_SRC)
	$(CH4_RUN) --controller lbmpc-ism --mpc models/mpc_ch4.h5 --disturbance models/disturbance_T1.h5 --cautious 2 --out $@

# The same chain without the ISM (mpc -> lbmpc): what the learned model does on its own.
$(CH4)/mpc-T1.h5: pipelines/chapter4.toml models/mpc_ch4.h5 $(SIM_SRC)
	$(CH4_RUN) --controller mpc --mpc models/mpc_ch4.h5 --out $@

models/disturbance_mpc-T1.h5: $(CH4)/mpc-T1.h5 $(DIST_SRC)
	$(MARSE) train-disturbance $< --seed 0 --out $@

models/disturbance_mpc-T12.h5: $(CH4)/mpc-T1.h5 $(CH4)/mpc-T2.h5 $(DIST_SRC)
	$(MARSE) train-disturbance $(CH4)/mpc-T1.h5 $(CH4)/mpc-T2.h5 --seed 0 --out $@

$(CH4)/mpc-T2.h5: pipelines/chapter4.toml models/mpc_ch4.h5 models/disturbance_mpc-T1.h5 $(DIST_SRC)
	$(CH4_RUN) --controller lbmpc --mpc models/mpc_ch4.h5 --disturbance models/disturbance_mpc-T1.h5 --out $@

$(CH4)/mpc-T3.h5: pipelines/chapter4.toml models/mpc_ch4.h5 models/disturbance_mpc-T12.h5 $(DIST_SRC)
	$(CH4_RUN) --controller lbmpc --mpc models/mpc_ch4.h5 --disturbance models/disturbance_mpc-T12.h5 --out $@

$(CH4)/smc.h5 $(CH4)/smc-erl.h5: $(CH4)/%.h5: pipelines/chapter4.toml $(SIM_SRC)
	$(CH4_RUN) --controller $* --out $@

# The chain and the SMC baselines again with the explicit switching terms (issue 17); the
# chain without the ISM (mpc -> lbmpc) has none and is shared.
CH4X        := reports/trials/ch4-explicit
CH4X_TRIALS := $(CH4X)/T1.h5 $(CH4X)/T2.h5 $(CH4X)/T3.h5 $(CH4X)/smc-erl.h5 $(CH4X)/smc.h5

$(CH4X)/T1.h5: pipelines/chapter4.toml models/mpc_ch4.h5 $(SIM_SRC)
	$(CH4_RUN) --discretisation explicit --controller mpc-ism --mpc models/mpc_ch4.h5 --out $@

models/disturbance_T1-explicit.h5: $(CH4X)/T1.h5 $(DIST_SRC)
	$(MARSE) train-disturbance $< --seed 0 --out $@

$(CH4X)/T2.h5: pipelines/chapter4.toml models/mpc_ch4.h5 models/disturbance_T1-explicit.h5 $(DIST_SRC)
	$(CH4_RUN) --discretisation explicit --controller lbmpc-ism --mpc models/mpc_ch4.h5 --disturbance models/disturbance_T1-explicit.h5 --out $@

models/disturbance_T12-explicit.h5: $(CH4X)/T1.h5 $(CH4X)/T2.h5 $(DIST_SRC)
	$(MARSE) train-disturbance $(CH4X)/T1.h5 $(CH4X)/T2.h5 --seed 0 --out $@

$(CH4X)/T3.h5: pipelines/chapter4.toml models/mpc_ch4.h5 models/disturbance_T12-explicit.h5 $(DIST_SRC)
	$(CH4_RUN) --discretisation explicit --controller lbmpc-ism --mpc models/mpc_ch4.h5 --disturbance models/disturbance_T12-explicit.h5 --out $@

$(CH4X)/smc.h5 $(CH4X)/smc-erl.h5: $(CH4X)/%.h5: pipelines/chapter4.toml $(SIM_SRC)
	$(CH4_RUN) --discretisation explicit --controller $* --out $@

reports/trials_ch4_explicit.json: $(CH4X_TRIALS) $(CH4)/mpc-T1.h5 $(CH4)/mpc-T2.h5 $(CH4)/mpc-T3.h5 ## T4.4 and Fig. 4.10 with the explicit switching terms (simulated)
	$(MARSE) evaluate $^ --out $@

reports/trials_ch4.json: $(CH4_TRIALS) ## T4.4 and Fig. 4.10: the learning chain and the SMC baselines (simulated)
	$(MARSE) evaluate $(CH4_TRIALS) --out $@

learning-chain: reports/trials_ch4.json ## Chapter 4's trial-to-trial learning chain only

# ---- chapter 5: the wrist estimator ------------------------------------------------------------
EMG_SRC := $(wildcard marsecli/wrist/*.py marsecli/stages/emg.py) $(STAMP)

models/emg_cnn.h5: data/processed/emg.h5 $(EMG_SRC) ## CNN of Fig. 5.4 and the baselines; T5.2 in reports/emg.json
	@mkdir -p reports
	$(MARSE) train-emg $< --seed 0 $(EMG_ARGS) --out $@ --result reports/emg.json

reports/emg.json: models/emg_cnn.h5 ;  # written beside the model by its rule

# The mirror trials (simulated): T5.4 on the 160 % plant from a 90 deg offset on joints 2 and 4
# (the arm hanging, the elbow bent: the joints whose ranges admit 90 deg from the calibration
# pose), and T5.5 with the real-time parameters on the nominal plant.
CH5        := reports/trials/ch5
CH5_RUN     = $(SIMULATE) --controller fxt-sta-ppc --trajectory mirror --recording data/raw/myo/mirror --emg models/emg_cnn.h5
MIRROR_SRC := $(wildcard marsecli/human/*.py marsecli/sim/mirror.py) $(EMG_SRC) $(SIM_SRC)

$(CH5)/T5.4.h5: pipelines/chapter5.toml data/raw/myo/mirror/labels.csv models/emg_cnn.h5 $(MIRROR_SRC)
	$(CH5_RUN) --config $< --scale 1.6 --offset 0,-90,0,90,0,0,0 --out $@

$(CH5)/T5.5.h5: pipelines/chapter5-realtime.toml data/raw/myo/mirror/labels.csv models/emg_cnn.h5 $(MIRROR_SRC)
	$(CH5_RUN) --config $< --out $@

reports/trials_ch5.json: $(CH5)/T5.4.h5 $(CH5)/T5.5.h5 ## T5.4 and T5.5: the mirror loop with fxt-sta-ppc (simulated)
	$(MARSE) evaluate $^ --out $@

mirror-trials: reports/trials_ch5.json ## Chapter 5's mirror trials only

# ---- safety: the fault campaign (simulated) ------------------------------------------------------
SAFETY_SRC := $(wildcard marsecli/safety/*.py marsecli/stages/faults.py) $(SIM_SRC)

reports/faults/campaign.json: pipelines/chapter3.toml models/mpc.h5 $(SAFETY_SRC) ## Every fault kind x 5 controllers x 2 exercises, supervisor on/off
	$(MARSE) faults --out $(@D) --subject subject-1 --config $< --mpc models/mpc.h5 --scheduler local $(FAULT_ARGS) > reports/faults.txt

fault-campaign: reports/faults/campaign.json ## The fault campaign only

# ---- a sweep over random wearers (simulated; an embedded Dask cluster) --------------------------
SWEEP_ARGS ?= --controllers smc-erl,mpc-ism,fxt-sta-ppc --trajectories elbow-flexion,pick-and-place --subjects random --seeds 0-9 --duration 5

reports/sweep/sweep.h5: pipelines/chapter3.toml models/mpc.h5 $(SIM_SRC) marsecli/stages/sweep.py ## 3 controllers x 2 exercises x 10 random wearers
	@rm -f $@
	$(MARSE) sweep --out $@ --config $< --mpc models/mpc.h5 $(SWEEP_ARGS) > reports/sweep.txt

# ---- the tube of the learned controller (chapter 4: the learning residual of T1) --------------
models/tube_ch4.h5: models/disturbance_T1.h5 models/mpc_ch4.h5 $(SIM_SRC) ## Tube hulls and ellipses (Figs. 2.17, 2.18)
	$(MARSE) build-tube $< --mpc models/mpc_ch4.h5 --out $@

# ---- the report ------------------------------------------------------------------------------------
REPORT_SRC := $(wildcard marsecli/report/*.py marsecli/report/*.md marsecli/stages/report.py) $(STAMP)
REPORT_IN  := reports/hik.json reports/trials_ch3.json reports/trials_ch3_offset.json models/mpc.h5 \
              models/tube_ch4.h5 reports/trials_ch4.json reports/emg.json models/emg_cnn.h5 \
              reports/trials_ch3_explicit.json reports/trials_ch4_explicit.json \
              reports/trials_ch5.json reports/faults/campaign.json reports/sweep/sweep.h5

reports/thesis/index.html: $(REPORT_IN) $(REPORT_SRC) ## The report: report.md and a self-contained index.html
	$(MARSE) report --out $(@D) --hik reports/hik.json --ch3 reports/trials_ch3.json \
	  --ch3-offset reports/trials_ch3_offset.json --mpc models/mpc.h5 --tube models/tube_ch4.h5 \
	  --ch3-explicit reports/trials_ch3_explicit.json --ch4-explicit reports/trials_ch4_explicit.json \
	  --ch4 reports/trials_ch4.json --emg reports/emg.json --emg-model models/emg_cnn.h5 \
	  --ch5 reports/trials_ch5.json --faults reports/faults/campaign.json --sweep reports/sweep/sweep.h5

recordings: data/processed/swivel.h5 $(MOTION_SETS) data/processed/emg.h5 data/processed/mirror.h5 ## Every recording, raw and ingested

reproduce-thesis: reports/thesis/index.html models/marse.urdf reports/model.json data/processed/infinity_fk.csv recordings ## Everything, ending in reports/thesis/index.html
	@echo "done: reports/thesis/index.html (report.md beside it); every artifact in data/, models/, reports/"

QUICK_DIR ?= build/quick

reproduce-quick: $(STAMP) ## The same chain on small sets and 2 s trials, in build/quick (CI runs it)
	mkdir -p $(QUICK_DIR)/data/raw $(QUICK_DIR)/data/processed $(QUICK_DIR)/models $(QUICK_DIR)/reports
	ln -sfn $(CURDIR)/marsecli $(QUICK_DIR)/marsecli
	ln -sfn $(CURDIR)/pipelines $(QUICK_DIR)/pipelines
	ln -sfn $(CURDIR)/pyproject.toml $(QUICK_DIR)/pyproject.toml
	$(MAKE) -j2 -C $(QUICK_DIR) -f $(CURDIR)/Makefile reproduce-thesis QUICK=1 VENV=$(abspath $(VENV)) STAMP=$(abspath $(STAMP))

# The real-data chain (docs/real-data.md): DATA holds kinect/<subject>/ (each subject's Kinect
# files, any layout `marse ingest kinect` reads) and myo/<data set>/ (each a Myo data set as
# published, a folder per subject); either may be missing. The report marks every table real.
REAL_DIR          ?= reports/real
REAL_WORK         ?= data/processed/real
KINECT_REAL_ARGS  ?=
SWIVEL_REAL_ARGS  ?=
EMG_REAL_ARGS     ?= --iterations 500 --max-train 10000

reproduce-real: $(STAMP) ## The chain on real recordings: make reproduce-real DATA=DIR, ending in reports/real/index.html
	@test -n "$(DATA)" || { echo "error: give DATA=DIR, a folder with kinect/<subject>/ and myo/<data set>/ (docs/real-data.md)" >&2; exit 1; }
	@test -d "$(DATA)" || { echo "error: $(DATA): no such folder" >&2; exit 1; }
	mkdir -p $(REAL_WORK)/kinect
	@set -ex; results=""; \
	subjects=$$(find -L "$(DATA)/kinect" -mindepth 1 -maxdepth 1 -type d 2>/dev/null | sort); \
	if [ -n "$$subjects" ]; then \
	  for s in $$subjects; do \
	    $(MARSE) ingest kinect $$s/* --out $(REAL_WORK)/kinect/$$(basename "$$s").h5 --split none $(KINECT_REAL_ARGS); \
	  done; \
	  $(MARSE) eval-swivel $$(for s in $$subjects; do echo $(REAL_WORK)/kinect/$$(basename "$$s").h5; done) \
	    --dataset "$(notdir $(abspath $(DATA)))" $(SWIVEL_REAL_ARGS) --out $(REAL_WORK)/swivel_loso.json; \
	  results="$$results --swivel-loso $(REAL_WORK)/swivel_loso.json"; \
	fi; \
	sets=$$(find -L "$(DATA)/myo" -mindepth 1 -maxdepth 1 -type d 2>/dev/null | sort); \
	if [ -n "$$sets" ]; then \
	  $(MARSE) eval-emg $$sets --name "$$(for d in $$sets; do basename "$$d"; done | paste -sd, -)" \
	    $(EMG_REAL_ARGS) --result $(REAL_WORK)/emg_real.json; \
	  results="$$results --emg-real $(REAL_WORK)/emg_real.json"; \
	fi; \
	test -n "$$results" || { echo "error: $(DATA) has no kinect/<subject>/ or myo/<data set>/ folder" >&2; exit 1; }; \
	$(MARSE) report $$results --out $(REAL_DIR)
	@echo "done: $(REAL_DIR)/index.html"

# data/raw keeps every file marse cannot prove it synthesised (a real recording put there, or a
# synthetic one edited since): `marse synth remove` names each one kept.
clean: ## Remove generated data, models and reports (keeps placeholders and real recordings)
	if [ -x $(MARSE) ]; then $(MARSE) synth remove $(KINECT_RAW) $(MOTION_RAW) data/raw/myo/emg-training data/raw/myo/mirror; fi
	find data/processed models reports -mindepth 1 ! -name '.gitkeep' ! -name 'README.md' -delete
	rm -rf build
