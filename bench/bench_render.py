"""Agent steps per second of the multimodal env, with and without 64x64 images (one core).

Prints two rates: per wall-clock second and per CPU second of this process (all its threads,
Mesa's llvmpipe included). On a shared machine the CPU-time rate is the per-core figure; pin the
process to one core (``taskset -c 0``) so that both agree on an idle machine.

Usage: MUJOCO_GL=egl taskset -c 0 python bench/bench_render.py [--steps N]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from benchmark.envs.multimodal import AGENT_STEPS  # noqa: E402
from benchmark.envs.multimodal.env import MultimodalEnv  # noqa: E402


def agent_steps_per_second(images: bool, steps: int) -> tuple[float, float]:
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=1000)
    args = parser.parse_args()
    print(f"MUJOCO_GL={os.environ['MUJOCO_GL']}, {args.steps} agent steps, resets included")
    for images in (False, True):
        wall, cpu = agent_steps_per_second(images, args.steps)
        print(f"images={images!s:5}  {wall:8.1f} agent steps/s (wall)  {cpu:8.1f} per CPU second")


if __name__ == "__main__":
    main()
