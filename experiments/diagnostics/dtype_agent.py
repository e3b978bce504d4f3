"""Updates/s of the No Sharing agent at the cpu config, critic_matmul_dtype float32 vs bfloat16.

One thread, the agent's own sample() + update() on doordrawer/multitask-v1 (as the runner calls
them), the two dtypes timed round-robin so load from other processes hits both alike. Writes one
JSON line per round and a summary to ``docs/diagnostics/data/dtype_agent.jsonl``.

    .venv/bin/python experiments/diagnostics/dtype_agent.py [--seconds 20] [--rounds 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[2]
# The code under test: this checkout, or a frozen copy of a commit (RL_CODE=/path, e.g. made
# with `git archive HEAD | tar -x -C /path`) so edits to the checkout cannot change a screen.
CODE = Path(os.environ.get("RL_CODE", ROOT))
sys.path.insert(0, str(CODE))

from benchmark import protocol as protocol_mod  # noqa: E402
from benchmark.agent import AgentSpec, load_method, run_config  # noqa: E402
from benchmark.evaluate import make_env  # noqa: E402
from benchmark.runner.loop import load_data  # noqa: E402

OUT = ROOT / "docs" / "diagnostics" / "data" / "dtype_agent.jsonl"


def cpu_info() -> dict:
    text = Path("/proc/cpuinfo").read_text()
    model = next(line.split(":", 1)[1].strip() for line in text.splitlines()
                 if line.startswith("model name"))
    flags = next(line.split(":", 1)[1].split() for line in text.splitlines()
                 if line.startswith("flags"))
    return {"cpu": model, "avx512_bf16": "avx512_bf16" in flags, "amx_bf16": "amx_bf16" in flags,
            "avx512f": "avx512f" in flags, "torch": torch.__version__}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--method", default="baselines.no_sharing:make")
    ap.add_argument("--seconds", type=float, default=20.0, help="per dtype and round")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    torch.set_num_threads(1)
    p = protocol_mod.get("doordrawer", "cpu")
    m = load_method(args.method)
    base = run_config(m, "doordrawer", "cpu")
    env = make_env(p)
    data = load_data(m, p, None)[0]
    agents = {}
    for dt in ("float32", "bfloat16"):
        cfg = dataclasses.replace(base, cql=dataclasses.replace(base.cql, critic_matmul_dtype=dt))
        agent = m(cfg, AgentSpec("doordrawer", p.tasks, None, env.observation_space,
                                 env.action_space, data, None, 0))
        rng = np.random.default_rng(0)
        for _ in range(20):  # warm-up
            agent.update(agent.sample(rng))
        agents[dt] = (agent, rng)
    info = cpu_info() | {"load_before": os.getloadavg()[0], "method": args.method}
    rates: dict[str, list[float]] = {dt: [] for dt in agents}
    OUT.parent.mkdir(parents=True, exist_ok=True)
    with OUT.open("a") as f:
        for r in range(args.rounds):
            for dt, (agent, rng) in agents.items():
                n, t0 = 0, time.perf_counter()
                while time.perf_counter() - t0 < args.seconds:
                    agent.update(agent.sample(rng))
                    n += 1
                rate = n / (time.perf_counter() - t0)
                rates[dt].append(rate)
                rec = {"round": r, "dtype": dt, "updates_per_s": rate, "load": os.getloadavg()[0]}
                f.write(json.dumps(rec) + "\n")
                print(json.dumps(rec), flush=True)
        summary = info | {"summary": {dt: statistics.median(v) for dt, v in rates.items()},
                          "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        f.write(json.dumps(summary) + "\n")
        print(json.dumps(summary), flush=True)


if __name__ == "__main__":
    main()
