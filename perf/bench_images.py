"""Image updates/s: CEBORL's and the CQL learner's update on 64x64 frames through ``conv``.

    python perf/bench_images.py [--seconds 10] [--repeats 2] [--threads 1] [--device cpu]
                                 [--out runs/perf/images.json]

Setting: the multimodal ``paper`` profile's configs (baselines/configs/multimodal-paper.toml:
``encoder = "conv"``, DrQ's encoder; otherwise App. B.2: 3x256 networks, 2 critics, 16 sampled
actions per source) at batch 256 (and 256 success examples for CEBORL), action 4, on synthetic
uint8 frames (the convolutions cost the same on any pixels). Timed per update, with the random
shift of every training batch:

- ``ceborl-images``: `baselines.ceborl.CEBORL` (the example-based RCE learner + Eq. 10 (a)):
  encodes s, the success examples (with gradient) and s' (without).
- ``cql-images``: `baselines.learners.cql.CQL` (ORIL's and d-CQL's learner): s and s'.
- ``encoder-fwd-bwd``: the conv encoder alone, forward and backward of 256 frames (what one
  batch of frames with gradient costs).
- ``ceborl-state``: the same CEBORL config with ``identity`` on the 39-d state, the reference in
  the same process, so numbers from a loaded machine can still be compared.

Variants are warmed up, then timed round-robin (load from other processes hits all alike).
Records the CPU model (`benchmark.provenance.hardware`), torch threads and the load average.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from anywhere without install

from baselines.ceborl import CEBORL  # noqa: E402
from baselines.components.encoders import make_encoder  # noqa: E402
from baselines.learners.cql import CQL  # noqa: E402
from benchmark.agent import IMAGE_KEY, STATE_KEY, load_method, run_config  # noqa: E402
from benchmark.provenance import code_version, hardware, package_versions  # noqa: E402

SIZE, STATE, ACT = 64, 39, 4
IMAGES = gym.spaces.Dict({IMAGE_KEY: gym.spaces.Box(0, 255, (SIZE, SIZE, 3), np.uint8),
                          STATE_KEY: gym.spaces.Box(-np.inf, np.inf, (STATE,), np.float32)})


def observations(b: int, images: bool, rng: np.random.Generator, device: str):
    state = torch.from_numpy(rng.normal(size=(b, STATE)).astype(np.float32)).to(device)
    if not images:
        return state
    frames = rng.integers(0, 256, (b, SIZE, SIZE, 3), dtype=np.uint8)
    return {IMAGE_KEY: torch.from_numpy(frames).to(device), STATE_KEY: state}


def build(name: str, batch: int, device: str) -> Callable[[], object]:
    """One update of the variant, as a closure over its learner and a fixed batch."""
    rng = np.random.default_rng(0)
    actions = torch.from_numpy(rng.uniform(-1, 1, (batch, ACT)).astype(np.float32)).to(device)
    if name.startswith("ceborl"):
        ceborl = run_config(load_method("ceborl"), "multimodal", "paper")
        images = name == "ceborl-images"
        rce = ceborl.rce if images else dataclasses.replace(
            ceborl.rce, cql=dataclasses.replace(ceborl.rce.cql, encoder="identity"))
        learner = CEBORL(IMAGES if images else STATE, ACT, rce, 0, beta=ceborl.beta,
                         mu=ceborl.mu, device=device)
        b = {k: observations(batch, images, rng, device) for k in
             ("observations", "next_observations", "future_observations",
              "success_observations")}
        b["actions"] = actions
        return lambda: learner.update(b)
    if name == "cql-images":
        learner = CQL(IMAGES, ACT, run_config(load_method("d-cql"), "multimodal", "paper").cql,
                      device=device)
        b = {"observations": observations(batch, True, rng, device), "actions": actions,
             "next_observations": observations(batch, True, rng, device),
             "rewards": torch.zeros(batch, device=device),
             "terminated": torch.zeros(batch, device=device)}
        return lambda: learner.update(b)
    if name == "encoder-fwd-bwd":
        g = torch.Generator().manual_seed(0)
        encoder = make_encoder("conv", IMAGES, g).to(device)
        obs = observations(batch, True, rng, device)

        def step() -> None:
            encoder.zero_grad(set_to_none=True)
            encoder(obs, g).sum().backward()

        return step
    raise ValueError(f"unknown variant {name!r}")


def sync(device: str) -> None:
    if device.startswith("cuda"):
        torch.cuda.synchronize()


def timed(update: Callable[[], object], seconds: float, device: str) -> float:
    """Updates/s over at least `seconds` (and at least 2 updates)."""
    n, t = 0, time.perf_counter()
    while n < 2 or time.perf_counter() - t < seconds:
        update()
        n += 1
    sync(device)
    return n / (time.perf_counter() - t)


def round_robin(updates: dict[str, Callable[[], object]], seconds: float, repeats: int,
                device: str) -> dict[str, list[float]]:
    """Rates of every variant per round, timed in turn (load from elsewhere hits all alike)."""
    rates: dict[str, list[float]] = {k: [] for k in updates}
    for r in range(repeats):
        for name, update in updates.items():
            rates[name].append(timed(update, seconds, device))
        print(f"round {r + 1}: " + ", ".join(f"{k} {v[-1]:.2f}/s" for k, v in rates.items()),
              flush=True)
    return rates


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--device", default="cpu")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default: 1)")
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--seconds", type=float, default=10.0, help="per variant and round")
    p.add_argument("--repeats", type=int, default=2, help="rounds over all variants")
    p.add_argument("--variants", default="ceborl-images,cql-images,encoder-fwd-bwd,ceborl-state")
    p.add_argument("--out", default="runs/perf/images.json")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    load_start = os.getloadavg()
    names = args.variants.split(",")
    updates, warmup = {}, {}
    for name in names:
        t = time.perf_counter()
        updates[name] = build(name, args.batch, args.device)
        for _ in range(2):
            updates[name]()
        sync(args.device)
        warmup[name] = time.perf_counter() - t
        print(f"{name}: built and warmed up in {warmup[name]:.1f} s", flush=True)
    rates = round_robin(updates, args.seconds, args.repeats, args.device)
    results = {k: {"per_s": statistics.median(v), "rounds": v, "warmup_s": warmup[k]}
               for k, v in rates.items()}
    machine = dict(hardware(), device=args.device, torch_threads=torch.get_num_threads(),
                   load_avg_start=load_start, load_avg_end=os.getloadavg())
    if args.device.startswith("cuda"):
        machine["gpu"] = torch.cuda.get_device_name()
    out = {"bench": "images", "machine": machine, "code_version": code_version(),
           "packages": package_versions(),
           "setting": {"batch": args.batch, "frames": [SIZE, SIZE, 3], "encoder": "conv",
                       "configs": "multimodal paper profile"},
           "results": results}
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(f"\nmachine: {machine['cpu']} ({machine['cores']} cores), device {args.device}, "
          f"{machine['torch_threads']} torch thread(s), load average {load_start[0]:.1f} -> "
          f"{machine['load_avg_end'][0]:.1f}")
    for name, res in results.items():
        unit = "fwd+bwd/s" if name == "encoder-fwd-bwd" else "updates/s"
        rounds = ", ".join(f"{x:.2f}" for x in res["rounds"])
        print(f"  {name:16s} {res['per_s']:8.2f} {unit}  (rounds {rounds})")
    if "ceborl-images" in results and "ceborl-state" in results:
        ratio = results["ceborl-state"]["per_s"] / results["ceborl-images"]["per_s"]
        print(f"  images cost {ratio:.1f}x the state update (CEBORL)")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
