"""Where a domain's observation says which task is being performed, and how to change it.

Multi-task methods that share data relabel a transition collected for task j as one of task i
(data-sharing paper, Sec. 3: D_{j->i}). For a task-conditioned agent that means replacing the task
indicator in the observation AND the next observation. The layout of that indicator belongs to the
environment, so baselines call `condition_on_task` instead of slicing observations themselves.

Each domain declares its indicator in its `benchmark.envs.Domain` record (``task_indicator``, a
one-hot block ``obs[..., offset : offset + num_tasks]``, or None when its observations carry no
task id, as in ``multimodal``); this module reads it from there.
"""

from __future__ import annotations

import numpy as np

from benchmark import envs, protocol
from benchmark.envs import TaskIndicator

__all__ = [
    "TaskIndicator", "condition_on_task", "domain_of", "has_task_indicator", "task_indicator",
    "task_of",
]


def domain_of(suite: str) -> str:
    """The environment domain of a suite (``AgentSpec.suite`` -> a registered domain's name).

    Raises:
        KeyError: No registered domain has the suite.
    """
    known = protocol.suites()
    if suite not in known:
        raise KeyError(f"unknown suite {suite!r}; suites {sorted(known)}")
    return known[suite].domain


def has_task_indicator(domain: str) -> bool:
    """Whether `domain`'s observations carry a task indicator (False: one agent per task)."""
    return envs.get(domain).task_indicator is not None


def task_indicator(domain: str) -> TaskIndicator:
    """The task indicator of `domain`.

    Raises:
        KeyError: The domain's observations carry no task indicator.
    """
    indicator = envs.get(domain).task_indicator
    if indicator is None:
        with_one = [d.name for d in envs.domains() if d.task_indicator is not None]
        raise KeyError(f"domain {domain!r} has no task indicator in its observations; "
                       f"domains with one: {with_one}")
    return indicator


def condition_on_task(domain: str, obs: np.ndarray, task_id: int | np.ndarray) -> np.ndarray:
    """A copy of `obs` whose task indicator says `task_id`.

    Args:
        domain: A registered domain with a task indicator.
        obs: Observations (..., d).
        task_id: One task index, or one per observation (broadcastable to ``obs.shape[:-1]``).

    Returns:
        Same shape and dtype as `obs`; only the indicator block differs.

    Raises:
        KeyError: The domain has no task indicator.
        ValueError: A task index is out of range, or `obs` is too short for the indicator.
    """
    ind = task_indicator(domain)
    obs = np.asarray(obs)
    if obs.shape[-1] < ind.offset + ind.num_tasks:
        raise ValueError(f"{domain} observations have at least {ind.offset + ind.num_tasks} dims, "
                         f"got {obs.shape[-1]}")
    ids = np.broadcast_to(np.asarray(task_id, dtype=np.int64), obs.shape[:-1])
    if ids.size and (ids.min() < 0 or ids.max() >= ind.num_tasks):
        raise ValueError(f"task ids must be in [0, {ind.num_tasks}), got {np.unique(ids)}")
    out = obs.copy()
    out[..., ind.slice] = np.eye(ind.num_tasks, dtype=obs.dtype)[ids]
    return out


def task_of(domain: str, obs: np.ndarray) -> np.ndarray:
    """The task index each observation's indicator says (argmax of the one-hot block)."""
    return np.asarray(obs)[..., task_indicator(domain).slice].argmax(-1)
