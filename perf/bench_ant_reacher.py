"""Training speed of the AntMaze goal reacher: env steps/s, SAC updates/s, ours vs SB3.

    python perf/bench_ant_reacher.py [--seconds 60] [--only env,updates,ours,sb3]
        [--out runs/perf/ant_reacher.json]

(a) ``env``: `AntGoalEnv` steps/s under uniform random actions (MuJoCo + our goal logic).
(b) ``updates``: `baselines.learners.sac.SAC` updates/s at the artifact's network and batch
    (policy.toml: 2x256, batch 256) on replayed random rows, for 1 and 2 torch threads.
(c) ``ours``: the training loop of tools/train_ant_reacher.py (sample an action from the policy,
    step, store, one update on a batch of the buffer), steps/s after 1000 random steps.
(d) ``sb3``: stable-baselines3's SAC on the same env, the same network, batch, buffer and one
    gradient step per env step (``train_freq=1``, ``gradient_steps=1``), steps/s after its
    ``learning_starts=1000``; skipped when stable_baselines3 is not importable.

Each timed part runs ``--seconds`` (updates: half of it per thread count). The rates are for the
machine as it is: report its load beside them.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from baselines.learners.sac import SAC, Config  # noqa: E402
from benchmark.envs.antmaze.ant import ACT_DIM, OBS_DIM, AntGoalEnv  # noqa: E402
from benchmark.provenance import hardware  # noqa: E402

SPEC = ROOT / "datasets" / "antmaze" / "ant-goal-reacher-v1" / "policy.toml"


def settings() -> tuple[tuple[int, ...], int]:
    """Hidden sizes and batch size of the artifact's spec."""
    training = tomllib.loads(SPEC.read_text())["training"]
    return tuple(training["sac"]["hidden_dims"]), training["batch_size"]


def bench_env(seconds: float) -> dict:
    env = AntGoalEnv()
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, ACT_DIM))
        n += 1
        if terminated or truncated:
            env.reset()
    return {"env_steps_per_s": n / (time.perf_counter() - t0)}


def _random_rows(n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    return {"observations": rng.standard_normal((n, OBS_DIM), dtype=np.float32),
            "actions": rng.uniform(-1, 1, (n, ACT_DIM)).astype(np.float32),
            "rewards": rng.standard_normal(n, dtype=np.float32),
            "next_observations": rng.standard_normal((n, OBS_DIM), dtype=np.float32),
            "terminated": np.zeros(n, np.float32)}


def bench_updates(seconds: float, hidden: tuple[int, ...], batch: int) -> dict:
    out = {}
    rng = np.random.default_rng(0)
    rows = _random_rows(100_000, rng)
    for threads in (1, 2):
        torch.set_num_threads(threads)
        learner = SAC(OBS_DIM, ACT_DIM, Config(hidden_dims=hidden), seed=0)
        for _ in range(20):
            idx = rng.integers(0, 100_000, batch)
            learner.update({k: v[idx] for k, v in rows.items()})
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds / 2:
            idx = rng.integers(0, 100_000, batch)
            learner.update({k: v[idx] for k, v in rows.items()})
            n += 1
        out[f"sac_updates_per_s_{threads}_threads"] = n / (time.perf_counter() - t0)
    torch.set_num_threads(1)
    return out


def bench_ours(seconds: float, hidden: tuple[int, ...], batch: int) -> dict:
    sys.path.insert(0, str(ROOT / "tools"))
    from train_ant_reacher import ReplayBuffer

    torch.set_num_threads(1)
    env = AntGoalEnv()
    learner = SAC(OBS_DIM, ACT_DIM, Config(hidden_dims=hidden), seed=0)
    buffer, rng = ReplayBuffer(1_000_000), np.random.default_rng(0)
    obs, _ = env.reset(seed=0)

    def step(action: np.ndarray) -> None:
        nonlocal obs
        nxt, reward, terminated, truncated, _ = env.step(action)
        buffer.add(observations=obs, actions=action, rewards=reward, next_observations=nxt,
                   terminated=float(terminated))
        obs = env.reset()[0] if terminated or truncated else nxt

    for _ in range(1000):
        step(rng.uniform(-1, 1, ACT_DIM).astype(np.float32))
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        step(learner.act(obs, deterministic=False))
        learner.update(buffer.sample(rng, batch))
        n += 1
    return {"ours_train_steps_per_s": n / (time.perf_counter() - t0)}


def bench_sb3(seconds: float, hidden: tuple[int, ...], batch: int) -> dict:
    try:
        import stable_baselines3
        from stable_baselines3 import SAC as SB3SAC
        from stable_baselines3.common.callbacks import BaseCallback
    except ImportError:
        return {"sb3": "not installed"}

    class Timer(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.t0, self.n0, self.rate = None, 0, 0.0

        def _on_step(self) -> bool:
            if self.num_timesteps == 1001:
                self.t0, self.n0 = time.perf_counter(), self.num_timesteps
            if self.t0 is not None:
                elapsed = time.perf_counter() - self.t0
                self.rate = (self.num_timesteps - self.n0) / max(elapsed, 1e-9)
                return elapsed < seconds
            return True

    torch.set_num_threads(1)
    model = SB3SAC("MlpPolicy", AntGoalEnv(), policy_kwargs={"net_arch": list(hidden)},
                   batch_size=batch, buffer_size=1_000_000, learning_starts=1000, train_freq=1,
                   gradient_steps=1, device="cpu", seed=0, verbose=0)
    timer = Timer()
    model.learn(total_timesteps=10_000_000, callback=timer)
    return {"sb3_train_steps_per_s": timer.rate, "sb3_version": stable_baselines3.__version__}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--only", default="env,updates,ours,sb3")
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "perf" / "ant_reacher.json")
    args = parser.parse_args()
    hidden, batch = settings()
    parts = set(args.only.split(","))
    result: dict = {"hidden_dims": list(hidden), "batch_size": batch, "hardware": hardware(),
                    "load_average": os.getloadavg()}
    if "env" in parts:
        result |= bench_env(args.seconds / 4)
    if "updates" in parts:
        result |= bench_updates(args.seconds / 2, hidden, batch)
    if "ours" in parts:
        result |= bench_ours(args.seconds, hidden, batch)
    if "sb3" in parts:
        result |= bench_sb3(args.seconds, hidden, batch)
    result["load_average_after"] = os.getloadavg()
    print(json.dumps(result, indent=2))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    previous = json.loads(args.out.read_text()) if args.out.is_file() else {}
    args.out.write_text(json.dumps(previous | result, indent=2) + "\n")


if __name__ == "__main__":
    main()
