"""Views: exactly the information each kind of method is allowed to see.

* `unlabeled()` - observations, actions, task of origin; no rewards, no success.
* `labeled(task)` - the task's own rows carry its reward; every other row is unlabeled
  (reward NaN, ``reward_mask`` False). `labeled()` labels every row with its OWN task's reward,
  the multi-task setting where only each task's own data is labeled.
* `success_examples(task)` - a few states (and images) where the task is solved.
* `oracle()` - the true reward of EVERY task for every row; only for oracle baselines (CDS,
  Sharing All), which the tables mark as such.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Unlabeled:
    """No rewards, no success labels."""

    def __str__(self) -> str:
        return "unlabeled"


@dataclass(frozen=True)
class Labeled:
    """Rewards of `task` on its own rows, or of each row's own task when `task` is None."""

    task: str | None = None

    def __str__(self) -> str:
        return "labeled" if self.task is None else f"labeled:{self.task}"


@dataclass(frozen=True)
class Oracle:
    """True rewards of every task for every row."""

    def __str__(self) -> str:
        return "oracle"


@dataclass(frozen=True)
class SuccessExamplesView:
    """Success examples of one task."""

    task: str

    def __str__(self) -> str:
        return f"success_examples:{self.task}"


View = Unlabeled | Labeled | Oracle | SuccessExamplesView


def unlabeled() -> Unlabeled:
    """The reward-free view."""
    return Unlabeled()


def labeled(task: str | None = None) -> Labeled:
    """The labeled view of `task` (or of every row's own task)."""
    return Labeled(task)


def oracle() -> Oracle:
    """The oracle view (true rewards of every task)."""
    return Oracle()


def success_examples(task: str) -> SuccessExamplesView:
    """The success examples of `task`."""
    return SuccessExamplesView(task)


def parse(text: str | View) -> View:
    """Parse a view's string form (or pass a view through).

    Forms: ``"unlabeled"``, ``"labeled"``, ``"labeled:TASK"``, ``"oracle"``,
    ``"success_examples:TASK"``.
    """
    if not isinstance(text, str):
        return text
    name, _, arg = text.partition(":")
    if name == "unlabeled" and not arg:
        return Unlabeled()
    if name == "labeled":
        return Labeled(arg or None)
    if name == "oracle" and not arg:
        return Oracle()
    if name == "success_examples" and arg:
        return SuccessExamplesView(arg)
    raise ValueError(
        f"unknown view {text!r}; use unlabeled, labeled[:TASK], oracle or success_examples:TASK"
    )


def for_run(name: str, task: str | None = None) -> View:
    """The view a method declaring `name` (`benchmark.agent.VIEWS`) gets in a run on `task`.

    ``labeled_task`` labels only `task`'s own rows; in a multi-task run (`task` None) it means
    ``labeled``. The runner and `benchmark.make_env_and_dataset` both ask this, so a script sees
    exactly what a method declaring the same view is handed.

    Raises:
        ValueError: `name` is not one of ``unlabeled, labeled_task, labeled, oracle``.
    """
    if name == "unlabeled":
        return Unlabeled()
    if name == "labeled_task":
        return Labeled(task)
    if name == "labeled":
        return Labeled()
    if name == "oracle":
        return Oracle()
    raise ValueError(
        f"unknown method view {name!r}; use unlabeled, labeled_task, labeled or oracle"
    )


@dataclass(frozen=True, eq=False)
class Transitions:
    """A dataset as contiguous arrays, ready for a replay buffer.

    N transitions, K tasks; `images` has one frame per stored observation (M >= N) and the
    two index arrays say which frame is the observation and the next observation of each row.
    """

    dataset_id: str
    view: str
    tasks: tuple[str, ...]
    observations: np.ndarray  # (N, d) float32
    actions: np.ndarray  # (N, a) float32
    next_observations: np.ndarray  # (N, d) float32
    terminated: np.ndarray  # (N,) bool
    truncated: np.ndarray  # (N,) bool
    task_ids: np.ndarray  # (N,) int64, task the row was collected for
    episode_ids: np.ndarray  # (N,) int64, dataset-wide episode index
    rewards: np.ndarray | None = None  # (N,) or (N, K) float32
    reward_mask: np.ndarray | None = None  # (N,) bool, rows that carry a label
    images: np.ndarray | None = None  # (M, H, W, 3) uint8
    image_index: np.ndarray | None = None  # (N,) int64
    next_image_index: np.ndarray | None = None  # (N,) int64

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def nbytes(self) -> int:
        """Memory held by the arrays."""
        return sum(a.nbytes for a in vars(self).values() if isinstance(a, np.ndarray))

    def gather(self, rows: np.ndarray, *, images: bool = False) -> dict[str, np.ndarray]:
        """The training batch of `rows` (a fresh copy of each field's rows).

        Args:
            rows: Row indices (any integer array; repeats allowed).
            images: Also gather ``images`` and ``next_images`` (B, H, W, 3) uint8, the frames of
                each row's observation and next observation (through ``image_index`` and
                ``next_image_index``).

        Returns:
            ``observations, actions, next_observations, terminated, task_ids`` and, when the
            view carries them, ``rewards`` and ``reward_mask`` (and the images when asked).

        Raises:
            ValueError: `images` asked of data loaded without images.
        """
        rows = np.asarray(rows)
        batch = {
            "observations": self.observations[rows],
            "actions": self.actions[rows],
            "next_observations": self.next_observations[rows],
            "terminated": self.terminated[rows],
            "task_ids": self.task_ids[rows],
        }
        if self.rewards is not None:
            batch["rewards"] = self.rewards[rows]
        if self.reward_mask is not None:
            batch["reward_mask"] = self.reward_mask[rows]
        if images:
            if self.images is None or self.image_index is None or self.next_image_index is None:
                raise ValueError(f"{self.dataset_id} was loaded without images; load it with "
                                 "images=True (a dataset generated with images)")
            batch["images"] = self.images[self.image_index[rows]]
            batch["next_images"] = self.images[self.next_image_index[rows]]
        return batch


@dataclass(frozen=True, eq=False)
class SuccessExamples:
    """States (and images) at which `task` is solved."""

    dataset_id: str
    task: str
    observations: np.ndarray  # (n, d) float32
    images: np.ndarray | None = None  # (n, H, W, 3) uint8

    def __len__(self) -> int:
        return len(self.observations)
