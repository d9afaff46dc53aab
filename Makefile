# The two commands a newcomer types: `make test` and `make demo`. Both set up what they need.
SHELL := /bin/bash
.DEFAULT_GOAL := help

VENV     := .venv
PY       := $(VENV)/bin/python
STAMP    := $(VENV)/.requirements-installed
BIN      := target/release
DEMO_DIR ?= bags/demo
export PYTHONPATH := $(CURDIR)/ros_ws/src/drill_experiments$(if $(PYTHONPATH),:$(PYTHONPATH))

.PHONY: help setup test test-rust test-python demo clean

help:
	@echo "make test   - set up, then run every test (cargo, then pytest)"
	@echo "make demo   - set up, then reproduce thesis Fig. 3.13 into $(DEMO_DIR)/"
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
	@echo "time series: $(DEMO_DIR)/fig_3_13.csv"
	@echo "summary:     $(DEMO_DIR)/fig_3_13.summary.txt"
	@echo "plot:        $(DEMO_DIR)/fig_3_13.png"

clean:
	rm -rf $(VENV) $(DEMO_DIR)
