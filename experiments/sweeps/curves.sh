#!/usr/bin/env bash
# Learning curves past a profile's provisional length, to choose the length from measured curves
# (experiments/diagnostics/choose_length.py) as door/drawer does: each run evaluated every EVERY updates
# (the protocol's checkpoint spacing) with THE evaluation. Method-major within a seed, so a
# cut-short sweep still compares methods. Resumable: experiments/diagnostics/curve.py keeps each curve's
# state beside its JSONL (docs/diagnostics/data/curve-<suite>-<profile>-<method>[-<task>]-seed<k>
# .{jsonl,pt}); a rerun continues, a larger STEPS extends a finished curve. Needs the suite's data
# in the cache (rewardless datasets get ...). OUT_DIR: the folder of the curves (default this
# checkout's docs/diagnostics/data; from a worktree, the main checkout's).
#
#   # issue 14: antmaze-medium (multi-task: one curve per method and seed)
#   SUITE=antmaze-medium nohup nice bash experiments/sweeps/curves.sh > runs/curves-antmaze.log 2>&1 &
#   # issue 12: multimodal (per task: one curve per method, task and seed; BC trains once for
#   # all tasks, so give it one task: its curve holds every task's evaluations)
#   SUITE=multimodal METHODS="ceborl rce-examples" TASKS="door-open lever-pull" EVERY=1000 \
#     STEPS=30000 bash experiments/sweeps/curves.sh
#   # issue 12: CEBORL's beta, one setting per curve (SET: one FIELD=VALUE of curve.py --set)
#   for b in 0.1 0.3 3.0; do SUITE=multimodal METHODS=ceborl TASKS="door-open lever-pull" \
#     EVERY=1000 STEPS=30000 SET="beta=$b" bash experiments/sweeps/curves.sh; done
#
# Then: python experiments/diagnostics/choose_length.py --every EVERY --lookahead 30000 \
#   --group no-sharing=curve-antmaze-medium-cpu-no-sharing-seed0,... (one group per method)
set -euo pipefail
cd "$(dirname "$0")/../.."
: "${SUITE:?set SUITE (antmaze-medium, antmaze-large, multimodal, doordrawer)}"
for seed in ${SEEDS:-0}; do
  for method in ${METHODS:-no-sharing cuds uds cds}; do
    for task in ${TASKS:--}; do  # "-": a multi-task suite, no --task
      extra=()
      [ "$task" != - ] && extra=(--task "$task")
      .venv/bin/python experiments/diagnostics/curve.py --suite "$SUITE" --profile "${PROFILE:-cpu}" \
        --method "$method" --seed "$seed" --steps "${STEPS:-150000}" \
        --eval-every "${EVERY:-10000}" --threads "${THREADS:-1}" ${SET:+--set "$SET"} \
        ${OUT_DIR:+--out-dir "$OUT_DIR"} "${extra[@]}"
    done
  done
done
