#!/usr/bin/env bash
# Learning curves on antmaze-medium at the cpu profile (issue 14), to choose the suite's cpu length
# from measured curves as door/drawer does (bench/diagnostics/choose_length.py): each method's
# run, evaluated every 10k updates (the protocol's checkpoint spacing) with THE evaluation, past
# the provisional 100k. Method-major within a seed, so a cut-short sweep still compares methods.
# Resumable: bench/diagnostics/curve.py keeps each curve's state beside its JSONL
# (docs/diagnostics/data/curve-antmaze-medium-cpu-<method>-seed<k>.{jsonl,pt}); a rerun continues.
# Needs antmaze/medium-v1 in the cache (rewardless datasets get antmaze/medium-v1).
#
#   nohup nice bash bench/sweeps/antmaze_curves.sh > runs/antmaze-curves.log 2>&1 &
#   SEEDS="0 1" METHODS="no-sharing cuds" STEPS=150000 bash bench/sweeps/antmaze_curves.sh
#
# Then: python bench/diagnostics/choose_length.py --every 10000 --lookahead 30000 \
#   --group no-sharing=curve-antmaze-medium-cpu-no-sharing-seed0,... (one group per method)
set -euo pipefail
cd "$(dirname "$0")/../.."
for seed in ${SEEDS:-0}; do
  for method in ${METHODS:-no-sharing cuds uds cds}; do
    .venv/bin/python bench/diagnostics/curve.py --suite antmaze-medium --profile cpu \
      --method "$method" --seed "$seed" --steps "${STEPS:-150000}" --eval-every 10000 \
      --threads "${THREADS:-1}"
  done
done
