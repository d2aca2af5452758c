# The two commands the README gives: `make demo` (main job on the built-in simulation) and
# `make test`. Both do all set-up on a fresh machine (Python 3.12 venv, dependencies).
PY := .venv/bin/python
export HF_HUB_OFFLINE ?= 1
export MUJOCO_GL ?= egl
# Python may cache bytecode (and pytest its rewritten test modules): every test worker and
# command subprocess otherwise compiles the project again.
unexport PYTHONDONTWRITEBYTECODE

.PHONY: setup demo sim-demo policy-demo test coverage lint bench mutation

setup:
	bash scripts/bootstrap.sh

# Two scripted ball-assembly episodes with the dexteleop residual: LeRobot dataset, MCAP raw
# streams and a Rerun recording under outputs/ (replaced on every run).
DEMO := outputs/dexteleop_demo
demo: setup
	rm -rf $(DEMO)
	$(PY) -m dexteleop.cli.record \
	  --robot.type=dexteleop_bimanual --robot.task=ball_assembly \
	  --robot.cameras='{head: {width: 320, height: 240, fps: 30}, left_wrist: {width: 320, height: 240, fps: 30}, right_wrist: {width: 320, height: 240, fps: 30}}' \
	  --teleop.type=dexteleop_quest --teleop.source=scripted --teleop.residual.method=dexteleop \
	  --dataset.repo_id=local/dexteleop_demo --dataset.root=$(DEMO)/dataset \
	  --dataset.num_episodes=2 --dataset.episode_time_s=14 --dataset.reset_time_s=1 \
	  --rrd_path=$(DEMO)/dexteleop_demo.rrd

sim-demo: setup
	$(PY) -m dexteleop.cli.sim_demo --seconds=4 --output=outputs/sim_demo.rrd

# Imitation learning at a small scale (docs/policies.md): collect 30 scripted Ball Assembly
# demonstrations, train a low-dimensional diffusion policy (joints, tactile, ball pose) and
# roll it out on 10 held-out trials; prints the stage table. Replaced on every run.
POLICY_DEMO := outputs/policy_demo
policy-demo: setup
	rm -rf $(POLICY_DEMO)
	$(PY) -m dexteleop.cli.collect --task=ball_assembly --num_demonstrations=30 \
	  --operator_scale=0 --scene_seed=100 --cameras='{}' \
	  --repo_id=local/policy_demo --root=$(POLICY_DEMO)/demos
	$(PY) -m dexteleop.cli.train --preset=cpu_lowdim --steps=1500 --save_freq=1500 \
	  --cameras=false --object_state=true --merged_dir=$(POLICY_DEMO)/derived \
	  --dataset.repo_id=local/policy_demo --dataset.root=$(POLICY_DEMO)/demos \
	  --output_dir=$(POLICY_DEMO)/train
	$(PY) -m dexteleop.cli.rollout \
	  --policy.path=$(POLICY_DEMO)/train/checkpoints/last/pretrained_model \
	  --env.task=ball_assembly --env.cameras='{}' --env.trial_seed=9000 \
	  --env.episode_length=750 --n_trials=10 \
	  --dataset.repo_id=local/policy_demo_rollouts --dataset.root=$(POLICY_DEMO)/rollouts

test: setup
	bash scripts/system_deps.sh
	$(PY) -m ruff check dexteleop tests benchmarks studies scripts
	.venv/bin/lint-imports
	$(PY) -m pytest -n auto --dist loadgroup

# The test suite with line coverage of dexteleop/ (commands run as child processes are not
# measured).
coverage: setup
	$(PY) -m pytest -n auto --dist loadgroup --cov=dexteleop --cov-report=term-missing:skip-covered

lint: setup
	$(PY) -m ruff check dexteleop tests benchmarks studies scripts
	$(PY) -m ruff format --check dexteleop tests benchmarks studies scripts
	.venv/bin/lint-imports

bench: setup
	for b in benchmarks/bench_*.py; do $(PY) $$b || exit 1; done

# Mutation testing of the safety and data modules (docs/testing.md); outside CI: the full
# pass takes hours on two cores. One group: `make mutation GROUPS=limiter`; a random
# sample of a group's mutants: `make mutation GROUPS=writer MUTATION_ARGS="--sample 80 --seed 16"`.
mutation: setup
	$(PY) -m pip install --quiet -e '.[mutation]'
	$(PY) scripts/mutation.py $(GROUPS) $(MUTATION_ARGS)
