"""Reward sources: the reward a transition gets for the task it is (re)labeled to.

Every source sees a task-balanced batch (`baselines.learners.multitask.TaskBalancedSampler`):
``rows`` (indices into the data), ``target`` (the task each row is trained for), ``own`` (the row
was collected for ``target``) and the relabeled ``next_observations``. The data-sharing paper's
methods differ here (Sec. 3-5):

- `OwnRewards` - each task's own labels; shared rows are an error (No Sharing).
- `ZeroShared` - own labels, and reward 0 for every shared row (UDS, CUDS; Eq. 4-5).
- `TrueRewards` - the true reward of the target task for every row (oracle: Sharing All, CDS).
- `LearnedClassifier` - a task-conditioned classifier D(s', i) trained once, then its probability
  as reward: ``supervised`` on each task's own labels (Reward Predictor) or ``success`` with the
  task's reward-1 transitions as positives and the rest of the data as negatives (VICE), or
  ``examples`` with separate success examples as positives and all data as negatives (ORIL).
- `GoalDistance` - minus the mean distance between s' and a batch of the task's success examples
  (d-CQL of the example-based paper).

On an image run (`benchmark.agent.AgentSpec.images`) observations are ``{image, state}`` batches:
the classifiers read them through their config's ``encoder`` (``conv``), `GoalDistance` compares
the frames (``pixels``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces

from baselines.components.encoders import Encoder, as_tensors, make_encoder
from baselines.components.networks import MLP, mlp
from benchmark.agent import (
    IMAGE_KEY,
    Observations,
    concat_observations,
    gather_transitions,
    index_observations,
    num_observations,
    observes_images,
)

Relabel = Callable[[np.ndarray, "int | np.ndarray"], np.ndarray]
"""``relabel(obs (..., d), task_id) -> obs`` with the task indicator set to `task_id` (dataset
task ids, one or one per row); `baselines.learners.multitask.task_relabeler` makes it."""


class RewardSource(Protocol):
    """What the multi-task agent asks of a reward source."""

    view: str
    """The dataset view the source needs (``labeled`` or ``oracle``)."""

    def setup(self, data: Any, relabel: Relabel | None, seed: int) -> None:
        """Prepare once, at agent construction (e.g. train a classifier).

        Args:
            data: The agent's `Transitions`.
            relabel: Sets the task indicator of observations; None when they carry none.
            seed: The run's seed.
        """

    def rewards(self, batch: dict[str, np.ndarray]) -> np.ndarray:
        """(B,) float32 rewards of the batch rows for their ``target`` tasks."""

    def state_dict(self) -> dict[str, Any]:
        """Learned state (empty for fixed sources)."""

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore `state_dict`."""


def _own_labels(data: Any) -> np.ndarray:
    if data.rewards is None or data.rewards.ndim != 1:
        raise ValueError("this reward source needs the 'labeled' view (rewards (N,))")
    return data.rewards


class _Fixed:
    """A source without learned state."""

    view = "labeled"

    def setup(self, data: Any, relabel: Relabel | None, seed: int) -> None:
        """Keep the data's labels."""
        self.labels = _own_labels(data)

    def state_dict(self) -> dict[str, Any]:
        """Nothing to save."""
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Nothing to restore."""


class OwnRewards(_Fixed):
    """Each task's own reward labels (No Sharing); a shared row is a bug and raises."""

    def rewards(self, batch: dict[str, np.ndarray]) -> np.ndarray:
        """The own labels of the rows."""
        if not batch["own"].all():
            raise ValueError("OwnRewards got shared rows; No Sharing must not share")
        return self.labels[batch["rows"]]


class ZeroShared(_Fixed):
    """Own rows keep their label; rows shared from another task get reward 0 (UDS, Eq. 4)."""

    def rewards(self, batch: dict[str, np.ndarray]) -> np.ndarray:
        """Own label where ``own``, else exactly 0."""
        return np.where(batch["own"], self.labels[batch["rows"]], np.float32(0.0))


class TrueRewards(_Fixed):
    """ORACLE: the true reward of the target task for every row (Sharing All, CDS)."""

    view = "oracle"

    def setup(self, data: Any, relabel: Relabel | None, seed: int) -> None:
        """Keep the (N, K) oracle rewards."""
        if data.rewards is None or data.rewards.ndim != 2:
            raise ValueError("TrueRewards needs the 'oracle' view (rewards (N, K))")
        self.labels = data.rewards

    def rewards(self, batch: dict[str, np.ndarray]) -> np.ndarray:
        """rewards[row, target]."""
        return self.labels[batch["rows"], batch["target"]]


@dataclass(frozen=True)
class ClassifierConfig:
    """Settings of a learned reward classifier (ORIL's, example-based paper App. B)."""

    steps: int = 1000
    """Training steps, all at agent construction (ORIL reward classifier: 1000 steps)."""
    lr: float = 3e-4
    """Adam learning rate (ORIL reward classifier: 3e-4)."""
    batch_size: int = 256
    """Examples per step, split evenly over tasks (ORIL reward classifier: 256)."""
    hidden_dims: tuple[int, ...] = (256, 256)
    """Hidden widths of the classifier MLP (not in the papers; our decision)."""
    encoder: str = "identity"
    """Observation encoder the classifier reads s' through (`baselines.components.encoders`):
    ``identity`` for state, ``conv`` for images (ORIL's example-based classifier discriminates
    observations, on the paper profile images; not from a paper: the slot)."""


class LearnedClassifier:
    """A task-conditioned classifier D(s', i) whose probability is the reward of task i.

    The reward of (s, a, s') is success at s' (door/drawer: reward = float(success) after the step),
    so the classifier reads the next observation, conditioned on the target task's indicator.
    It is trained for ``config.steps`` steps when the agent is built (not counted as training steps
    of the run; deterministic from the run's seed) and then frozen.

    Args:
        kind: ``"supervised"``: BCE on each task's own rows and labels (Reward Predictor).
            ``"success"``: BCE with task i's reward-1 rows as positives and every other row of
            the data, relabeled to i, as negatives, half of each per batch (VICE, offline).
            ``"examples"``: BCE with task i's success examples (`examples`) as positives and
            every row of the unlabeled data, relabeled to i, as negatives, half of each per
            batch (ORIL's reward model D(s) in the example-based setting).
        relabel_own: Also replace the own rows' labels by the classifier (VICE: "its output used
            as reward for all data"); False keeps the own labels (Reward Predictor labels the
            shared data only). ``"examples"`` has no labels: it needs True.
        config: Classifier settings.
        examples: For ``"examples"``: dataset task id -> (n, d) success observations of that
            task (conditioned on it; ``{image, state}`` batches on an image run); the classifier
            is trained for these tasks only.
        observation_space: The env's observation space, read through ``config.encoder``; None:
            a state Box of the data's size. With an image space the classifier reads the rows'
            frames (`benchmark.agent.gather_transitions`), randomly shifted while it trains
            (DrQ's augmentation, from its own generator) and never when it labels.

    The network is ``mlp(encoder(s'))``; with ``identity`` that is the MLP on the state alone.
    """

    view = "labeled"

    def __init__(self, kind: str, relabel_own: bool, config: ClassifierConfig = ClassifierConfig(),
                 examples: Mapping[int, Observations] | None = None,
                 observation_space: Any = None):
        if kind not in ("supervised", "success", "examples"):
            raise ValueError(f"kind must be 'supervised', 'success' or 'examples', got {kind!r}")
        if (kind == "examples") != (examples is not None):
            raise ValueError("success examples are given exactly for kind 'examples'")
        if kind == "examples" and not relabel_own:
            raise ValueError("kind 'examples' labels every row (relabel_own=True)")
        self.kind, self.relabel_own, self.config = kind, relabel_own, config
        self.examples = examples
        self.observation_space = observation_space
        if kind == "examples":
            self.view = "unlabeled"  # its positives are the success examples, not labels
        self.net: MLP | None = None
        self.encoder: Encoder | None = None

    def setup(self, data: Any, relabel: Relabel | None, seed: int) -> None:
        """Train the classifier on `data` (``config.steps`` Adam steps)."""
        labels = None if self.kind == "examples" else _own_labels(data)
        self.labels = labels
        c = self.config
        g = torch.Generator().manual_seed(seed + 17)
        space = self.observation_space
        if space is None:  # a flat state Box of the data's size
            space = spaces.Box(-np.inf, np.inf, data.next_observations.shape[1:], np.float32)
        # The encoder draws its init first (``identity`` has no parameters: nothing is drawn).
        self.encoder = make_encoder(c.encoder, space, g)
        images = observes_images(space)
        self.net = mlp([self.encoder.out_dim, *c.hidden_dims, 1], g)
        opt = torch.optim.Adam([*self.encoder.parameters(), *self.net.parameters()], lr=c.lr)
        shift = g if self.encoder.augmented else None  # after init, g draws the random shifts
        rng = np.random.default_rng([seed, 17])

        def next_obs(rows: np.ndarray) -> Observations:
            if images:
                return gather_transitions(data, rows, images=True)["next_observations"]
            return data.next_observations[rows]

        tasks = sorted(self.examples) if self.examples is not None else range(len(data.tasks))
        k = len(tasks)
        per_task = max(1, c.batch_size // k)
        half = per_task // 2
        y_halves = np.tile(np.r_[np.ones(half), np.zeros(per_task - half)], k)
        own = [np.flatnonzero(data.task_ids == t) for t in tasks]
        if self.kind == "supervised":
            def draw() -> tuple[Observations, np.ndarray]:
                rows = np.concatenate([o[rng.integers(0, len(o), per_task)] for o in own])
                return next_obs(rows), labels[rows]
        elif self.kind == "success":
            hit = labels >= 1.0
            pools = []
            for t in tasks:
                pos = np.flatnonzero((data.task_ids == t) & hit)
                if not len(pos):
                    raise ValueError(f"task {data.tasks[t]!r} has no reward-1 rows for VICE")
                pools.append((pos, np.flatnonzero(~((data.task_ids == t) & hit))))

            def draw() -> tuple[Observations, np.ndarray]:
                rows = np.concatenate([np.concatenate([p[rng.integers(0, len(p), half)],
                                                       n[rng.integers(0, len(n), per_task - half)]])
                                       for p, n in pools])
                return next_obs(rows), y_halves
        else:
            examples, n_rows = self.examples, len(data)

            def draw() -> tuple[Observations, np.ndarray]:
                x = []
                for t in tasks:
                    pos = examples[t]
                    x.append(index_observations(pos, rng.integers(0, num_observations(pos), half)))
                    x.append(next_obs(rng.integers(0, n_rows, per_task - half)))
                return concat_observations(x), y_halves
        target = np.repeat(np.asarray(tasks), per_task)
        self.losses: list[float] = []
        for _ in range(c.steps):
            x, y = draw()
            if relabel is not None:
                x = relabel(x, target)
            logits = self.net(self.encoder(as_tensors(x), shift)).squeeze(-1)
            loss = F.binary_cross_entropy_with_logits(
                logits, torch.as_tensor(y, dtype=torch.float32))
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            self.losses.append(loss.item())
        self.net.requires_grad_(False)
        self.encoder.requires_grad_(False)

    @torch.no_grad()
    def probability(self, next_observations: Observations) -> np.ndarray:
        """D(s', i) for observations already conditioned on task i (never augmented)."""
        assert self.net is not None and self.encoder is not None, "setup() first"
        features = self.encoder(as_tensors(next_observations))
        return torch.sigmoid(self.net(features)).squeeze(-1).numpy()

    def rewards(self, batch: dict[str, np.ndarray]) -> np.ndarray:
        """Classifier probability on shared rows (and on own rows when ``relabel_own``)."""
        p = self.probability(batch["next_observations"]).astype(np.float32)
        if self.relabel_own:
            return p
        return np.where(batch["own"], self.labels[batch["rows"]], p)

    def state_dict(self) -> dict[str, Any]:
        """The classifier's weights (and its encoder's, when it has any)."""
        assert self.net is not None and self.encoder is not None
        state = {"net": self.net.state_dict()}
        if list(self.encoder.parameters()):
            state["encoder"] = self.encoder.state_dict()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore the classifier's weights."""
        assert self.net is not None and self.encoder is not None
        self.net.load_state_dict(state["net"])
        if "encoder" in state:
            self.encoder.load_state_dict(state["encoder"])


class GoalDistance:
    """d-CQL's reward: r = -(1/G) sum_j ||x(s') - g_j||_2 over a batch of G goal examples g_j.

    Example-based paper, Sec. 5 and Table 1 caption: "the average negative pixel distance between
    each image and a batch of goal images is used as the reward". Each call draws a fresh batch
    of ``goal_batch_size`` goals (uniform, with replacement) per target task from the source's own
    generator (seeded by the run's seed, saved in `state_dict`), and rows of one target task
    share that batch. With ``pixels`` the distance is between the frames of the batch's next
    observations and of the goal examples (``{image, state}`` observations, the image entry, as
    float in [0, 1]: the paper's "pixel distance"); without, between the state vectors (a state
    profile). Frames stay uint8 until a batch is compared (only the picked goals are cast).

    Args:
        goals: Dataset task id -> goal examples of that task (conditioned on it): (n, d)
            states, or ``{image, state}`` batches with ``pixels``.
        goal_batch_size: G, goals per target task and call.
        pixels: Compare the image entries of image observations (an image run).
    """

    view = "unlabeled"

    def __init__(self, goals: Mapping[int, Observations], goal_batch_size: int = 256,
                 pixels: bool = False):
        if goal_batch_size < 1:
            raise ValueError("goal_batch_size must be >= 1")
        self.pixels = pixels
        self.goals = {t: np.asarray(g[IMAGE_KEY]) if pixels else _as_float(g)
                      for t, g in goals.items()}
        self.goal_batch_size = goal_batch_size
        self.rng = np.random.default_rng(0)

    def setup(self, data: Any, relabel: Relabel | None, seed: int) -> None:
        """Seed the goal sampler from the run's seed."""
        self.rng = np.random.default_rng([seed, 23])

    def rewards(self, batch: dict[str, np.ndarray]) -> np.ndarray:
        """(B,) minus the mean L2 distance of each row's s' to a batch of its task's goals."""
        nxt = batch["next_observations"]
        x = _as_float(nxt[IMAGE_KEY] if self.pixels else nxt)
        target = np.asarray(batch["target"])
        out = np.empty(len(x), np.float32)
        for t in np.unique(target):
            rows = target == t
            g = self.goals[int(t)]
            picked = _as_float(g[self.rng.integers(0, len(g), self.goal_batch_size)])
            d = torch.cdist(torch.from_numpy(x[rows].reshape(int(rows.sum()), -1)),
                            torch.from_numpy(picked.reshape(len(picked), -1)))
            out[rows] = -d.mean(1).numpy()
        return out

    def state_dict(self) -> dict[str, Any]:
        """The goal sampler's state."""
        return {"rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore the goal sampler's state."""
        self.rng.bit_generator.state = state["rng"]


def _as_float(x: np.ndarray) -> np.ndarray:
    """float32 features: uint8 images scaled to [0, 1], anything else cast."""
    x = np.asarray(x)
    if x.dtype == np.uint8:
        return x.astype(np.float32) / np.float32(255.0)
    return x.astype(np.float32, copy=False)
