"""Updates/s of every data-sharing method on doordrawer/multitask-v1 (batch 256, 1 thread).

Each method's update includes its own ``sample()`` (relabeling, rewards) and sharing weights;
bare CQL on a fixed batch is timed in the same process between methods as the reference, so
numbers from a loaded machine can still be compared. Classifier pre-training (Reward Predictor,
VICE) happens at construction, ACL's representation pretraining before the first update: both
are reported separately (``--methods acl``: not in the default family, its paper pretraining is
200k steps).

    python perf/bench_data_sharing.py [--steps 20] [--methods uds,cuds] [--profile cpu]
        [--data-profile smoke]
"""

import argparse
import time

import numpy as np
import torch

from baselines.learners.cql import CQL
from baselines.learners.cql import Config as CQLConfig
from benchmark import protocol
from benchmark.agent import AgentSpec, load_method, run_config
from benchmark.evaluate import make_env
from benchmark.runner.loop import load_data

FAMILY = "no-sharing,sharing-all,cds,uds,cuds,reward-predictor,vice,rce"


def bare_cql(steps: int) -> float:
    learner = CQL(43, 4, CQLConfig())
    g = torch.Generator().manual_seed(0)
    b = {"observations": torch.randn(256, 43, generator=g), "actions": torch.rand(256, 4) * 2 - 1,
         "rewards": torch.zeros(256), "next_observations": torch.randn(256, 43, generator=g),
         "terminated": torch.zeros(256)}
    learner.update(b)
    t = time.perf_counter()
    for _ in range(steps):
        learner.update(b)
    return steps / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--methods", default=FAMILY)
    ap.add_argument("--profile", default="paper",
                    help="whose method configs: paper defaults, or a profile's overrides")
    ap.add_argument("--data-profile", default="cpu",
                    help="whose door/drawer data (protocol): cpu (80k), smoke (the tiny set)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    p = protocol.get("doordrawer", args.data_profile)
    env = make_env(p)
    cache = {}
    for name in args.methods.split(","):
        m = load_method(name)
        if m.data.view not in cache:
            cache[m.data.view] = load_data(m, p, None)[0]
        spec = AgentSpec("doordrawer", p.tasks, None, env.observation_space, env.action_space,
                         cache[m.data.view], None, 0)
        t = time.perf_counter()
        agent = m(run_config(m, "doordrawer", args.profile), spec)
        build = time.perf_counter() - t
        rng = np.random.default_rng(0)
        t = time.perf_counter()
        agent.update(agent.sample(rng))
        first = time.perf_counter() - t
        t = time.perf_counter()
        for _ in range(args.steps):
            agent.update(agent.sample(rng))
        ups = args.steps / (time.perf_counter() - t)
        ref = bare_cql(args.steps)
        print(f"{name:17s} {ups:6.2f} updates/s  (bare CQL same process: {ref:6.2f}/s, "
              f"ratio {ups / ref:4.2f}); construction {build:5.1f} s, first update {first:5.1f} s",
              flush=True)


if __name__ == "__main__":
    main()
