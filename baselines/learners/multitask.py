"""The multi-task CQL agent the data-sharing baselines compose (data-sharing paper, Alg. 1).

Per update: sample -> relabel -> reward -> weight -> CQL step.

One task-conditioned CQL learner (obs carries the task's one-hot) is trained for all K tasks at
once. Each batch is task-balanced: K equal blocks of ``batch_size // K`` rows, block i being the
rows trained for task i; a block holds ``(1 - shared_fraction)`` rows of D_i (own) first, then rows
drawn uniformly from every other task's data D_{j != i} (shared), whose observation and next
observation are relabeled to task i with `benchmark.tasks.condition_on_task` (and lose their
termination, which belongs to task j: an AntMaze row that reached task j's goal ends task j's
episode, not task i's, so as task i's row it bootstraps - unless its reward for task i is 1,
which in data whose episodes end at success ends task i's episode too, `MultiTaskCQL.sample`).
Equal blocks keep the 2K-transition demo tasks from drowning in the 152K-transition ones; equal
own/shared halves follow CDS's practice of sampling D_i and D_{j->i} in equal amounts (our
reading; the text gives no ratio). The reward source gives each row its reward for its target
task, the sharing rule its weight, and `baselines.learners.cql.CQL` takes the step with those
weights on critic and actor.

A single-task run (``spec.task`` set: K = 1, the run's task) is the same agent with one block; in
a domain whose observations carry no task indicator (multimodal) nothing is relabeled and
`benchmark.tasks` is never asked to (shared rows, if any, are other tasks' rows as they are).

With ``shared_fraction`` None (the `baselines.components.sharing.Pooled` rule of the example-based
methods) a block is not split by task: its rows are uniform over the whole dataset, the data's
task of origin unused (it only marks ``own`` rows for diagnostics).

Sampling is vectorised (no per-task Python loop): rows are addressed through the permutation that
groups the data by task, so own and shared indices for all tasks come from one uniform draw each;
the rows' fields come from the library's `benchmark.agent.gather_transitions` (on an image run,
`AgentSpec.images`, the observations are ``{image, state}`` dicts of the rows' frames and states,
uint8 frames as stored).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from baselines.components.encoders import Encoder, as_tensors
from baselines.components.networks import ActionScaler
from baselines.components.rewards import ClassifierConfig, Relabel, RewardSource
from baselines.components.sharing import SharingRule
from baselines.learners.cql import CQL
from baselines.learners.cql import Config as CQLConfig
from benchmark import envs
from benchmark.agent import AgentSpec, Observations, gather_transitions, success_observations
from benchmark.tasks import (
    condition_on_task,
    domain_of,
    has_task_indicator,
    task_indicator,
)


def agent_tasks(spec: AgentSpec) -> tuple[str, ...]:
    """The tasks the agent trains for: every task of a multi-task run, or the run's one task."""
    return tuple(spec.tasks) if spec.task is None else (spec.task,)


def example_observations(spec: AgentSpec) -> dict[int, Observations]:
    """Each agent task's success examples (`AgentSpec.success_examples`), conditioned on it.

    Dataset task id -> (n_i, ...) float32 observations (on an image run ``{image, state}``
    batches, `benchmark.agent.success_observations`), for every task of `agent_tasks` in its
    order; with a task indicator each set is set to its task (a no-op for examples that already
    carry it).

    Raises:
        ValueError: The spec holds no success examples (the method must ask for them), or a
            task has none.
    """
    if spec.success_examples is None:
        raise ValueError("this method reads success examples: declare success_examples=True")
    tasks = agent_tasks(spec)
    relabel = task_relabeler(spec.suite, len(tasks))
    out = {}
    for task in tasks:
        t = spec.data.tasks.index(task)
        examples = spec.success_examples[task]
        if not len(examples):
            raise ValueError(f"no success examples for task {task!r}")
        obs = success_observations(examples, images=spec.images)
        out[t] = obs if relabel is None else relabel(obs, t)
    return out


def as_observation(observation: Any) -> Any:
    """An observation given to ``act`` as the learner takes it: float32 state, dicts as they are."""
    if isinstance(observation, Mapping):
        return observation
    return np.asarray(observation, np.float32)


def task_relabeler(suite: str, num_tasks: int) -> Relabel | None:
    """`condition_on_task` for the suite's domain, or None when observations carry no indicator.

    Raises:
        ValueError: Several tasks but no task indicator (one agent could not tell them apart).
    """
    domain = domain_of(suite)
    if not has_task_indicator(domain):
        if num_tasks > 1:
            raise ValueError(f"{suite}: a multi-task agent needs a task indicator in the "
                             f"observation, and {domain} observations carry none")
        return None
    return functools.partial(condition_on_task, domain)


def fit_encoder(learner: Any, spec: AgentSpec) -> None:
    """Fit the learner's encoder to the training data when it is fitted to data (``standardize``).

    The statistics are the dataset's observations as stored (each row with its own task's
    indicator, which the fit leaves alone); other encoders have no ``fit`` and are untouched.
    """
    fit = getattr(learner.encoder, "fit", None)
    if fit is None:
        return
    domain = domain_of(spec.suite)
    fit(spec.data.observations,
        keep=task_indicator(domain).slice if has_task_indicator(domain) else None)


class TaskBalancedSampler:
    """Task-blocked batches of own and shared rows, relabeled to their target task.

    Args:
        data: `Transitions` (``task_ids`` index ``data.tasks``).
        targets: The dataset task ids trained for, one block each (all tasks of a multi-task
            run, the run's task for a single-task one).
        batch_size: Rows per batch; each target gets ``batch_size // len(targets)``.
        shared_fraction: Share of each block drawn from the rows of other tasks; None: no split,
            every row uniform over the whole dataset (``own`` then only says which rows were
            collected for the block's task).
        relabel: Sets the task indicator of the block's observations to its target; None when
            observations carry no indicator (nothing is relabeled).
        images: The run observes images: observations are ``{image, state}`` batches
            (`benchmark.agent.gather_transitions`).
    """

    def __init__(self, data: Any, targets: Sequence[int], batch_size: int,
                 shared_fraction: float | None, relabel: Relabel | None, images: bool = False):
        if images and relabel is not None:
            raise ValueError("a task indicator lives in state vectors; image observations "
                             "cannot be relabeled")
        self.data, self.relabel, self.images = data, relabel, images
        targets = np.asarray(targets, np.int64)
        self.k = num_tasks = len(targets)
        if num_tasks < 1:
            raise ValueError("no target tasks")
        self.per_task = batch_size // num_tasks
        if self.per_task < 1:
            raise ValueError(f"batch_size {batch_size} < number of tasks {num_tasks}")
        self.pooled = shared_fraction is None
        self.n_shared = 0 if self.pooled else int(round(self.per_task * shared_fraction))
        self.n_own = self.per_task - self.n_shared
        if self.n_own < 1:
            raise ValueError("every task block needs at least one own row")
        task_ids = np.asarray(data.task_ids)
        self.order = np.argsort(task_ids, kind="stable")
        sizes = np.bincount(task_ids, minlength=len(data.tasks))
        starts = np.r_[0, np.cumsum(sizes)[:-1]]
        self.sizes, self.starts = sizes[targets], starts[targets]
        if not self.pooled and (self.sizes == 0).any():
            raise ValueError(f"tasks without data: {targets[self.sizes == 0].tolist()}")
        if self.n_shared and (len(task_ids) - self.sizes == 0).any():
            raise ValueError("sharing needs data of at least two tasks")
        blocks = np.c_[np.zeros((num_tasks, self.n_own), bool),
                       np.ones((num_tasks, self.n_shared), bool)]
        self.target = np.repeat(targets, self.per_task)
        self.shared_slots = blocks.reshape(-1)

    def rows(self, rng: np.random.Generator) -> np.ndarray:
        """(B,) data indices: per task block, own rows then shared rows (or pooled rows)."""
        if self.pooled:  # one pool: uniform over all N rows, whatever task collected them
            return np.floor(rng.random((self.k, self.per_task)) * len(self.order)).astype(
                np.int64).reshape(-1)
        size, start = self.sizes[:, None], self.starts[:, None]
        own = start + np.floor(rng.random((self.k, self.n_own)) * size).astype(np.int64)
        # Uniform over the N - |D_i| rows of other tasks: skip task i's contiguous range.
        m = np.floor(rng.random((self.k, self.n_shared)) * (len(self.order) - size)).astype(
            np.int64)
        shared = m + (m >= start) * size
        return self.order[np.concatenate([own, shared], axis=1).reshape(-1)]

    def sample(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """A relabeled batch.

        Keys: ``rows, target, own, observations, next_observations, actions, terminated``
        (float32; a shared row's is 0: its source task's termination is not its target's) and
        ``task_ids`` (of origin). The view's labels are left out: the training reward is the
        reward source's.
        """
        rows = self.rows(rng)
        batch = gather_transitions(self.data, rows, images=self.images)
        batch.pop("rewards", None)
        batch.pop("reward_mask", None)
        if self.relabel is not None:
            batch["observations"] = self.relabel(batch["observations"], self.target)
            batch["next_observations"] = self.relabel(batch["next_observations"], self.target)
        own = batch["task_ids"] == self.target
        # A termination belongs to the task the row was collected for (AntMaze: its goal reached);
        # relabeled to another task the same step ends nothing, so shared rows bootstrap.
        batch["terminated"] = (batch["terminated"] & own).astype(np.float32)
        return {"rows": rows, "target": self.target, "own": own, **batch}


def success_terminates(data: Any) -> bool:
    """Whether the data's episodes end at success (AntMaze; not door/drawer's 200-step ones).

    True when some row is terminated and every terminated row has its own task's reward 1.
    """
    ended = np.asarray(data.terminated, bool)
    if not ended.any() or getattr(data, "rewards", None) is None:
        return False
    rewards = np.asarray(data.rewards)
    own = (rewards[np.arange(len(rewards)), np.asarray(data.task_ids)] if rewards.ndim == 2
           else rewards)
    return bool(np.all(own[ended] >= 1.0))


class MultiTaskCQL:
    """One task-conditioned CQL agent for every task of a multi-task suite (or one task).

    Args:
        spec: The runner's spec (multi-task: ``spec.task`` is None; single-task: K = 1).
        reward_source: Gives each row its reward for its target task.
        sharing: Gives the shared fraction and per-row weights.
        cql_config: CQL hyperparameters.
        batch_size: Rows per update, split evenly over tasks.
        encoder: The method's own encoder (ACL's pretrained embedding) instead of
            ``cql_config.encoder``; None: the registry's.
    """

    def __init__(self, spec: AgentSpec, reward_source: RewardSource, sharing: SharingRule,
                 cql_config: CQLConfig, batch_size: int, encoder: Encoder | None = None):
        # The learner first: a config its encoder cannot serve fails before any data work.
        self.learner = CQL(spec.observation_space, spec.action_space.shape[0], cql_config,
                           seed=spec.seed, device=spec.device, encoder=encoder)
        fit_encoder(self.learner, spec)
        data = spec.data
        self.tasks = agent_tasks(spec)
        self.data_tasks = tuple(data.tasks)
        self.relabel = task_relabeler(spec.suite, len(self.tasks))
        self.reward_source, self.sharing = reward_source, sharing
        self.actions = ActionScaler(spec.action_space)  # the learner's actions live in [-1, 1]
        self.sampler = TaskBalancedSampler(data, [self.data_tasks.index(t) for t in self.tasks],
                                           batch_size, sharing.shared_fraction, self.relabel,
                                           images=spec.images)
        reward_source.setup(data, self.relabel, spec.seed)
        self.success_terminates = success_terminates(data)
        domain = envs.get(domain_of(spec.suite))
        self.failed = domain.failed if domain.failure is not None else None

    def sample(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """A task-balanced, relabeled batch with ``rewards`` from the reward source.

        Where the data's episodes end at success (AntMaze: the paper terminates "upon seeing a
        reward of 1"), a shared row whose reward for its target task is 1 ends that task's
        episode too: it is terminated (the oracle rewards of Sharing All and CDS); a shared row
        relabeled 0 (UDS) or with a classifier's reward below 1 bootstraps.

        Where the domain has failure states (`benchmark.envs.Domain.failure`: AntMaze's ant on
        its back), ``absorbing`` is 1 on the rows whose next state is one (for every task: no
        task can be completed from there); the learner values them as entering an absorbing
        state of reward 0 (`baselines.learners.cql.CQL.update`).
        """
        batch = self.sampler.sample(rng)
        batch["actions"] = self.actions.to_unit(batch["actions"])
        batch["rewards"] = self.reward_source.rewards(batch).astype(np.float32)
        if self.success_terminates:
            batch["terminated"] = np.where(batch["own"], batch["terminated"],
                                           batch["rewards"] >= 1.0).astype(np.float32)
        if self.failed is not None:
            batch["absorbing"] = self.failed(batch["next_observations"]).astype(np.float32)
        return batch

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        """Sharing weights from the current critics, then one weighted CQL step.

        Besides the learner's scalars: ``reward/own_mean`` and ``reward/shared_mean`` (the
        training reward of own and shared rows) and, when the batch shares rows,
        ``sharing/q_shared_minus_own``: mean min_e Q(s, a, target) of the shared rows minus that
        of the own rows, before the step (CDS's Delta with the mean for the percentile). Shared
        rows are other tasks' behaviour seen as the target task, so it is negative once the
        critic tells tasks apart; a shared row that kept its source task's indicator would be
        valued as its own task's data and pull it toward 0 (the regression check watches it).
        Costs one forward of the critics at the batch's data actions (CDS/CUDS compute it for
        their weights anyway).
        """
        dev = self.learner.device  # the sharing weights are computed where the critics are
        t = {k: as_tensors(batch[k], device=dev) for k in
             ("observations", "actions", "rewards", "next_observations", "terminated",
              "absorbing") if k in batch}
        own = torch.from_numpy(batch["own"]).to(dev)
        computed: list[torch.Tensor] = []

        def q_values() -> torch.Tensor:  # pre-step min_e Q of the rows, computed at most once
            if not computed:
                computed.append(self.learner.q_values(t["observations"], t["actions"]))
            return computed[0]

        weights = self.sharing.weights(q_values, own, len(self.tasks))
        shared = ~own
        q_gap = (float(q_values()[shared].mean() - q_values()[own].mean())
                 if shared.any() and own.any() else None)
        info = self.learner.update(t, weights=weights)
        r = t["rewards"]
        info["reward/own_mean"] = float(r[own].mean()) if own.any() else 0.0
        info["reward/shared_mean"] = float(r[shared].mean()) if shared.any() else 0.0
        if q_gap is not None:
            info["sharing/q_shared_minus_own"] = q_gap
        info.update(getattr(self.sharing, "last", {}))
        return info

    def act(self, observation: Any, task: str) -> np.ndarray:
        """The deterministic action for `task` (indicator set to `task` where there is one)."""
        obs = as_observation(observation)
        if self.relabel is not None:
            obs = self.relabel(obs, self.data_tasks.index(task))
        return self.actions.to_env(self.learner.act(obs))

    def state_dict(self) -> dict[str, Any]:
        """Learner, reward source and sharing rule state."""
        return {"learner": self.learner.state_dict(),
                "reward_source": self.reward_source.state_dict(),
                "sharing": self.sharing.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore `state_dict`."""
        self.learner.load_state_dict(state["learner"])
        self.reward_source.load_state_dict(state["reward_source"])
        self.sharing.load_state_dict(state["sharing"])


# ----------------------------------------------------------------------------- the agents' configs


@dataclass(frozen=True)
class AgentConfig:
    """What every `MultiTaskCQL` method sets: the batch and the CQL learner."""

    batch_size: int = 256
    """Transitions per update, split evenly over tasks (App. B.2 of the example-based paper)."""
    cql: CQLConfig = CQLConfig()
    """CQL settings (App. B.2: lr 3e-4, gamma 0.99, alpha 0.1, ...; baselines/learners/cql.py)."""


@dataclass(frozen=True)
class SharingConfig(AgentConfig):
    """A method that shares other tasks' rows: how many of each task's block are shared."""

    shared_fraction: float = 0.5
    """Share of each task's rows shared from other tasks (our decision: CDS samples equally)."""


@dataclass(frozen=True)
class ConservativeSharingConfig(SharingConfig):
    """CDS's weight sigma(Delta / tau) (`baselines.components.sharing.ConservativeWeight`)."""

    percentile: float = 50.0
    """k of P_k% in Eq. 2 (not given by the papers; our decision: the median)."""
    tau_momentum: float = 0.99
    """Momentum of the running average of |Delta| that sets tau (Sec. 4.3 "running average";
    the rate is our decision)."""


@dataclass(frozen=True)
class ClassifierSharingConfig(SharingConfig):
    """A method whose rewards come from a learned classifier (Reward Predictor, VICE)."""

    classifier: ClassifierConfig = ClassifierConfig()
    """The classifier: 1000 steps, lr 3e-4, batch 256 (ORIL, example-based paper App. B); 2x256
    MLP."""
