"""THE one place that rolls out policies for scores.

Every score in the suite comes from `evaluate`: seeded with the protocol's fixed evaluation reset
seeds, success = ``info["success"]`` at ANY step of the episode (`benchmark.protocol.ANY_STEP`),
the policy sees only the observation and the task name - never ``info`` (which carries the oracle
``successes`` of every task).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from benchmark import envs
from benchmark.protocol import ANY_STEP, Protocol

#: A policy as evaluation sees it: (observation, task) -> action.
Policy = Callable[[Any, str], np.ndarray]

#: Guard against an env without a time limit; no suite episode is this long.
MAX_EPISODE_STEPS = 10_000


@dataclass(frozen=True)
class EpisodeOutcome:
    """The outcome of one evaluation episode.

    Attributes:
        reset_seed: Seed given to ``env.reset``.
        success: ``info["success"]`` was true at some step.
        length: Steps taken.
        first_success: Index of the first successful step, or None.
    """

    reset_seed: int
    success: bool
    length: int
    first_success: int | None


def make_env(protocol: Protocol, task: str | None = None) -> gym.Env:
    """The protocol's evaluation env (one per run: MuJoCo model compilation is slow)."""
    envs.get(protocol.domain)  # the domain is registered, and with it its gymnasium id
    return gym.make(protocol.env_id, task=task or protocol.tasks[0], images=protocol.images)


def evaluate(
    policy: Policy,
    env: gym.Env,
    task: str,
    reset_seeds: Sequence[int],
    success_metric: str = ANY_STEP,
) -> list[EpisodeOutcome]:
    """Roll out `policy` on `task` once per reset seed.

    Args:
        policy: ``policy(observation, task) -> action``.
        env: An env of the suite; switched to `task` at every reset.
        task: Task name.
        reset_seeds: One episode per seed, in order (the protocol's `eval_seeds`).
        success_metric: Only `ANY_STEP` is defined.

    Returns:
        One `EpisodeOutcome` per seed.
    """
    if success_metric != ANY_STEP:
        raise ValueError(f"unknown success metric {success_metric!r}")
    outcomes = []
    with torch.no_grad():
        for seed in reset_seeds:
            obs, _ = env.reset(seed=int(seed), options={"task": task})
            first, t = None, 0
            for t in range(1, MAX_EPISODE_STEPS + 1):
                action = np.asarray(policy(obs, task), dtype=np.float32)
                obs, _, terminated, truncated, info = env.step(action)
                if first is None and bool(info["success"]):
                    first = t - 1
                if terminated or truncated:
                    break
            outcomes.append(EpisodeOutcome(int(seed), first is not None, t, first))
    return outcomes


def evaluate_protocol(
    policy: Policy, env: gym.Env, protocol: Protocol, tasks: Sequence[str]
) -> dict[str, list[EpisodeOutcome]]:
    """Evaluate on each of `tasks` with the protocol's seeds; returns task -> outcomes."""
    return {
        task: evaluate(policy, env, task, protocol.eval_seeds, protocol.success_metric)
        for task in tasks
    }
