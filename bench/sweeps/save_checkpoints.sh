#!/usr/bin/env bash
# Before a session stops mid-sweep: stage the checkpoints of the runs still under way
# (runs/checkpoints/<profile>/..., ignored by git, hence -f) and unstage those whose run has
# finished since (the runner moved them to runs/checkpoints/final/, which stays out), so that the
# next session resumes the runs even on a fresh machine. Stages only; the commit is yours:
#
#   bash bench/sweeps/save_checkpoints.sh && git commit -m "...: checkpoints for the next session"
set -euo pipefail
cd "$(dirname "$0")/../.."
root=runs/checkpoints
# The runner's checkpoints lie under one folder per profile (benchmark.protocol.PROFILES); other
# folders there are not runs (e.g. a goal reacher's training, tools/train_ant_reacher.py).
profiles=(smoke cpu paper ci)
mapfile -t live < <(for p in "${profiles[@]}"; do
  if [ -d "$root/$p" ]; then find "$root/$p" -name '*.pt'; fi
done | sort)
((${#live[@]})) && git add -f -- "${live[@]}"
git ls-files -- "$root" | while read -r f; do
  [ -e "$f" ] || git rm -q --cached -- "$f"
done
git status --short -- "$root"
