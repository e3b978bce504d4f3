"""The one interface every method implements, and how a method declares what data it may see.

A method is a factory decorated with `method`::

    @method(name="bc", config=Config, view="unlabeled")
    def make(config: Config, spec: AgentSpec) -> BCAgent: ...

The runner (never the method) resolves the declared `DataRequest` into dataset views, loads them,
builds `AgentSpec`, seeds everything, and then drives the agent::

    agent = make(config, spec)
    for each chunk of steps between checkpoints:
        for _ in range(chunk):
            info = agent.update(agent.sample(rng))   # rng: the runner's seeded np Generator
        save agent.state_dict(); evaluate(agent.act, ...)   # benchmark.evaluate, never the agent

An agent never gets an environment, so it cannot evaluate itself, and it never sees labels its
view does not grant. An outside method plugs in as ``"package.module:make"`` (see
the README, "Bring your own method"); `load_method` resolves that string.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

#: The views a method may ask for, from least to most information.
#:
#: - ``unlabeled``: no rewards at all (UDS, BC, the example-based methods).
#: - ``labeled_task``: the run's task's own rows labeled, other rows not (single-task runs; in a
#:   multi-task run it means ``labeled``).
#: - ``labeled``: every row labeled with the reward of the task it was collected for.
#: - ``oracle``: true rewards of every task for every row (CDS, Sharing All - oracle baselines).
VIEWS = ("unlabeled", "labeled_task", "labeled", "oracle")


@dataclass(frozen=True)
class DataRequest:
    """What a method asks the runner to load for it.

    Attributes:
        view: One of `VIEWS`.
        success_examples: Also load the success examples of the run's task(s).
    """

    view: str = "unlabeled"
    success_examples: bool = False

    def __post_init__(self) -> None:
        if self.view not in VIEWS:
            raise ValueError(f"unknown view {self.view!r}; expected one of {VIEWS}")


@dataclass(frozen=True)
class AgentSpec:
    """Everything the runner gives a method besides its config.

    Attributes:
        suite: Suite name.
        tasks: Every task of the suite, in order (task ids index into this).
        task: The task of this run, or None for a multi-task run (the agent must then act for
            every task in `tasks`).
        observation_space: The evaluation env's observation space.
        action_space: The evaluation env's action space (a Box).
        data: The `Transitions` loaded with the method's view.
        success_examples: Task -> `SuccessExamples`, when the method asked for them, else None.
        seed: The run's training seed (the runner has already seeded numpy, torch and random).
    """

    suite: str
    tasks: tuple[str, ...]
    task: str | None
    observation_space: Any
    action_space: Any
    data: Any
    success_examples: Mapping[str, Any] | None
    seed: int


@runtime_checkable
class Agent(Protocol):
    """A trainable policy. Implementations keep their optimizers inside `state_dict()`."""

    def sample(self, rng: np.random.Generator) -> Any:
        """Draw one training batch from the agent's data using the runner's generator `rng`."""

    def update(self, batch: Any) -> dict[str, float]:
        """One gradient step on `batch`; returns namespaced scalars (``"actor/loss"``)."""

    def act(self, observation: Any, task: str) -> np.ndarray:
        """The action for `observation` when performing `task` (deterministic preferred)."""

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue training bit-for-bit: weights, optimizers, own RNGs."""

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what `state_dict` returned."""


@dataclass(frozen=True)
class Method:
    """A registered method: its factory, config class and data request.

    Calling a `Method` calls its factory, so ``make(config, spec)`` keeps working after decoration.
    """

    name: str
    make: Callable[[Any, AgentSpec], Agent]
    config: type
    data: DataRequest

    def __call__(self, config: Any, spec: AgentSpec) -> Agent:
        """Build the agent."""
        return self.make(config, spec)

    def build_config(self, overrides: Mapping[str, Any] | None = None) -> Any:
        """The config: paper defaults, then `overrides`; unknown keys are an error."""
        return config_from_dict(self.config, dict(overrides or {}))


def method(
    name: str, config: type, view: str = "unlabeled", success_examples: bool = False
) -> Callable[[Callable[[Any, AgentSpec], Agent]], Method]:
    """Decorator that turns a factory ``make(config, spec) -> Agent`` into a `Method`.

    Args:
        name: Method name (results directory, tables).
        config: A frozen dataclass whose defaults are the paper's.
        view: The dataset view the method needs, one of `VIEWS`.
        success_examples: Whether the method needs success examples.
    """
    if not (dataclasses.is_dataclass(config) and config.__dataclass_params__.frozen):
        raise TypeError(f"{name}: config must be a frozen dataclass, got {config!r}")
    request = DataRequest(view=view, success_examples=success_examples)

    def wrap(make: Callable[[Any, AgentSpec], Agent]) -> Method:
        return Method(name=name, make=make, config=config, data=request)

    return wrap


def load_method(target: str) -> Method:
    """Resolve ``"module:attribute"`` (or a registered method name) to a `Method`.

    Raises:
        ValueError: The target is malformed or does not name a `Method`.
    """
    if ":" not in target:
        from baselines.registry import resolve

        target = resolve(target)
    module_name, _, attr = target.partition(":")
    try:
        obj = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as err:
        raise ValueError(f"cannot load method {target!r}: {err}") from err
    if not isinstance(obj, Method):
        raise ValueError(
            f"{target!r} is {type(obj).__name__}, not a Method; decorate the factory with "
            "@benchmark.agent.method(name=..., config=..., view=...)"
        )
    return obj


def run_config(method: Method, suite: str, profile: str) -> Any:
    """The config `method` trains with on `suite` at `profile`.

    Paper defaults, then, for the suite's registered baselines only, the override file
    ``baselines/configs/<suite>-<profile>.toml`` (an outside method always gets its own defaults).
    The runner, the plan's staleness check and the tables all call this, so they agree.
    """
    from baselines.configs import resolve  # like `load_method`: the registry's side of the line

    return resolve(method, suite, profile)


def config_from_dict(cls: type, values: Mapping[str, Any]) -> Any:
    """Build config `cls` from `values`, refusing keys it does not have (a typo must fail)."""
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ValueError(
            f"{cls.__qualname__} has no field(s) {unknown}; fields are {sorted(names)}")
    return cls(**values)


def config_to_dict(config: Any) -> dict[str, Any]:
    """A JSON-ready dict of a config dataclass (tuples become lists)."""
    return json.loads(json.dumps(dataclasses.asdict(config), default=list))


def config_hash(config: Any) -> str:
    """sha256 (first 16 hex digits) of the canonical JSON of a config."""
    blob = json.dumps(config_to_dict(config), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def sample_transitions(
    data: Any, rng: np.random.Generator, batch_size: int
) -> dict[str, np.ndarray]:
    """A uniform batch of rows of a `Transitions` (the default `Agent.sample`).

    ``data.gather`` of `batch_size` uniform rows: ``observations, actions, next_observations,
    terminated, task_ids`` and, when the view carries them, ``rewards`` and ``reward_mask``.
    """
    return data.gather(rng.integers(0, len(data), size=batch_size))
