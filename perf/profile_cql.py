"""Where one CQL update's time goes: per phase and per op (torch.profiler), at the cpu shape.

    python perf/profile_cql.py [--threads 1] [--hidden 256,256] [--samples 4] [--dtype float32]
        [--updates 60] [--allocator default|keep] [--out runs/perf/cql_profile.json]

Phases are timed by calling the learner's own pieces one after another, exactly as
`baselines.learners.cql.CQL.update` composes them (noise, actor forward at s and s', critic loss,
actor loss, backward, Adam, target update), with wall-clock time per phase summed over
``--updates`` updates after a warm-up. The op table is torch.profiler's self CPU time per op over
the same updates. Both go to the JSON file and a short text report; the CPU model is recorded.
``--allocator keep`` first calls `benchmark.processes.keep_freed_memory` as the runner does (glibc
keeps freed activation buffers instead of unmapping them); ``default`` leaves malloc as it is, so
the pair shows what that setting buys on the machine at hand (`make bench` runs both).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from collections import defaultdict
from dataclasses import replace
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from anywhere without install

from baselines.learners.cql import CQL, Config  # noqa: E402
from benchmark.processes import keep_freed_memory  # noqa: E402
from benchmark.provenance import hardware  # noqa: E402

MATMUL_OPS = ("aten::mm", "aten::bmm", "aten::baddbmm", "aten::addmm", "aten::matmul")


def phases_of_one_update(learner: CQL, batch: dict[str, torch.Tensor],
                         clock: dict[str, float]) -> None:
    """One update, as `CQL.update` does it, with each phase's wall time added to `clock`."""
    def lap(name: str, t0: float) -> float:
        t1 = time.perf_counter()
        clock[name] += t1 - t0
        return t1

    t = time.perf_counter()
    obs, next_obs = batch["observations"], batch["next_observations"]
    b = obs.shape[0]
    weights = obs.new_ones(b)
    noise = learner.sample_noise(b)
    bc = obs.new_tensor(0.0)
    t = lap("noise", t)
    pi_obs = learner.actor(obs)
    with torch.no_grad():
        pi_next = learner.actor(next_obs)
    t = lap("actor forward (s, s')", t)
    critic_loss, _ = learner.critic_loss(obs, batch["actions"], batch["rewards"], next_obs,
                                         batch["terminated"], weights, pi_obs, pi_next, noise)
    t = lap("critic + conservative loss (forward)", t)
    actor_loss, _ = learner.actor_loss(obs, batch["actions"], weights, pi_obs, noise, bc)
    t = lap("actor loss (forward)", t)
    learner.optimizer.zero_grad(set_to_none=True)
    (critic_loss + actor_loss).backward()
    t = lap("backward", t)
    learner.optimizer.step()
    t = lap("Adam", t)
    with torch.no_grad():
        torch._foreach_lerp_(learner._target, learner._online, learner.settings.tau)
    lap("target update", t)


def main() -> None:
    """Profile and report."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--hidden", default="256,256")
    p.add_argument("--samples", type=int, default=4)
    p.add_argument("--dtype", default="float32")
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--updates", type=int, default=60)
    p.add_argument("--allocator", choices=("default", "keep"), default="keep")
    p.add_argument("--out", default="runs/perf/cql_profile.json")
    args = p.parse_args()
    if args.allocator == "keep":
        keep_freed_memory()
    torch.set_num_threads(args.threads)
    config = replace(Config(), hidden_dims=tuple(int(h) for h in args.hidden.split(",")),
                     num_samples=args.samples, critic_matmul_dtype=args.dtype, auto_entropy=True)
    learner = CQL(43, 4, config, seed=0)
    g = torch.Generator().manual_seed(0)
    batch = {"observations": torch.randn(args.batch, 43, generator=g),
             "actions": torch.rand(args.batch, 4, generator=g) * 2 - 1,
             "rewards": (torch.rand(args.batch, generator=g) < 0.3).float(),
             "next_observations": torch.randn(args.batch, 43, generator=g),
             "terminated": torch.zeros(args.batch)}
    clock: dict[str, float] = defaultdict(float)
    for _ in range(10):  # warm-up
        phases_of_one_update(learner, batch, defaultdict(float))
    t0 = time.perf_counter()
    for _ in range(args.updates):
        phases_of_one_update(learner, batch, clock)
    total = time.perf_counter() - t0
    with torch.profiler.profile(activities=[torch.profiler.ProfilerActivity.CPU]) as prof:
        for _ in range(args.updates):
            phases_of_one_update(learner, batch, defaultdict(float))
    ops = sorted(((e.key, e.self_cpu_time_total / 1e3, e.count) for e in prof.key_averages()),
                 key=lambda x: -x[1])
    op_total = sum(ms for _, ms, _ in ops)
    matmul_ms = sum(ms for k, ms, _ in ops if k in MATMUL_OPS)
    report = {
        "cpu": hardware().get("cpu"), "machine": platform.machine(), "torch": torch.__version__,
        "threads": args.threads, "hidden": args.hidden, "samples": args.samples,
        "dtype": args.dtype, "batch": args.batch, "updates": args.updates,
        "allocator": args.allocator,
        "updates_per_s": args.updates / total,
        "phases_ms_per_update": {k: 1e3 * v / args.updates for k, v in clock.items()},
        "matmul_share_of_op_time": matmul_ms / op_total if op_total else None,
        "ops_ms_per_update": [{"op": k, "ms": ms / args.updates, "calls": n // args.updates}
                              for k, ms, n in ops[:25]],
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1))
    print(f"{report['cpu']}, {args.threads} thread(s), {args.dtype}, hidden {args.hidden}, "
          f"{args.samples} samples, allocator {args.allocator}: "
          f"{report['updates_per_s']:.1f} updates/s")
    for k, v in report["phases_ms_per_update"].items():
        print(f"  {k:40s} {v:7.2f} ms")
    print(f"  matmul share of op time: {report['matmul_share_of_op_time']:.0%}")
    for row in report["ops_ms_per_update"][:15]:
        print(f"  {row['op']:40s} {row['ms']:7.2f} ms  x{row['calls']}")


if __name__ == "__main__":
    main()
