#!/usr/bin/env bash
# The door/drawer table at the cpu protocol (issue 11, part 3): every method of seed k before seed
# k+1 (one seed-major plan, so a worker freed at the end of seed k starts seed k+1), so a sweep
# cut short still gives whole seeds. Resumable: finished runs are skipped, an
# interrupted one resumes from its last 5k checkpoint (runs/checkpoints/, committed with -f at the
# end of a session so the next one continues it). --force replaces results of an earlier cpu
# protocol (stale), keeping them under leaderboard/results/history/. Cost at the 80k protocol:
# ~2.2 h of one core per CQL-family run (ACL: + ~15 min of pretraining before its first update),
# ~20 core-hours a seed.
#
#   bash bench/sweeps/doordrawer_cpu.sh                 # all seeds, one worker
#   SEEDS="0,1" WORKERS=2 bash bench/sweeps/doordrawer_cpu.sh
#   THREADS=1 bash bench/sweeps/doordrawer_cpu.sh       # one core, the other left free
set -euo pipefail
cd "$(dirname "$0")/../.."
METHODS=${METHODS:-uds,cuds,no-sharing,bc,random,cds,sharing-all,reward-predictor,vice,rce,acl}
.venv/bin/python -m benchmark.cli run --profile cpu --suite doordrawer --methods "$METHODS" \
  --seeds "${SEEDS:-0,1,2}" --workers "${WORKERS:-1}" --force ${RESULTS:+--results "$RESULTS"} \
  ${THREADS:+--threads "$THREADS"}
