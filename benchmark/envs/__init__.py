"""Domains: one folder each, one `Domain` record each, found by looking rather than by a list.

A domain is a simulated world with its tasks: ``benchmark/envs/<domain>/`` holds the gymnasium env
(``env.py``), the behaviour policies and their `Roller` that generate its datasets
(``policies.py``), and, in its ``__init__.py``, the `Domain` record passed to `register`. Every
other place that needs to know about a domain derives it from the record: gymnasium ids, task
tuples, where the observation's task indicator sits, dataset-spec validation, the suites and their
protocols (`benchmark.protocol`), CLI choices and table columns. The record is cheap to import (it
names the env and roller classes as ``"module:Class"`` strings): the simulator is imported only
when an env or roller is made.

Discovery: every subpackage of this package, then every ``rewardless.domains`` entry point (an
installed package adds a domain with ``[project.entry-points."rewardless.domains"]
mydomain = "mypkg.mydomain"``, a module that calls `register`). The toy point-mass
(``benchmark/envs/toy/``) is the worked example of a complete domain.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import pkgutil
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from benchmark import gl

gl.choose_backend()  # before any domain imports MuJoCo (headless machines: egl, else osmesa)

if TYPE_CHECKING:
    from benchmark.suite import Suite


@dataclass(frozen=True)
class TaskIndicator:
    """A one-hot task id occupying ``obs[..., offset : offset + num_tasks]``."""

    offset: int
    num_tasks: int

    @property
    def slice(self) -> slice:
        """The indicator's slice of the last observation axis."""
        return slice(self.offset, self.offset + self.num_tasks)


@dataclass(frozen=True)
class Domain:
    """Everything the library knows about a domain, in one record.

    Attributes:
        name: Domain name (``DatasetSpec.domain``, folder name).
        tasks: Task names in task-id order (also the tables' order).
        env_id: Gymnasium id, registered by `register` with `env_entry_point`.
        env_entry_point: ``"module:Class"`` of the env; the class takes ``task=`` and ``images=``
            and switches task at ``reset(options={"task": ...})``.
        episode_steps: Steps after which an episode is truncated.
        task_indicator: Where the observation says which task is performed, or None when the
            observations carry no task id (one agent per task).
        roller: ``"module:Class"`` of the behaviour roller, ``Class(images=...)`` with
            ``rollout(task, behaviour, seed) -> Episode`` (docs/ARCHITECTURE.md, "Roller").
        images: Whether the env can render image observations.
        suites: The evaluation suites over this domain (`benchmark.suite.Suite`).
        failure: ``"module:function"`` of the domain's failure test, or None (no such states):
            ``function(observations (n, d)) -> (n,) bool``, the states from which no task can be
            completed any more (AntMaze: the ant on its back). Learners value a transition into
            one as entering an absorbing state of reward 0 (`Domain.failed`).
    """

    name: str
    tasks: tuple[str, ...]
    env_id: str
    env_entry_point: str
    episode_steps: int
    task_indicator: TaskIndicator | None
    roller: str
    images: bool
    suites: tuple[Suite, ...] = ()
    failure: str | None = None

    def __post_init__(self) -> None:
        if len(set(self.tasks)) != len(self.tasks) or not self.tasks:
            raise ValueError(f"domain {self.name!r}: tasks must be distinct and non-empty")
        ind = self.task_indicator
        if ind is not None and ind.num_tasks != len(self.tasks):
            raise ValueError(f"domain {self.name!r}: a task indicator of {ind.num_tasks} tasks "
                             f"for {len(self.tasks)} tasks")
        for suite in self.suites:
            if suite.domain != self.name:
                raise ValueError(f"suite {suite.name!r} names domain {suite.domain!r}, "
                                 f"listed under {self.name!r}")

    def failed(self, observations: Any) -> np.ndarray:
        """Which of `observations` (n, d) are failure states (``failure``), a (n,) bool array.

        A domain without a failure test has none: all False. Observations as the data and the
        env give them (a state vector, the task indicator after it).
        """
        obs = np.asarray(observations)
        if self.failure is None:
            return np.zeros(obs.shape[:-1], bool)
        return np.asarray(_load(self.failure)(obs), bool)

    def make_roller(self, images: bool = False) -> Any:
        """The domain's `Roller` (imports the simulator), holding one env for many episodes."""
        return _load(self.roller)(images=images)


_DOMAINS: dict[str, Domain] = {}


def register(domain: Domain) -> Domain:
    """Register `domain` and its gymnasium id (once; registering the same record again is a no-op).

    Raises:
        ValueError: Another record already holds the name, the gymnasium id or a suite name.
    """
    known = _DOMAINS.get(domain.name)
    if known is not None:
        if known == domain:
            return known
        raise ValueError(f"domain {domain.name!r} is registered twice, differently")
    taken = {s.name: d.name for d in _DOMAINS.values() for s in d.suites}
    for suite in domain.suites:
        if suite.name in taken:
            raise ValueError(f"suite {suite.name!r} of domain {domain.name!r} is already a suite "
                             f"of domain {taken[suite.name]!r}")
    if any(d.env_id == domain.env_id for d in _DOMAINS.values()):
        raise ValueError(f"gymnasium id {domain.env_id!r} is already a domain's")
    if domain.env_id not in gym.envs.registration.registry:
        # No passive env checker at every gym.make: every domain passes gymnasium's full
        # check_env in tests/envs/test_domains.py, and the runtime copy only repeated one false
        # alarm in every run (door/drawer's hidden goal, always 0, is bounded [0, 0]).
        gym.register(id=domain.env_id, entry_point=domain.env_entry_point, max_episode_steps=None,
                     disable_env_checker=True)
    _DOMAINS[domain.name] = domain
    return domain


def get(name: str) -> Domain:
    """The registered domain `name`.

    Raises:
        KeyError: Unknown domain (the message lists the registered ones).
    """
    try:
        return _DOMAINS[name]
    except KeyError:
        raise KeyError(f"unknown domain {name!r}; domains: {sorted(_DOMAINS)}") from None


def domains() -> tuple[Domain, ...]:
    """Every registered domain, by name."""
    return tuple(_DOMAINS[k] for k in sorted(_DOMAINS))


def make_roller(domain: str, images: bool = False) -> Any:
    """The `Roller` of `domain` (see `Domain.make_roller`).

    Raises:
        ValueError: Unknown domain.
    """
    try:
        record = get(domain)
    except KeyError as err:
        raise ValueError(str(err.args[0])) from None
    return record.make_roller(images)


def _load(target: str) -> Any:
    module, _, attr = target.partition(":")
    return getattr(importlib.import_module(module), attr)


def _discover() -> None:
    """Import every domain subpackage, then every ``rewardless.domains`` entry point."""
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.ispkg:
            importlib.import_module(f"{__name__}.{info.name}")
    for ep in importlib.metadata.entry_points(group="rewardless.domains"):
        ep.load()


_discover()
