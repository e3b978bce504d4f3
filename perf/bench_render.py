"""Agent steps per second of the multimodal env, with and without 64x64 images, per GL backend.

Each backend (``MUJOCO_GL``: ``egl``, ``osmesa``) is measured in its own child process, since
MuJoCo picks its GL context once per process; backends whose libraries are missing are reported
as such. Two rates per setting: per wall-clock second and per CPU second of the child (all its
threads, Mesa's llvmpipe included). On a shared machine the CPU-second rate is the per-core
figure; pin to one core (``taskset -c 0``) so that both agree on an idle machine. The ratio of
the backends is measured side by side in one run, alternating, so load hits both alike.

Usage: taskset -c 0 python perf/bench_render.py [--steps N] [--backends egl,osmesa]
                                                 [--rounds 2] [--out runs/perf/render.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from anywhere without install


def agent_steps_per_second(images: bool, steps: int) -> tuple[float, float]:
    """(wall, CPU-second) agent steps/s of `steps` random steps, resets included."""
    from benchmark.envs.multimodal import AGENT_STEPS
    from benchmark.envs.multimodal.env import MultimodalEnv

    env = MultimodalEnv(images=images)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    env.step(env.action_space.sample())  # warm-up (renderer creation)
    done, t0, c0 = 0, time.perf_counter(), time.process_time()
    while done < steps:
        env.reset(seed=done)
        for _ in range(AGENT_STEPS):
            env.step(rng.uniform(-1, 1, 4))
        done += AGENT_STEPS
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    env.close()
    return done / wall, done / cpu


def child(steps: int) -> None:
    """Measure under this process's MUJOCO_GL; print one JSON line."""
    rates = {}
    for images in (False, True):
        wall, cpu = agent_steps_per_second(images, steps)
        rates["images" if images else "state"] = {"wall": wall, "cpu": cpu}
    print(json.dumps(rates))


def measure(backend: str, steps: int) -> dict | str:
    """One child's rates under `backend`, or the reason it could not run."""
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    proc = subprocess.run([sys.executable, __file__, "--child", "--steps", str(steps)],
                          env=env, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        return (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--backends", default="egl,osmesa")
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds per backend")
    parser.add_argument("--out", type=Path, default=Path("runs/perf/render.json"))
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.steps)
        return
    from benchmark.provenance import code_version, hardware

    backends = args.backends.split(",")
    rounds: dict[str, list[dict]] = {b: [] for b in backends}
    failed: dict[str, str] = {}
    load_start = os.getloadavg()
    for _ in range(args.rounds):
        for b in backends:
            if b in failed:
                continue
            got = measure(b, args.steps)
            if isinstance(got, str):
                failed[b] = got
            else:
                rounds[b].append(got)
    results = {}
    for b, rs in rounds.items():
        if rs:
            results[b] = {k: {rate: statistics.median(r[k][rate] for r in rs)
                              for rate in ("wall", "cpu")} for k in ("state", "images")}
    hw = hardware()
    print(f"{hw.get('cpu')}, {args.steps} agent steps per setting, resets included, "
          f"load {load_start[0]:.1f} -> {os.getloadavg()[0]:.1f}")
    for b, res in results.items():
        for k, r in res.items():
            print(f"  MUJOCO_GL={b:7s} {k:6s} {r['wall']:8.1f} agent steps/s (wall) "
                  f"{r['cpu']:8.1f} per CPU second")
    for b, why in failed.items():
        print(f"  MUJOCO_GL={b:7s} did not run: {why}")
    if len(results) >= 2:
        first, *others = results
        for o in others:
            ratio = results[first]["images"]["cpu"] / results[o]["images"]["cpu"]
            print(f"  images, per CPU second: {first} {ratio:.2f}x {o}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps({"bench": "render", "machine": hw, "code_version": code_version(),
                               "steps": args.steps, "load_avg": [load_start, os.getloadavg()],
                               "results": results, "rounds": rounds, "failed": failed},
                              indent=2) + "\n")
    tmp.replace(args.out)


if __name__ == "__main__":
    main()
