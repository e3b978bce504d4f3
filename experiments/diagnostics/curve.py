"""A learning curve past a profile's length: train one run longer, evaluating as the protocol does.

    python experiments/diagnostics/curve.py --suite multimodal --profile cpu --method ceborl \\
        --task door-open --seed 0 --steps 30000 --eval-every 1000
        [--out docs/diagnostics/data/curve-multimodal-cpu-ceborl-door-open-seed0.jsonl]

Issues 11 and 12 choose a profile's length "from measured curves": the shortest length at which
the final checkpoints' scores are stable. A protocol fixes its length, so its results cannot
show what comes after it; this trains the same run (`benchmark.runner.loop.setup`: the
protocol's data, config, seeding and agent) for ``--steps`` updates, evaluates every
``--eval-every`` with THE evaluation (the protocol's reset seeds and episode count), and appends
one JSON line per evaluation (successes per task, the mean of the update's scalars since the last
one, updates/s, the CPU). Its numbers are curves, not results: they never enter a table.
It trains through the runner's own `benchmark.runner.loop.Trainer` (the one training loop).
Resumable: the agent and RNG states are saved beside the output at every evaluation
(``<out>.pt``, `benchmark.runner.checkpoints`: checksummed, never unpickling code); a rerun
continues, and a larger ``--steps`` extends a finished curve. The state
records the protocol's and the config's hashes: a rerun whose protocol or config differs (a
changed default, another ``--set``) stops with an error naming the file instead of appending
another training to it (a state saved before the hashes were recorded is continued as it is).

``--set FIELD=VALUE`` (repeatable; a dotted field reaches a nested config, VALUE is JSON) trains
with one setting changed, for a sweep of it (issue 12's CEBORL beta): the output's name then ends
in the settings (``...-seed0-beta0.3.jsonl``, ``...-seed0-encoderstandardize.jsonl``) and its
start line records them.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

import numpy as np
import torch
from cql_report import DATA_DIR  # this folder is on sys.path when a script here runs

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from benchmark import numerics  # noqa: E402
from benchmark.agent import config_hash, config_to_dict  # noqa: E402
from benchmark.processes import keep_freed_memory  # noqa: E402
from benchmark.provenance import code_version, hardware  # noqa: E402
from benchmark.runner import checkpoints  # noqa: E402
from benchmark.runner.loop import Trainer, setup  # noqa: E402
from benchmark.runner.plan import plan, share_training  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--suite", required=True)
    ap.add_argument("--profile", default="cpu")
    ap.add_argument("--method", required=True)
    ap.add_argument("--task", help="per-task suites: the task")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, required=True)
    ap.add_argument("--eval-every", type=int, required=True)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--out-dir", type=Path, default=DATA_DIR,
                    help="folder of the default --out name (a sweep run from a worktree writes "
                         "into the main checkout's)")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="config override, JSON value (repeatable): --set beta=0.3")
    args = ap.parse_args()
    overrides, tag = parse_overrides(args.set)
    torch.set_num_threads(args.threads)
    keep_freed_memory()
    runs = share_training(plan(args.profile, [args.suite], [args.method], seeds=[args.seed],
                               tasks=[args.task] if args.task else None))
    (spec,) = [r for r in runs if r.task in (None, args.task) or args.task in r.covers]
    out = args.out or (args.out_dir / (
        f"curve-{args.suite}-{args.profile}-{spec.method}"
        f"{'-' + args.task if args.task else ''}-seed{args.seed}{tag}.jsonl"))
    ckpt = out.with_suffix(".pt")
    s = setup(spec, overrides=overrides)
    hashes = {"protocol_hash": s.protocol.hash, "config_hash": config_hash(s.config)}
    trainer = Trainer(s)
    elapsed = 0.0
    if ckpt.exists():
        try:
            state = checkpoints.load(ckpt)
        except checkpoints.CheckpointError as err:
            raise SystemExit(f"{ckpt}: {err}; remove it and {out.name} to start over") from None
        for key, now in hashes.items():
            if state.get(key, now) != now:
                raise SystemExit(
                    f"{ckpt}: this curve was trained with {key.split('_')[0]} {state[key]}, "
                    f"this run's is {now} (a changed default or --set); not appending to "
                    f"{out.name}: give --out a new file, or remove both to start over")
        trainer.restore(state)
        elapsed = state["elapsed"]
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("a") as log:
        if trainer.step == 0:
            log.write(json.dumps({"event": "start", "run": spec.key, "steps": args.steps,
                                  "eval_every": args.eval_every, "code": code_version(),
                                  "cpu": hardware().get("cpu"), "hardware": hardware(),
                                  "numerics": numerics.of_run(config_to_dict(s.config)),
                                  "threads": args.threads, **hashes,
                                  "overrides": overrides}) + "\n")
        while trainer.step < args.steps:
            t0 = time.perf_counter()
            n = min(args.eval_every, args.steps - trainer.step)
            train = trainer.train_to(trainer.step + n)
            dt = time.perf_counter() - t0
            elapsed += dt
            outcomes = trainer.evaluate()
            log.write(json.dumps({
                "event": "eval", "step": trainer.step, "updates_per_s": round(n / dt, 2),
                "success": {t: [o.success for o in v] for t, v in outcomes.items()},
                "train": train}) + "\n")
            log.flush()
            checkpoints.save(ckpt, {**trainer.state(), "elapsed": elapsed, **hashes})
            print(f"{spec.key} step {trainer.step}: " + ", ".join(
                f"{t} {np.mean([o.success for o in v]):.2f}" for t, v in outcomes.items()),
                flush=True)
    s.env.close()


def saved_agent(suite: str, profile: str, method: str, seed: int, state: str,
                sets: list[str]):
    """A multi-task run's setup, its RNG and its agent, from a curve's saved state.

    `state`: a curve's ``.pt`` (the agent trained to its last evaluation) or ``-`` (a fresh
    agent); `sets`: ``FIELD=VALUE`` items as ``--set``'s (a state trained with another config).
    For diagnostics that read a curve's agent (failure_values.py, antmaze_rollouts.py).
    """
    (spec,) = share_training(plan(profile, [suite], [method], seeds=[seed], tasks=None))
    s = setup(spec, overrides=parse_overrides(sets)[0])
    rng, agent = s.fresh()
    if state != "-":
        try:
            agent.load_state_dict(checkpoints.load(Path(state))["agent"])
        except checkpoints.CheckpointError as err:
            raise SystemExit(f"{state}: {err}") from None
    return s, rng, agent


def parse_overrides(items: list[str]) -> tuple[dict, str]:
    """``FIELD=VALUE`` items as a nested override table, and the file-name tag they give."""
    table: dict = {}
    tag = ""
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise SystemExit(f"--set {item!r}: expected FIELD=VALUE (VALUE in JSON)")
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            raise SystemExit(f"--set {item!r}: VALUE is not JSON") from None
        *parents, leaf = key.split(".")
        node = table
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
        shown = value if isinstance(value, str) else raw
        tag += "-" + re.sub(r"[^A-Za-z0-9._-]", "_", f"{leaf}{shown}")
    return table, tag


if __name__ == "__main__":
    main()
