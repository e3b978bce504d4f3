"""Where an AntMaze policy goes: per evaluation episode, distance walked, closest approach, falls.

    python experiments/diagnostics/antmaze_rollouts.py --suite antmaze-medium --method no-sharing \\
        --state docs/diagnostics/data/curve-antmaze-medium-cpu-no-sharing-seed0.pt [--episodes 2]

Issue 14: a curve's success counts say whether the ant reached a goal, not why it did not. For a
curve state (`curve.py`'s ``.pt`` in this folder, or ``-`` for a fresh agent) this rolls the
policy out as THE evaluation does (`benchmark.evaluate.evaluate`, the protocol's first
``--episodes`` reset seeds per task) and prints one line per episode: success, the torso's path
length, its distance to the task's goal at the start, the closest it came and when, the end, and
the first step it lay on its back (the domain's failure test, `benchmark.envs.Domain.failed`).
``--set`` as curve.py's, for a state trained with another config.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from curve import saved_agent  # this folder is on sys.path when a script here runs

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from benchmark import envs  # noqa: E402
from benchmark.evaluate import evaluate  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--suite", required=True, choices=["antmaze-medium", "antmaze-large"])
    ap.add_argument("--profile", default="cpu")
    ap.add_argument("--method", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--state", required=True, help="a curve's .pt, or - for a fresh agent")
    ap.add_argument("--episodes", type=int, default=2, help="reset seeds per task")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    args = ap.parse_args()
    s, _, agent = saved_agent(args.suite, args.profile, args.method, args.seed, args.state,
                              args.set)
    domain = envs.get(s.protocol.domain)
    env = s.env.unwrapped
    print(f"{args.suite} {args.method} {args.state}: success, path m, goal distance start -> "
          "closest (step) -> end m, first step on its back")
    for task in s.protocol.tasks:
        goal = env.goals[env.tasks.index(task)]
        states: dict[int, list[np.ndarray]] = {}

        def observe(_task: str, seed: int, _step: int, e, states=states) -> None:
            states.setdefault(seed, []).append(e.unwrapped.state)  # `state` is a copy

        outcomes = evaluate(agent.act, s.env, task, s.protocol.eval_seeds[: args.episodes],
                            observe=observe)
        for outcome in outcomes:
            path = np.stack(states[outcome.reset_seed])
            xy = path[:, :2]
            dist = np.linalg.norm(xy - goal, axis=1)
            down = np.flatnonzero(domain.failed(path))
            print(f"  {task} seed {outcome.reset_seed}: {'yes' if outcome.success else 'no ':3s} "
                  f"path {np.linalg.norm(np.diff(xy, axis=0), axis=1).sum():6.1f}  "
                  f"{dist[0]:5.1f} -> {dist.min():5.1f} ({int(dist.argmin())}) -> {dist[-1]:5.1f}"
                  f"  {'never' if not len(down) else int(down[0])}")
    s.env.close()


if __name__ == "__main__":
    main()
