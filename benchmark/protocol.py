"""The evaluation protocol of every suite, as frozen data.

A `Protocol` says everything a score depends on that is not the method: the tasks, the dataset,
how long to train, when to checkpoint, which checkpoints are scored, how many evaluation episodes
each scored checkpoint gets, the fixed evaluation reset seeds, the success metric, the training
seeds and the aggregate. `get(suite, profile)` is the only way the runner, `evaluate()` and the
tables learn it, so a protocol cannot drift between them.

Profiles:
    ``paper``: the papers' settings. Example-based paper (multimodal, Sec. 5 / Table 1 caption):
        500k gradient steps, a checkpoint every 5k, score = success over the final 5 checkpoints
        x 3 seeds x 10 episodes. Data-sharing paper (door/drawer, Table 1 caption): 6 seeds, mean
        +- 95% CI; its training length, checkpointing and episode count are not in the paper text
        (Appendix B is not in our copy), so we DECIDE 500k steps, checkpoint every 5k, score the
        final checkpoint only, 10 episodes per task - written here, not hidden in code.
    ``cpu``: state observations and reduced steps, sized so one whole table finishes on a 2-core
        machine in hours. Door/drawer: 15k steps, checkpoint every 5k; with the cpu method configs
        of baselines/configs/doordrawer-cpu.toml a CQL-family update runs ~30/s on one thread
        (RCE ~13/s), so a run costs ~9 min (RCE ~20) and 8 methods x 3 seeds ~2 h on 2 workers.
        (10k steps was measured too short: CUDS's Q-values were still recovering from their early
        conservative dip and 3 of 4 tasks were at 0% at 10k, issue 5 note.) Multimodal: 10k
        steps; 5 methods x 5 tasks x 3 seeds = 75 runs. The protocol keeps the papers' seed
        counts; a sweep may run fewer and the tables say how many.
    ``smoke``: CI plumbing; a few hundred steps, 2 seeds, 2 episodes, the tiny datasets. Its numbers
        mean nothing and are never compared with a paper.

Scoring is always by position (the final `scored_checkpoints` checkpoints), never by picking the
best checkpoint. The success metric is `ANY_STEP`: an episode counts as a success when
``info["success"]`` is true at any step of it (the data-sharing paper's Meta-World success is
per-episode success; the example-based paper counts "episodes in which the task is solved").
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass

PROFILES = ("smoke", "cpu", "paper")

#: Success metric name: an episode succeeds if ``info["success"]`` is true at any step.
ANY_STEP = "any_step"

#: Evaluation reset seeds start here: far above the seeds datasets use, so no evaluation episode
#: starts from a state a dataset episode started from.
EVAL_SEED_BASE = 1_000_000_000


@dataclass(frozen=True)
class Protocol:
    """How one suite is trained and scored at one profile.

    Attributes:
        suite: Suite name (``"multimodal"``, ``"doordrawer"``).
        profile: One of `PROFILES`.
        domain: Environment domain (key of ``benchmark.envs.ENV_IDS``).
        env_id: Gymnasium id evaluated on.
        tasks: Task names, in table order.
        multitask: True when one run trains ONE task-conditioned agent that is evaluated on every
            task (door/drawer: a run = method x seed); False when a run is method x task x seed.
        dataset_id: The transitions dataset a method's view is loaded from.
        success_examples_id: Dataset of success examples (None: taken from `dataset_id` itself).
        images: Whether observations include images (False = state observations).
        train_steps: Gradient steps per run.
        checkpoint_every: Steps between checkpoints; every checkpoint is evaluated (curves).
        scored_checkpoints: The final this-many checkpoints are scored.
        eval_episodes: Evaluation episodes per task per checkpoint.
        seeds: Training seeds.
        success_metric: How an episode's success is decided (`ANY_STEP`).
        aggregate: How seed scores are summarised in tables.
        source: Where each number comes from.
        data_loader: ``module:function`` with the signature of ``benchmark.data.load``.
        env_module: Module imported before ``gym.make`` so that `env_id` is registered.
    """

    suite: str
    profile: str
    domain: str
    env_id: str
    tasks: tuple[str, ...]
    multitask: bool
    dataset_id: str
    success_examples_id: str | None
    images: bool
    train_steps: int
    checkpoint_every: int
    scored_checkpoints: int
    eval_episodes: int
    seeds: tuple[int, ...]
    success_metric: str = ANY_STEP
    aggregate: str = "mean over seeds +- 95% t-interval; IQM + stratified bootstrap (rliable)"
    source: str = ""
    data_loader: str = "benchmark.data:load"
    env_module: str = "benchmark.envs"

    def __post_init__(self) -> None:
        if self.profile not in PROFILES:
            raise ValueError(f"unknown profile {self.profile!r}; expected one of {PROFILES}")
        if self.train_steps % self.checkpoint_every:
            raise ValueError("train_steps must be a multiple of checkpoint_every")
        if not 1 <= self.scored_checkpoints <= self.train_steps // self.checkpoint_every:
            raise ValueError("scored_checkpoints must be between 1 and the number of checkpoints")
        if self.eval_episodes < 1 or not self.seeds:
            raise ValueError("need at least one evaluation episode and one seed")

    @property
    def checkpoint_steps(self) -> tuple[int, ...]:
        """Steps at which a checkpoint is taken and evaluated: every, 2*every, ..., train_steps."""
        return tuple(range(self.checkpoint_every, self.train_steps + 1, self.checkpoint_every))

    @property
    def scored_steps(self) -> tuple[int, ...]:
        """The checkpoints that count for the score: the final `scored_checkpoints` ones."""
        return self.checkpoint_steps[-self.scored_checkpoints:]

    @property
    def eval_seeds(self) -> tuple[int, ...]:
        """The fixed evaluation reset seeds, the same for every task, checkpoint and training seed.

        Same seeds everywhere make checkpoints and methods paired comparisons.
        """
        return tuple(range(EVAL_SEED_BASE, EVAL_SEED_BASE + self.eval_episodes))

    @property
    def episodes_per_score(self) -> int:
        """Evaluation episodes behind one (task, seed) score."""
        return self.scored_checkpoints * self.eval_episodes

    def to_dict(self) -> dict:
        """A JSON-ready dict of every field."""
        d = dataclasses.asdict(self)
        d["tasks"], d["seeds"] = list(self.tasks), list(self.seeds)
        return d

    @property
    def hash(self) -> str:
        """sha256 (first 16 hex digits) of the canonical JSON of `to_dict()`."""
        blob = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


MULTIMODAL_TASKS = ("dial-turn", "door-open", "drawer-open", "lever-pull", "plate-slide")
DOORDRAWER_TASKS = ("door-open", "door-close", "drawer-open", "drawer-close")

_EXAMPLE_BASED = "example-based paper, Sec. 5 and Table 1 caption"
_DATA_SHARING = "data-sharing paper, Table 1 caption (6 seeds, 95% CI); the rest decided (module)"

_SUITES: dict[str, dict] = {
    "multimodal": dict(
        domain="multimodal", env_id="Rewardless/MultimodalMetaWorld-v1", tasks=MULTIMODAL_TASKS,
        multitask=False, dataset_id="multimodal/replay-v1",
        success_examples_id="multimodal/success-examples-v1",
    ),
    "doordrawer": dict(
        domain="doordrawer", env_id="Rewardless/DoorDrawer-v1", tasks=DOORDRAWER_TASKS,
        multitask=True, dataset_id="doordrawer/multitask-v1", success_examples_id=None,
    ),
    # A two-task point-mass suite that exercises the whole pipeline in milliseconds (tests, and an
    # outside method's first check). Never in a table.
    "toy": dict(
        domain="toy", env_id="Rewardless/ToyReach-v0", tasks=("left", "right"), multitask=True,
        dataset_id="toy/reach-v0", success_examples_id=None,
        data_loader="benchmark.runner.toy:load", env_module="benchmark.runner.toy",
    ),
}

_PROFILES: dict[tuple[str, str], dict] = {
    ("multimodal", "paper"): dict(
        images=True, train_steps=500_000, checkpoint_every=5_000, scored_checkpoints=5,
        eval_episodes=10, seeds=(0, 1, 2), source=_EXAMPLE_BASED,
    ),
    ("multimodal", "cpu"): dict(
        images=False, train_steps=10_000, checkpoint_every=1_000, scored_checkpoints=3,
        eval_episodes=10, seeds=(0, 1, 2), source=_EXAMPLE_BASED + "; steps reduced (cpu profile)",
    ),
    ("multimodal", "smoke"): dict(
        images=False, train_steps=200, checkpoint_every=100, scored_checkpoints=1,
        eval_episodes=2, seeds=(0, 1), dataset_id="multimodal/replay-tiny-v1",
        success_examples_id="multimodal/success-examples-tiny-v1", source="smoke (plumbing only)",
    ),
    ("doordrawer", "paper"): dict(
        images=False, train_steps=500_000, checkpoint_every=5_000, scored_checkpoints=1,
        eval_episodes=10, seeds=(0, 1, 2, 3, 4, 5), source=_DATA_SHARING,
    ),
    ("doordrawer", "cpu"): dict(
        images=False, train_steps=15_000, checkpoint_every=5_000, scored_checkpoints=1,
        eval_episodes=10, seeds=(0, 1, 2, 3, 4, 5), source=_DATA_SHARING + "; steps reduced (cpu)",
    ),
    ("doordrawer", "smoke"): dict(
        images=False, train_steps=200, checkpoint_every=100, scored_checkpoints=1,
        eval_episodes=2, seeds=(0, 1), dataset_id="doordrawer/multitask-tiny-v1",
        source="smoke (plumbing only)",
    ),
    ("toy", "smoke"): dict(
        images=False, train_steps=40, checkpoint_every=10, scored_checkpoints=2,
        eval_episodes=3, seeds=(0, 1), source="toy suite (plumbing only)",
    ),
}

SUITES = tuple(_SUITES)


def get(suite: str, profile: str) -> Protocol:
    """The frozen protocol of `suite` at `profile`.

    Raises:
        KeyError: Unknown suite or profile, with the known ones in the message.
    """
    if (suite, profile) not in _PROFILES:
        raise KeyError(
            f"no protocol for suite={suite!r} profile={profile!r}; "
            f"suites {SUITES}, profiles {PROFILES}"
        )
    fields = {**_SUITES[suite], **_PROFILES[(suite, profile)]}
    return Protocol(suite=suite, profile=profile, **fields)
