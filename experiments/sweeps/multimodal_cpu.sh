#!/usr/bin/env bash
# Table 1 of the example-based paper at the cpu profile (issue 12): CEBORL, RCE, ORIL, d-CQL and
# BC on the five multimodal tasks, seed k of every method and task before seed k+1 (the plan is
# seed-major), so a sweep cut short still gives whole seeds; one command for all seeds, so a
# worker freed at the end of seed k starts seed k+1 instead of waiting for the last run of seed k.
# BC trains once per seed and writes all five tasks' results.
# Resumable: finished runs are skipped, an interrupted one resumes from its last checkpoint
# (runs/checkpoints/). Needs the full data in the cache:
#   rewardless datasets get multimodal/replay-v1 multimodal/success-examples-v1
#
#   bash experiments/sweeps/multimodal_cpu.sh                 # seeds 0-2, one worker
#   SEEDS="0,1" WORKERS=2 THREADS=1 bash experiments/sweeps/multimodal_cpu.sh
#   FORCE=1 bash experiments/sweeps/multimodal_cpu.sh         # rerun stale results (a config changed;
#                                                       # the old files go to results/history/)
set -euo pipefail
cd "$(dirname "$0")/../.."
METHODS=${METHODS:-ceborl,rce-examples,oril,d-cql,bc}
.venv/bin/python -m benchmark.cli run --profile cpu --suite multimodal --methods "$METHODS" ${DEADLINE:+--deadline "$DEADLINE"} \
  --seeds "${SEEDS:-0,1,2}" --workers "${WORKERS:-1}" ${RESULTS:+--results "$RESULTS"} \
  ${THREADS:+--threads "$THREADS"} ${FORCE:+--force}
