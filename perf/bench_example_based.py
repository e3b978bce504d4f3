"""State updates/s of the example-based learners at the paper's settings and at smaller ones.

    python perf/bench_example_based.py [--seconds 10] [--repeats 2] [--threads 1]
                                        [--out runs/perf/example_based.json]

Why: the multimodal ``cpu`` profile learns from the 39-d state, and its config file
(baselines/configs/multimodal-cpu.toml) may shrink the networks and the sampled-action count
below App. B.2's only for a measured reason. This measures, per learner, the update rate at

- ``paper``: the multimodal ``paper`` configs with the ``identity`` encoder (App. B.2: 3x256
  networks, 2 critics, 16 sampled actions per source, batch 256);
- ``small``: the same with 2x256 networks and 4 sampled actions (the door/drawer cpu config's
  sizes, baselines/configs/doordrawer-cpu.toml),

for CEBORL (`baselines.ceborl.CEBORL`: the example-based RCE learner plus Eq. 10 (a); RCE without
(a) costs the same less one critic pass) and the CQL learner of ORIL and d-CQL
(`baselines.learners.cql.CQL`), on synthetic batches (the cost does not depend on the values).
Variants are warmed up, then timed round-robin, so load from other processes hits all alike.
Records the CPU model, torch threads and the load average.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from anywhere without install
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_images import ACT, STATE, observations, round_robin  # noqa: E402

from baselines.ceborl import CEBORL  # noqa: E402
from baselines.learners.cql import CQL  # noqa: E402
from benchmark.agent import load_method, run_config  # noqa: E402
from benchmark.provenance import code_version, hardware, package_versions  # noqa: E402

#: The ``small`` variant's changes to a CQL config (the door/drawer cpu config's sizes).
SMALL = {"hidden_dims": (256, 256), "num_samples": 4}


def _cql(cql, size: str):
    cql = dataclasses.replace(cql, encoder="identity")
    return dataclasses.replace(cql, **SMALL) if size == "small" else cql


def build(name: str, batch: int) -> Callable[[], object]:
    """One update of variant ``<learner>-<size>`` as a closure over its learner and a batch."""
    learner_name, size = name.rsplit("-", 1)
    rng = np.random.default_rng(0)
    actions = torch.from_numpy(rng.uniform(-1, 1, (batch, ACT)).astype(np.float32))
    if learner_name == "ceborl":
        config = run_config(load_method("ceborl"), "multimodal", "paper")
        rce = dataclasses.replace(config.rce, cql=_cql(config.rce.cql, size))
        learner = CEBORL(STATE, ACT, rce, 0, beta=config.beta, mu=config.mu)
        b = {k: observations(batch, False, rng, "cpu") for k in
             ("observations", "next_observations", "future_observations",
              "success_observations")}
        b["actions"] = actions
        return lambda: learner.update(b)
    if learner_name == "cql":
        cql = _cql(run_config(load_method("oril"), "multimodal", "paper").cql, size)
        learner = CQL(STATE, ACT, cql)
        b = {"observations": observations(batch, False, rng, "cpu"), "actions": actions,
             "next_observations": observations(batch, False, rng, "cpu"),
             "rewards": torch.zeros(batch), "terminated": torch.zeros(batch)}
        return lambda: learner.update(b)
    raise ValueError(f"unknown variant {name!r}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--threads", type=int, default=1, help="torch threads (default: 1)")
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--seconds", type=float, default=10.0, help="per variant and round")
    p.add_argument("--repeats", type=int, default=2, help="rounds over all variants")
    p.add_argument("--variants", default="ceborl-paper,ceborl-small,cql-paper,cql-small")
    p.add_argument("--out", default="runs/perf/example_based.json")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    load_start = os.getloadavg()
    names = args.variants.split(",")
    updates = {}
    for name in names:
        updates[name] = build(name, args.batch)
        for _ in range(2):
            updates[name]()
    rates = round_robin(updates, args.seconds, args.repeats, "cpu")
    medians = {k: statistics.median(v) for k, v in rates.items()}
    out = {"variants": {k: {"updates_per_s": medians[k], "rounds": rates[k]} for k in names},
           "small": SMALL, "batch": args.batch, "threads": torch.get_num_threads(),
           "hardware": hardware(), "code_version": code_version(),
           "packages": dict(package_versions()),
           "loadavg": {"start": load_start, "end": os.getloadavg()}}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    for k in names:
        print(f"{k:14s} {medians[k]:7.2f} updates/s")
    print(f"CPU {out['hardware'].get('cpu')}, {out['threads']} thread(s), load "
          f"{load_start[0]:.1f} -> {out['loadavg']['end'][0]:.1f}; wrote {args.out}")


if __name__ == "__main__":
    main()
