#!/usr/bin/env bash
# The AntMaze rows of the data-sharing paper's Tables 1 and 3 at the cpu protocol (issue 14):
# every method the tables name on SUITE (antmaze-medium by default; antmaze-large the same way),
# seed k of every method before seed k+1 (one seed-major plan, so a worker freed at the end of
# seed k starts seed k+1), so a sweep cut short still gives whole seeds.
# Resumable: finished runs are skipped, an interrupted one resumes from its last checkpoint
# (runs/checkpoints/, committed with -f at the end of a session so the next one continues it).
# The protocol's length (70k) was chosen by the curves of docs/diagnostics/antmaze.md: results
# of another length are stale, and --force (kept under history/) replaces them.
# Needs the suite's data in the cache (rewardless datasets get antmaze/medium-v2).
#
#   bash experiments/sweeps/antmaze_cpu.sh                              # antmaze-medium, seeds 0-2
#   SUITE=antmaze-large SEEDS="0" WORKERS=2 THREADS=1 bash experiments/sweeps/antmaze_cpu.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
SUITE=${SUITE:-antmaze-medium}
.venv/bin/python -m benchmark.cli run --profile cpu --suite "$SUITE" ${METHODS:+--methods "$METHODS"} ${DEADLINE:+--deadline "$DEADLINE"} \
  --seeds "${SEEDS:-0,1,2}" --workers "${WORKERS:-1}" --force ${RESULTS:+--results "$RESULTS"} \
  ${THREADS:+--threads "$THREADS"}
