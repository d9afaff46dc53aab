# The two commands a newcomer types: `make test` and `make demo`. Both set up what they need.
SHELL := /bin/bash
.DEFAULT_GOAL := help

VENV     := .venv
PY       := $(VENV)/bin/python
STAMP    := $(VENV)/.requirements-installed
BIN      := target/release
DEMO_DIR ?= bags/demo
MAPS_DIR ?= bags/maps
CONTROLLERS := gain_scheduled pid_bit stiff_pi soft_torque ztorque pid_motor open_loop
# The lab rig has no WOB: its contact is the brake. Table 4.4's 47-340 rpm is 4.9-35.6 rad/s;
# 2 N of brake force is about the motor's 116 mN m through the pads.
LAB_GRID := --setpoints 5:35:7 --brake-force 0,0.5,1,1.5,2
export PYTHONPATH := $(CURDIR)/ros_ws/src/drill_experiments$(if $(PYTHONPATH),:$(PYTHONPATH))

.PHONY: help setup test test-rust test-python demo maps clean

help:
	@echo "make test   - set up, then run every test (cargo, then pytest)"
	@echo "make demo   - set up, then reproduce thesis Fig. 3.13 into $(DEMO_DIR)/"
	@echo "make maps   - stick-slip maps of every controller on both parameter sets, and their table"
	@echo "make setup  - Python venv ($(VENV)) and release build of the Rust binaries"

# Idempotent: pip runs only when requirements.txt changed; cargo's own no-op check is ~1 s.
setup: $(STAMP)
	cargo build --release --workspace --bins --quiet

$(STAMP): requirements.txt
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check -r requirements.txt
	touch $@

test: setup test-rust test-python

test-rust:
	cargo test --workspace

test-python: $(STAMP)
	PATH="$(CURDIR)/$(BIN):$$PATH" $(PY) -m pytest -q tests

demo: setup
	@mkdir -p $(DEMO_DIR)
	@echo "== Thesis Fig. 3.13: open loop, setpoint 6 rad/s, mu 0.4, load (WOB) at 2 s, 100 s =="
	$(BIN)/drill_sim run --params params/field.yaml --controller open_loop --setpoint 6 \
	  --mu 0.4 --load-at 2 --duration 100 --csv $(DEMO_DIR)/fig_3_13.csv \
	  2> >(tee $(DEMO_DIR)/fig_3_13.summary.txt >&2)
	$(PY) -m drill_experiments.plot_run $(DEMO_DIR)/fig_3_13.csv -o $(DEMO_DIR)/fig_3_13.png \
	  --title "Open loop, μ = 0.4, load at 2 s (cf. thesis Fig. 3.13)" --max-motor-torque 12474 >/dev/null
	@echo "== Thesis Table 3.2: the five scenarios, default controller (gain_scheduled) =="
	$(BIN)/drill_sim scenario all --params params/field.yaml --out $(DEMO_DIR)/scenarios
	@echo "time series: $(DEMO_DIR)/fig_3_13.csv"
	@echo "summary:     $(DEMO_DIR)/fig_3_13.summary.txt"
	@echo "plot:        $(DEMO_DIR)/fig_3_13.png"

# One map per controller: field string loaded after settling and from rest, lab rig braked.
maps: setup
	@mkdir -p $(MAPS_DIR)
	@set -e; for c in $(CONTROLLERS); do \
	  $(BIN)/drill_sim map --params params/field.yaml --controller $$c --out $(MAPS_DIR); \
	  $(BIN)/drill_sim map --params params/field.yaml --controller $$c --start rest --out $(MAPS_DIR); \
	  $(BIN)/drill_sim map --params params/lab_rig.yaml --controller $$c $(LAB_GRID) --out $(MAPS_DIR); \
	done
	$(PY) -m drill_experiments.maps_table $(MAPS_DIR) > $(MAPS_DIR)/summary.md
	@cat $(MAPS_DIR)/summary.md
	@echo "maps and summary: $(MAPS_DIR)/"

clean:
	rm -rf $(VENV) $(DEMO_DIR)
