"""The evaluation protocol of every suite, as frozen data.

A `Protocol` says everything a score depends on that is not the method: the tasks, the dataset,
how long to train, when to checkpoint, which checkpoints are scored, how many evaluation episodes
each scored checkpoint gets, the fixed evaluation reset seeds, the success metric, the training
seeds and the aggregate. `get(suite, profile)` is the only way the runner, `evaluate()` and the
tables learn it, so a protocol cannot drift between them.

A suite is declared where its domain is (``benchmark/envs/<domain>/__init__.py``, a `Suite` with
one `Settings` per profile, each number there with its source); this module holds the rules every
suite shares. Profiles:
    ``paper``: the papers' settings (where a paper is silent, the decision is written beside the
        number, never hidden in code).
    ``cpu``: state observations and reduced steps, sized so one whole table finishes on a 2-core
        machine in hours. The protocol keeps the papers' seed counts; a sweep may run fewer and the
        tables say how many.
    ``smoke``: CI plumbing; a few hundred steps, 2 seeds, 2 episodes, the tiny datasets. Its numbers
        mean nothing and are never compared with a paper.
    ``ci``: the regression check's size (`benchmark.regression`): the toy suite only, a thousand
        updates with small networks, minutes for every reference baseline on 2 cores. Its numbers
        say only "the learners still learn"; no paper suite has it, so it never reaches a table.

Scoring is always by position (the final `scored_checkpoints` checkpoints), never by picking the
best checkpoint. The success metric is `ANY_STEP`: an episode counts as a success when
``info["success"]`` is true at any step of it (the data-sharing paper's Meta-World success is
per-episode success; the example-based paper counts "episodes in which the task is solved").
An action that is not a finite array of the action space's shape ends its episode as a failure; a
finite action outside the action box is clipped to it (`benchmark.evaluate.checked_action`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass

PROFILES = ("smoke", "cpu", "paper", "ci")

#: Success metric name: an episode succeeds if ``info["success"]`` is true at any step.
ANY_STEP = "any_step"

#: How the tables summarise a cell, a difference or a level test (`benchmark.stats`): the one
#: interval method, named the same in every result's protocol, caption, finding and page.
INTERVAL_METHOD = ("95% hierarchical bootstrap interval (seeds resampled, then each seed's "
                   "episodes: Beta(k+1/2, n-k+1/2)), 10,000 draws, holding the observed mean; "
                   "none from one seed")

#: Evaluation reset seeds start here: far above the seeds datasets use, so no evaluation episode
#: starts from a state a dataset episode started from.
EVAL_SEED_BASE = 1_000_000_000


@dataclass(frozen=True)
class Protocol:
    """How one suite is trained and scored at one profile.

    Attributes:
        suite: Suite name (``"multimodal"``, ``"doordrawer"``).
        profile: One of `PROFILES`.
        domain: Environment domain (a registered `benchmark.envs.Domain`).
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
    aggregate: str = ("mean over seeds with a " + INTERVAL_METHOD
                      + "; IQM and P(improvement): rliable, stratified bootstrap")
    source: str = ""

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
        """sha256 (first 16 hex digits) of the canonical `to_dict()` (see `protocol_hash`)."""
        return protocol_hash(self.to_dict())


#: Fields of the first protocols that no longer vary: every suite loaded its data with
#: ``benchmark.data:load`` and registered its env by importing ``benchmark.envs`` (the toy suite
#: had its own loader, since replaced by a real dataset). Their values stay in the hashed form, so
#: the hash of a protocol is the same whether its dict was written before or after they went.
_FIXED_FIELDS = {"data_loader": "benchmark.data:load", "env_module": "benchmark.envs"}


#: `Protocol.aggregate` describes how the tables summarise runs; it changes nothing a run does,
#: so it is not hashed: its value when hashes were first taken stands in for whatever a protocol
#: says, and every earlier hash holds while the description can tell the truth (issue 44: it said
#: "t-interval" while the tables drew a bootstrap).
_UNHASHED = {"aggregate": "mean over seeds +- 95% t-interval; IQM + stratified bootstrap (rliable)"}


def protocol_hash(protocol: dict) -> str:
    """sha256 (first 16 hex digits) of a protocol dict's canonical JSON.

    Used for a live `Protocol` and for the protocol a result file recorded, so a result can be
    checked against the protocol it claims (`benchmark.results.check`). `_UNHASHED` fields do
    not count.
    """
    canonical = {**_FIXED_FIELDS, **protocol, **_UNHASHED}
    blob = json.dumps(canonical, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Settings:
    """The per-profile part of a suite's protocol (see `Protocol` for each field).

    ``dataset_id`` / ``success_examples_id`` replace the suite's own for this profile only (the
    smoke profile reads the tiny datasets).
    """

    images: bool
    train_steps: int
    checkpoint_every: int
    scored_checkpoints: int
    eval_episodes: int
    seeds: tuple[int, ...]
    source: str
    dataset_id: str | None = None
    success_examples_id: str | None = None


@dataclass(frozen=True)
class Suite:
    """An evaluation suite over a domain, declared in the domain's folder.

    Attributes:
        name: Suite name (``--suite``, results folder, table columns).
        domain: Name of the `benchmark.envs.Domain` it is evaluated in.
        multitask: One task-conditioned agent per seed (True) or one agent per task (False).
        dataset_id: Transitions dataset of the paper and cpu profiles.
        success_examples_id: Dataset of success examples (None: taken from the transitions).
        profiles: Profile name -> `Settings`.
        in_tables: Whether paper tables and ``reproduce`` run it (the toy suite: no).
    """

    name: str
    domain: str
    multitask: bool
    dataset_id: str
    success_examples_id: str | None
    profiles: dict[str, Settings]
    in_tables: bool = True

    def __post_init__(self) -> None:
        unknown = sorted(set(self.profiles) - set(PROFILES))
        if unknown:
            raise ValueError(f"suite {self.name!r}: unknown profile(s) {unknown}; {PROFILES}")


def suites() -> dict[str, Suite]:
    """Every registered suite, by name (from the registered domains)."""
    from benchmark import envs

    return {s.name: s for d in envs.domains() for s in d.suites}


def get(suite: str, profile: str) -> Protocol:
    """The frozen protocol of `suite` at `profile`.

    Raises:
        KeyError: Unknown suite or profile, with the known ones in the message.
    """
    from benchmark import envs

    known = suites()
    if suite not in known or profile not in known[suite].profiles:
        raise KeyError(
            f"no protocol for suite={suite!r} profile={profile!r}; "
            f"suites {tuple(sorted(known))}, profiles {PROFILES}"
        )
    s = known[suite]
    domain = envs.get(s.domain)
    settings = dataclasses.asdict(s.profiles[profile])
    return Protocol(
        suite=suite, profile=profile, domain=domain.name, env_id=domain.env_id,
        tasks=domain.tasks, multitask=s.multitask,
        dataset_id=settings.pop("dataset_id") or s.dataset_id,
        success_examples_id=settings.pop("success_examples_id") or s.success_examples_id,
        **settings,
    )


