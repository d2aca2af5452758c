# The two commands the README gives: `make demo` (main job on the built-in simulation) and
# `make test`. Both do all set-up on a fresh machine (Python 3.12 venv, dependencies).
PY := .venv/bin/python
export HF_HUB_OFFLINE ?= 1
export MUJOCO_GL ?= egl

.PHONY: setup demo test lint bench

setup:
	bash scripts/bootstrap.sh

demo: setup
	$(PY) -m dexteleop.robots.sim.sim_demo --seconds 4 --output outputs/sim_demo.rrd

test: setup
	bash scripts/system_deps.sh
	$(PY) -m ruff check dexteleop tests benchmarks
	$(PY) -m pytest

lint: setup
	$(PY) -m ruff check dexteleop tests benchmarks
	$(PY) -m ruff format --check dexteleop tests benchmarks

bench: setup
	$(PY) benchmarks/bench_sim.py
