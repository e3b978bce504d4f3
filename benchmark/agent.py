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
view does not grant.

The method registry: `method` registers the decorated factory under its name when its module is
imported. Installed packages make their methods known without being imported through the
``rewardless.methods`` entry-point group (``name = "package.module:make"``); the reference
baselines are one such package. `load_method` resolves a registered name, or a
``"package.module:make"`` string for a method that is not installed (README, "Bring your own
method"). A name belongs to one factory: a second factory under a registered name is refused.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib
import importlib.metadata
import json
import re
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from benchmark import configs
from benchmark.errors import unknown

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
        task_agnostic: The method's training never depends on the run's task (it reads the
            unlabeled view and no success examples, e.g. BC in multimodal Meta-World: "unable to
            determine which task ... it is supposed to perform", example-based paper Sec. 5.1).
            In a per-task suite the runner then trains it ONCE per seed and evaluates that agent
            on every task, instead of training the same thing once per task
            (`benchmark.runner.plan.share_training`).
    """

    view: str = "unlabeled"
    success_examples: bool = False
    task_agnostic: bool = False

    def __post_init__(self) -> None:
        if self.view not in VIEWS:
            raise ValueError(f"unknown view {self.view!r}; expected one of {VIEWS}")
        if self.task_agnostic and (self.view != "unlabeled" or self.success_examples):
            raise ValueError("a task-agnostic method reads the unlabeled view and no success "
                             f"examples (got view {self.view!r}, success_examples "
                             f"{self.success_examples}): anything else tells it the task")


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
        device: The torch device the runner was asked to train on (``rewardless run --device``:
            ``cpu``, ``cuda``, ``cuda:N``); a method places its networks and batches there (the
            reference baselines do), or trains on the CPU where it cannot.

    An image run (the observation space is ``Dict(image, state)``, `images`) loads `data` and
    the success examples with their frames; batches come from `sample_transitions` /
    `gather_transitions` with ``images=True`` so they hold what ``act`` is given.
    """

    suite: str
    tasks: tuple[str, ...]
    task: str | None
    observation_space: Any
    action_space: Any
    data: Any
    success_examples: Mapping[str, Any] | None
    seed: int
    device: str = "cpu"

    @property
    def images(self) -> bool:
        """Whether the run observes images (`observes_images`).

        Batches, success examples and ``act`` then carry ``{IMAGE_KEY: frames, STATE_KEY:
        states}`` observations.
        """
        return observes_images(self.observation_space)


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
    `on_states` is what the method does differently where a profile learns from states and the
    paper from images, beyond the observation itself (d-CQL's reward is then a distance between
    states), or ""; the findings table shows it beside the method's claims at such a profile.
    """

    name: str
    make: Callable[[Any, AgentSpec], Agent]
    config: type
    data: DataRequest
    configs: str | None = None
    on_states: str = ""

    def __call__(self, config: Any, spec: AgentSpec) -> Agent:
        """Build the agent."""
        return self.make(config, spec)

    @property
    def target(self) -> str:
        """``"module:attribute"`` of the factory (what a result file records)."""
        return f"{self.make.__module__}:{self.make.__name__}"

    def source_files(self) -> tuple[str, bool, list[tuple[str, Path]]] | None:
        """The source `source_hash` hashes: (top-level name, is a package, [(relative path, file)]).

        An outside method's whole top-level package (every ``.py`` under it, sorted by relative
        path) or its lone module; None for the suite's own packages (`OWN_PACKAGES`) or a factory
        no file holds (an interactive session). `benchmark.verify.pack` copies these files.
        """
        top = self.make.__module__.partition(".")[0]
        if top in OWN_PACKAGES:
            return None
        module = sys.modules.get(top) or importlib.import_module(top)
        roots = [Path(p) for p in getattr(module, "__path__", [])]
        if roots:
            return top, True, sorted({(f.relative_to(r).as_posix(), f) for r in roots
                                      for f in r.rglob("*.py") if "__pycache__" not in f.parts})
        if getattr(module, "__file__", None):
            return top, False, [(Path(module.__file__).name, Path(module.__file__))]
        return None

    @property
    def source_hash(self) -> str | None:
        """sha256 of an outside method's source, or None for the suite's own methods.

        An outside method is hashed as the whole top-level package its factory lives in (every
        ``.py`` file under it, by relative path and content; a lone module: that file), so an
        edit to its learner as well as to its factory makes its old results stale. The suite's
        own packages (`OWN_PACKAGES`) are pinned by the result's ``code_version`` instead.
        """
        source = self.source_files()
        if source is None:
            return None
        digest = hashlib.sha256()
        for rel, path in source[2]:
            digest.update(rel.encode() + b"\0" + path.read_bytes() + b"\0")
        return digest.hexdigest()

    def build_config(self, overrides: Mapping[str, Any] | None = None) -> Any:
        """The config: paper defaults, then `overrides`; unknown keys and wrong types are errors."""
        return configs.build(self.config, (dict(overrides or {}), f"{self.name} overrides"))


#: Top-level packages of the suite itself: their methods are pinned by the code version, not hashed.
OWN_PACKAGES = ("baselines", "benchmark")

#: Method names: lower-case letters, digits, ``-`` and ``_``; they name results folders and table
#: rows, so nothing else (no path separators, no markup) can be part of one.
NAME_PATTERN = re.compile(r"^[a-z0-9][a-z0-9_-]{0,63}$")

#: Entry-point group through which installed packages make their methods known.
ENTRY_POINTS = "rewardless.methods"

_REGISTRY: dict[str, Method] = {}


def method(
    name: str, config: type, view: str = "unlabeled", success_examples: bool = False,
    configs: str | None = None, task_agnostic: bool = False, on_states: str = "",
) -> Callable[[Callable[[Any, AgentSpec], Agent]], Method]:
    """Decorator that turns a factory ``make(config, spec) -> Agent`` into a registered `Method`.

    Args:
        name: Method name (results folder, tables), matching `NAME_PATTERN`.
        config: A frozen dataclass whose defaults are the paper's.
        view: The dataset view the method needs, one of `VIEWS`.
        success_examples: Whether the method needs success examples.
        configs: Package holding the method's per-suite/profile override files
            ``<suite>-<profile>.toml`` (`benchmark.configs`); None: always its defaults.
        task_agnostic: Its training never depends on the run's task (`DataRequest`): in a
            per-task suite one training per seed serves every task.
        on_states: How the method deviates from the paper's where it learns from states rather
            than images, beyond the input (`Method.on_states`); "" where it does not.

    Raises:
        ValueError: The name is malformed or belongs to another registered factory.
    """
    if not NAME_PATTERN.match(name):
        raise ValueError(f"method name {name!r} must match {NAME_PATTERN.pattern}")
    if not (dataclasses.is_dataclass(config) and config.__dataclass_params__.frozen):
        raise TypeError(f"{name}: config must be a frozen dataclass, got {config!r}")
    request = DataRequest(view=view, success_examples=success_examples,
                          task_agnostic=task_agnostic)

    def wrap(make: Callable[[Any, AgentSpec], Agent]) -> Method:
        m = Method(name=name, make=make, config=config, data=request, configs=configs,
                   on_states=on_states)
        owner = methods().get(name)
        if owner is not None and owner != m.target:
            raise ValueError(f"method name {name!r} belongs to the installed method {owner}; "
                             f"{m.target} must choose another name")
        known = _REGISTRY.get(name)
        if known is not None and known.target != m.target:
            raise ValueError(f"method name {name!r} is already registered by {known.target}")
        _REGISTRY[name] = m
        return m

    return wrap


def methods() -> dict[str, str]:
    """Every installed method (entry points of `ENTRY_POINTS`): name -> ``"module:attribute"``.

    Nothing is imported. Two packages registering one name is an error naming both. The scan
    (~34 ms: every distribution's metadata) is done once per import path (`sys.path`), not once
    per call: the tables and `benchmark.results.check` ask for every cell and every file.
    """
    return dict(_scan_methods(tuple(sys.path)))


#: The distribution whose ``rewardless.methods`` entry points are the reference baselines.
REFERENCE_DISTRIBUTION = "rewardless"


def reference_methods() -> dict[str, str]:
    """The reference baselines: the methods this suite's own distribution registers.

    An outside package may register methods by entry point too (`methods` lists them); those
    are installed but not reference baselines, and their results are the researcher's own
    (`benchmark.paths.own_results_root`).
    """
    return dict(_scan_methods(tuple(sys.path), reference=True))


@functools.lru_cache(maxsize=8)
def _scan_methods(path: tuple[str, ...], reference: bool = False
                  ) -> tuple[tuple[str, str], ...]:
    found: dict[str, str] = {}
    for ep in importlib.metadata.entry_points(group=ENTRY_POINTS):
        if ep.name in found and found[ep.name] != ep.value:
            raise ValueError(f"method name {ep.name!r} is registered twice: {found[ep.name]} "
                             f"and {ep.value}")
        dist = getattr(ep, "dist", None)
        if reference and (dist is None or dist.name != REFERENCE_DISTRIBUTION):
            continue
        found[ep.name] = ep.value
    return tuple(sorted(found.items()))


def load_method(target: str) -> Method:
    """Resolve a registered method name or a ``"module:attribute"`` string to a `Method`.

    Raises:
        ValueError: Unknown name, malformed target, or a target that is not a `Method`.
    """
    if ":" not in target:
        if target in _REGISTRY:
            return _REGISTRY[target]
        installed = methods()
        if target not in installed:
            raise ValueError(unknown("method", target, installed)
                             + " (or give an outside one as module:factory)")
        target = installed[target]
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

    Paper defaults, then the method's own override file for the suite and profile, if it declares
    a ``configs`` package and the file exists (`benchmark.configs`). The runner, the plan's
    staleness check and the tables all call this, so they agree.
    """
    return configs.resolve(method, suite, profile, readers=_readers_of)


def _readers_of(package: str) -> dict[str, Method]:
    """Every installed method that declares the override package `package`, by name."""
    return {name: m for name in methods() if (m := load_method(name)).configs == package}


def config_from_dict(cls: type, values: Mapping[str, Any]) -> Any:
    """Build config `cls` from `values`; unknown keys and wrong types are errors (a typo fails)."""
    return configs.build(cls, (dict(values), cls.__qualname__))


def config_to_dict(config: Any) -> dict[str, Any]:
    """A JSON-ready dict of a config dataclass (tuples become lists)."""
    return configs.to_dict(config)


def config_hash(config: Any) -> str:
    """sha256 (first 16 hex digits) of the canonical JSON of a config (see `canonical_config`)."""
    return hash_config_dict(config_to_dict(config))


#: Config fields added after results existed, with the value that reproduces what the code did
#: before them. The canonical form drops such a field where it holds that value, so adding it does
#: not make every earlier result stale, while any other value (or a changed default) changes the
#: hash as it must. Kept as it is on purpose (issue 46 asked): a config schema version would say
#: the same more plainly, but bumping it changes every hash that results already record, and the
#: names here are the learners' own fields (a method's field of one of these names with another
#: meaning would hash its implied value away too; none has one: tests/test_configs.py).
IMPLIED_FIELDS: dict[str, Any] = {
    "encoder": "identity",  # the observation encoder slot; every learner flattened states before
    "reward_shift": 0.0,  # CQL's reward transform (AntMaze); rewards were used as given before
    "reward_scale": 1.0,
}


def canonical_config(config: dict[str, Any]) -> dict[str, Any]:
    """A config dict without the `IMPLIED_FIELDS` that hold their implied value, at any depth."""
    out = {}
    for key, value in config.items():
        if key in IMPLIED_FIELDS and value == IMPLIED_FIELDS[key]:
            continue
        out[key] = canonical_config(value) if isinstance(value, dict) else value
    return out


def hash_config_dict(config: dict[str, Any]) -> str:
    """sha256 (first 16 hex digits) of a config dict's canonical JSON.

    Also applied to a result's recorded config, so a result can be checked against its hash.
    """
    blob = json.dumps(canonical_config(config), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


# ------------------------------------------------------------------ observation batches
#
# An env that observes images (multimodal Meta-World at the paper profile) gives
# ``Dict(image=Box(0, 255, (H, W, 3), uint8), state=Box((d,), float32))``; a batch of such
# observations is the same dict with a batch axis first, images kept uint8 (a learner casts the
# batch it trains on, never the dataset). A state env gives a Box, and a batch is an (B, d) array.

#: Key of the camera frame in an image observation.
IMAGE_KEY = "image"
#: Key of the state vector in an image observation.
STATE_KEY = "state"

#: One observation batch: (B, d) float32 states, or ``{IMAGE_KEY: (B, H, W, 3) uint8, STATE_KEY:
#: (B, d) float32}``.
Observations = np.ndarray | dict[str, np.ndarray]


def observes_images(observation_space: Any) -> bool:
    """Whether `observation_space` is an image observation ``Dict(image, state)``."""
    inner = getattr(observation_space, "spaces", None)
    return isinstance(inner, Mapping) and IMAGE_KEY in inner


def gather_transitions(data: Any, rows: np.ndarray, images: bool = False) -> dict[str, Any]:
    """The training batch of `rows` of a `Transitions`, observations as the env observes them.

    Args:
        data: A `benchmark.data.Transitions`.
        rows: Row indices (repeats allowed).
        images: The run observes images: ``observations`` and ``next_observations`` are then
            ``{IMAGE_KEY: frames (B, H, W, 3) uint8, STATE_KEY: (B, d)}`` (the frames through
            ``image_index`` / ``next_image_index``, `Transitions.gather` with ``images=True``).

    Returns:
        ``data.gather(rows)`` (``observations, actions, next_observations, terminated,
        task_ids`` and, when the view carries them, ``rewards`` and ``reward_mask``), with the
        observations in the image form when `images`.
    """
    if not images:
        return data.gather(rows)
    batch = data.gather(rows, images=True)
    batch["observations"] = {IMAGE_KEY: batch.pop("images"), STATE_KEY: batch["observations"]}
    batch["next_observations"] = {IMAGE_KEY: batch.pop("next_images"),
                                  STATE_KEY: batch["next_observations"]}
    return batch


def sample_transitions(
    data: Any, rng: np.random.Generator, batch_size: int, images: bool = False
) -> dict[str, Any]:
    """A uniform batch of rows of a `Transitions` (the default `Agent.sample`).

    `gather_transitions` of `batch_size` uniform rows: ``observations, actions,
    next_observations, terminated, task_ids`` and, when the view carries them, ``rewards`` and
    ``reward_mask``; with `images` (an image run, `AgentSpec.images`) the observations carry
    their frames.
    """
    return gather_transitions(data, rng.integers(0, len(data), size=batch_size), images=images)


def success_observations(examples: Any, images: bool = False) -> Observations:
    """A `benchmark.data.SuccessExamples` set as an observation batch (float32 states, or frames).

    Raises:
        ValueError: `images` asked of examples loaded without images.
    """
    states = np.asarray(examples.observations, np.float32)
    if not images:
        return states
    if examples.images is None:
        raise ValueError(f"{examples.dataset_id}: success examples loaded without images; the "
                         "run observes images")
    return {IMAGE_KEY: examples.images, STATE_KEY: states}


def index_observations(observations: Observations, index: Any) -> Observations:
    """``observations[index]`` of an observation batch (each entry of an image batch)."""
    if isinstance(observations, Mapping):
        return {k: v[index] for k, v in observations.items()}
    return observations[index]


def concat_observations(parts: list[Observations]) -> Observations:
    """Observation batches joined along the batch axis (each entry of image batches)."""
    if parts and isinstance(parts[0], Mapping):
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return np.concatenate(parts)


def num_observations(observations: Observations) -> int:
    """The batch size of an observation batch."""
    if isinstance(observations, Mapping):
        return len(next(iter(observations.values())))
    return len(observations)
