"""The critic's values at a domain's failure states against the rest, from a curve's saved state.

    python experiments/diagnostics/failure_values.py --suite antmaze-medium --method no-sharing \\
        --state docs/diagnostics/data/curve-antmaze-medium-cpu-no-sharing-seed0.pt

Issue 14: on antmaze/medium-v2 the CQL critic diverged after the behaviour-cloning warm-up. The
data's episodes mostly end where the ant lands on its back (`benchmark.envs.Domain.failure`), a
state no row starts from, so nothing trains the critic there and the last transition of each such
episode bootstraps from an extrapolated value. This prints, for the rows whose next state is a
failure and for 3,000 others (or all, when fewer): how far the standardised next state lies from
the data (max |z| over dims), min_e Q(s', pi(s')), min_e Q(s, a) at the data's action, and how far
a uniform random action's value lies above the data action's (percentiles 5/50/95). A curve state
(`curve.py`'s ``.pt`` in this folder) or ``-`` (a fresh agent); ``--set`` as curve.py's, for a
state trained with another config.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch
from curve import saved_agent  # this folder is on sys.path when a script here runs

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from benchmark import envs  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--suite", required=True)
    ap.add_argument("--profile", default="cpu")
    ap.add_argument("--method", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--state", required=True, help="a curve's .pt, or - for a fresh agent")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="config override as curve.py's (a state trained with another config)")
    args = ap.parse_args()
    s, rng, agent = saved_agent(args.suite, args.profile, args.method, args.seed, args.state,
                              args.set)
    learner, data = agent.learner, agent.sampler.data
    failed = envs.get(s.protocol.domain).failed(data.next_observations)
    print(f"{args.suite} {args.method} {args.state}: {int(failed.sum())} of {len(failed)} rows "
          "end in a failure state")
    if not failed.any():
        return
    rows = np.concatenate([np.flatnonzero(failed),
                           rng.choice(np.flatnonzero(~failed), min(3000, int((~failed).sum())),
                                      replace=False)])
    n = int(failed.sum())
    with torch.no_grad():
        nxt = torch.as_tensor(data.next_observations[rows])
        z = learner.encoder(nxt).abs().amax(1).numpy()
        q_next = learner.q_values(nxt, torch.tanh(learner.actor(learner.encoder(nxt))[0])).numpy()
        obs = torch.as_tensor(data.observations[rows])
        q_data = learner.q_values(obs, agent.actions.to_unit(data.actions[rows])).numpy()
        uniform = torch.rand(len(rows), data.actions.shape[1], generator=torch.Generator()
                             .manual_seed(0)) * 2 - 1
        q_uniform = learner.q_values(obs, uniform).numpy()

    def pct(x: np.ndarray) -> str:
        return " / ".join(f"{v:.4g}" for v in np.percentile(x, [5, 50, 95]))

    for name, x in (("max |z| of s'", z), ("Q(s', pi(s'))", q_next), ("Q(s, a_data)", q_data),
                    ("Q(s, a~U) - Q(s, a_data)", q_uniform - q_data)):
        print(f"  {name:24s} failure: {pct(x[:n]):>32s}   others: {pct(x[n:]):>32s}")
    s.env.close()


if __name__ == "__main__":
    main()
