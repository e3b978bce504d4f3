"""THE one place that rolls out policies for scores.

Every score in the suite comes from `evaluate`: seeded with the protocol's fixed evaluation reset
seeds, success = ``info["success"]`` at ANY step of the episode (`benchmark.protocol.ANY_STEP`),
the policy sees only the observation and the task name - never ``info`` (which carries the oracle
``successes`` of every task).

Actions are checked before they reach the simulator (`checked_action`): an action that is not a
finite array of the action space's shape ends its episode at once as a failure (a policy that
outputs garbage scores 0, and says so on stderr); a finite action outside the action box is clipped
to it, as Meta-World's own envs do. An episode in which the simulation goes unstable (MuJoCo's
bad position/velocity/acceleration warnings, after which MuJoCo would silently reset the scene;
`make_env` puts every env behind `benchmark.envs.sim.StabilityGuard`) ends there as a failure,
whatever it reached before: a blown-up scene never scores. An exception raised by the policy is
not caught: it fails the run with its traceback, since it is a bug, not a score.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from benchmark import envs
from benchmark.envs import sim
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


#: Called after the reset and after every step of an evaluation episode, with (task, reset seed,
#: step index, env): how `benchmark.filmstrip` films episodes without a second rollout loop.
Observer = Callable[[str, int, int, gym.Env], None]


def make_env(protocol: Protocol, task: str | None = None,
             render_mode: str | None = None) -> gym.Env:
    """The protocol's evaluation env (one per run: MuJoCo model compilation is slow).

    Args:
        protocol: The protocol.
        task: The task it starts on (default the protocol's first).
        render_mode: ``"rgb_array"`` to film it (`benchmark.filmstrip`); observations are the
            protocol's either way.
    """
    envs.get(protocol.domain)  # the domain is registered, and with it its gymnasium id
    kwargs = {} if render_mode is None else {"render_mode": render_mode}
    env = gym.make(protocol.env_id, task=task or protocol.tasks[0], images=protocol.images,
                   **kwargs)
    return sim.guard(env)


def evaluate(
    policy: Policy,
    env: gym.Env,
    task: str,
    reset_seeds: Sequence[int],
    success_metric: str = ANY_STEP,
    observe: Observer | None = None,
) -> list[EpisodeOutcome]:
    """Roll out `policy` on `task` once per reset seed.

    Args:
        policy: ``policy(observation, task) -> action``.
        env: An env of the suite; switched to `task` at every reset.
        task: Task name.
        reset_seeds: One episode per seed, in order (the protocol's `eval_seeds`).
        success_metric: Only `ANY_STEP` is defined.
        observe: Called after the reset (step 0) and after every step (step t); it must not
            touch the env's state (it may render it).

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
            if observe is not None:
                observe(task, int(seed), 0, env)
            for t in range(1, MAX_EPISODE_STEPS + 1):
                action = checked_action(policy(obs, task), env.action_space)
                if action is None:
                    warnings.warn(f"task {task}, reset seed {seed}, step {t - 1}: the policy's "
                                  "action is not a finite array of the action space's shape; the "
                                  "episode ends as a failure", InvalidActionWarning, stacklevel=2)
                    first, t = None, t - 1
                    break
                obs, _, terminated, truncated, info = env.step(action)
                if observe is not None:
                    observe(task, int(seed), t, env)
                if info.get("unstable"):
                    warnings.warn(f"task {task}, reset seed {seed}, step {t - 1}: the simulation "
                                  "went unstable; the episode ends as a failure",
                                  UnstableSimulationWarning, stacklevel=2)
                    first = None
                    break
                if first is None and bool(info["success"]):
                    first = t - 1
                if terminated or truncated:
                    break
            outcomes.append(EpisodeOutcome(int(seed), first is not None, t, first))
    return outcomes


class UnstableSimulationWarning(UserWarning):
    """An episode ended as a failure because the simulator went unstable (`benchmark.envs.sim`)."""


class InvalidActionWarning(UserWarning):
    """A policy produced an action that cannot be executed; its episode ended as a failure."""


def checked_action(action: Any, space: gym.spaces.Box) -> np.ndarray | None:
    """`action` as float32 clipped to the box `space`; None unless a finite array of its shape.

    None, NaN, inf, a wrong shape or a non-numeric value give None: the episode cannot go on.
    """
    try:
        a = np.asarray(action, dtype=np.float32)
    except (TypeError, ValueError):
        return None
    if a.shape != space.shape or not np.isfinite(a).all():
        return None
    return np.clip(a, space.low, space.high).astype(np.float32)


def evaluate_protocol(
    policy: Policy, env: gym.Env, protocol: Protocol, tasks: Sequence[str]
) -> dict[str, list[EpisodeOutcome]]:
    """Evaluate on each of `tasks` with the protocol's seeds; returns task -> outcomes."""
    return {
        task: evaluate(policy, env, task, protocol.eval_seeds, protocol.success_metric)
        for task in tasks
    }
