#!/usr/bin/env bash
# The door/drawer table at the cpu protocol (issues 11 and 44): every method of seed k before seed
# k+1 (one seed-major plan, so a worker freed at the end of seed k starts seed k+1), so a sweep
# cut short still gives whole seeds. float32 critics on every machine (doordrawer-cpu.toml).
# Finished runs are skipped; an interrupted one resumes from its last 5k checkpoint under
# runs/checkpoints/ on the same machine (checkpoints never enter git: a run cut off by the end of
# a session starts over in the next, so give DEADLINE). --force replaces results of an earlier
# protocol or config (stale), keeping them under leaderboard/results/history/. Cost: see
# experiments/sweeps/README.md.
#
#   bash experiments/sweeps/doordrawer_cpu.sh                 # all seeds, one worker
#   SEEDS="0,1" WORKERS=2 bash experiments/sweeps/doordrawer_cpu.sh
#   THREADS=1 bash experiments/sweeps/doordrawer_cpu.sh       # one core, the other left free
#   DEADLINE=11:45 WORKERS=2 bash experiments/sweeps/doordrawer_cpu.sh   # start nothing that ends later
set -euo pipefail
cd "$(dirname "$0")/../.."
METHODS=${METHODS:-uds,cuds,no-sharing,bc,random,cds,sharing-all,reward-predictor,vice,rce,acl}
.venv/bin/python -m benchmark.cli run --profile cpu --suite doordrawer --methods "$METHODS" ${DEADLINE:+--deadline "$DEADLINE"} \
  --seeds "${SEEDS:-0,1,2}" --workers "${WORKERS:-1}" --force ${RESULTS:+--results "$RESULTS"} \
  ${THREADS:+--threads "$THREADS"}
