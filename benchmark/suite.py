"""The records of an evaluation protocol: `Suite`, `Settings` and the frozen `Protocol`.

A domain declares its suites with a `Suite` holding one `Settings` per profile; the `Protocol`
they become has a hash that result files record. Nothing here imports the rest of the package.

A suite is declared where its domain is (``benchmark/envs/<domain>/suites.py``, a `Suite` with one
`Settings` per profile, each number there with its source); `benchmark.protocol.get` looks one up
among the registered domains and builds its `Protocol`. The rules every suite shares (profiles,
scoring by position, the success metric) are `benchmark.protocol`'s docstring.

`Protocol` extends `Settings` with what the suite and its domain fix (suite, domain, env id, tasks,
data), so each per-profile field is defined once.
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
class Settings:
    """The per-profile part of a suite's protocol.

    Attributes:
        images: Whether observations include images (False = state observations).
        train_steps: Gradient steps per run.
        checkpoint_every: Steps between checkpoints; every checkpoint is evaluated (curves).
        scored_checkpoints: The final this-many checkpoints are scored.
        eval_episodes: Evaluation episodes per task per checkpoint.
        seeds: Training seeds.
        source: Where each number comes from.
        dataset_id: Replaces the suite's transitions dataset for this profile only (the smoke
            profile reads the tiny datasets); None: the suite's.
        success_examples_id: Likewise for the success examples.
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


@dataclass(frozen=True, kw_only=True)
class Protocol(Settings):
    """How one suite is trained and scored at one profile: its `Settings` and what the suite fixes.

    Attributes (besides `Settings`'):
        suite: Suite name (``"multimodal"``, ``"doordrawer"``).
        profile: One of `PROFILES`.
        domain: Environment domain (a registered `benchmark.envs.Domain`).
        env_id: Gymnasium id evaluated on.
        tasks: Task names, in table order.
        multitask: True when one run trains ONE task-conditioned agent that is evaluated on every
            task (door/drawer: a run = method x seed); False when a run is method x task x seed.
        dataset_id: The transitions dataset a method's view is loaded from (the profile's, else
            the suite's).
        success_examples_id: Dataset of success examples (None: taken from `dataset_id` itself).
        success_metric: How an episode's success is decided (`ANY_STEP`).
        aggregate: How seed scores are summarised in tables.
    """

    suite: str
    profile: str
    domain: str
    env_id: str
    tasks: tuple[str, ...]
    multitask: bool
    dataset_id: str
    success_examples_id: str | None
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
