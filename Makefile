# Rewardless - every target runs from the repository root.
PY ?= .venv/bin/python
PROFILE ?= smoke
WORKERS ?= 2
export MUJOCO_GL ?= egl

.PHONY: install test regression regression-update lint bench data tables site reproduce-tables \
	wheel-check clean ant-reacher antmaze-data

install:  ## create .venv with the pinned versions behind every published number
	test -x $(PY) || python3.11 -m venv .venv || python3 -m venv .venv
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e '.[dev]'

test:  ## the test suite, without the regression check's mutation test (make regression runs it), over $(WORKERS) processes
	$(PY) -m pytest -q -x --timeout=900 --durations=25 -m "not regression" -n $(WORKERS) --dist loadfile

regression:  ## retrain every reference baseline (toy suite, ci profile) against the committed bands, then show the check catches injected bugs
	$(PY) -m benchmark.cli regression check --workers $(WORKERS)
	$(PY) -m pytest -q -x --timeout=900 -m regression -n $(WORKERS) tests/test_regression_mutations.py

regression-update:  ## remake leaderboard/regression/bands.json from seeds 0-4; commit it saying why the bands moved
	$(PY) -m benchmark.cli regression update --seeds 0-4 --workers $(WORKERS)

wheel-check:  ## build the wheel, install it in a fresh venv outside the checkout, run the toy suite
	.ci/wheel-smoke $(PY)

lint:
	$(PY) -m ruff check benchmark baselines tests perf experiments tools

bench:
	$(PY) perf/run_all.py

data:  ## generate (or download) and verify the door/drawer datasets
	$(PY) -m benchmark.cli datasets get doordrawer/multitask-v1 doordrawer/multitask-tiny-v1 --workers $(WORKERS)

REACHER ?= antmaze/ant-goal-reacher-v1
ant-reacher:  ## train (or resume) the AntMaze goal reacher REACHER (default v1, the one the v2 data use) and publish it into datasets/$(REACHER)/ (hours on CPU)
	$(PY) tools/train_ant_reacher.py $(REACHER)

antmaze-data:  ## generate the AntMaze datasets (needs `make ant-reacher` first) and print their card figures (~25 min per 1M transitions per worker)
	$(PY) -m benchmark.cli datasets get antmaze/medium-v2 antmaze/large-v2 antmaze/medium-tiny-v1 antmaze/large-tiny-v1 --workers $(WORKERS)
	$(PY) tools/antmaze_figures.py antmaze/medium-v2 --goal-episodes 20
	$(PY) tools/antmaze_figures.py antmaze/large-v2 --goal-episodes 20

tables:  ## render every table from existing results only (seconds)
	$(PY) -m benchmark.cli tables --profile $(PROFILE)

site:  ## build the static leaderboard site (leaderboard/site/) from results and submissions
	$(PY) -m benchmark.cli leaderboard build

# The main job. Without PROFILE on the command line: the quick slice of the committed cpu
# results (door/drawer BC and Random, seed 0: real numbers in ~6 min on 2 cores, ~10 with the
# data's generation); with
# PROFILE=smoke|cpu|paper: every cell the paper tables need at that profile.
reproduce-tables:  ## retrain a slice of the committed cpu results (or every cell at PROFILE=...) into runs/reproduce/, compare cell by cell
	$(PY) -m benchmark.cli reproduce $(if $(filter command line environment,$(origin PROFILE)),--profile $(PROFILE),--quick) --workers $(WORKERS)
