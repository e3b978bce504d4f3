"""The versioned results schema: one JSON file per run, raw successes only.

A result stores every evaluation episode of every checkpoint (reset seed, success, length);
scores and aggregates are always recomputed from those raw outcomes (`task_score`,
`learning_curve`), never stored alone. Files are validated with pydantic (unknown keys rejected);
an unknown ``schema_version`` is refused; a malformed file raises `ResultError` naming the file.
Files are written atomically (temp file + ``os.replace``).

Layout: ``leaderboard/results/<profile>/<suite>/<method>/seed<k>.json`` for multi-task suites
(one run = method x seed) and ``.../<method>/<task>/seed<k>.json`` for per-task suites.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError, model_validator

from benchmark import paths
from benchmark import protocol as protocol_mod
from benchmark.files import write_atomic

SCHEMA_VERSION = 1
SUPPORTED_VERSIONS = (1,)

#: The default results root when this module was imported (`benchmark.paths.results_root`).
RESULTS_ROOT = paths.results_root()
#: The JSON Schema of `RunResult`, committed for outside submitters (regenerate: `json_schema`);
#: only in a checkout.
SCHEMA_FILE = paths.PACKAGE_PARENT / "leaderboard" / f"result-v{SCHEMA_VERSION}.schema.json"


class ResultError(ValueError):
    """A result file is malformed, of an unknown version, or inconsistent with its protocol."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class EpisodeRecord(_Strict):
    """One evaluation episode."""

    reset_seed: int
    success: bool
    length: int
    first_success: int | None = None


class TaskEval(_Strict):
    """The evaluation episodes of one task at one checkpoint."""

    task: str
    episodes: list[EpisodeRecord]


class CheckpointRecord(_Strict):
    """One checkpoint: its step, the training scalars averaged over its chunk, its evaluations."""

    step: int
    wall_time_s: float
    train: dict[str, float]
    evals: list[TaskEval]


class DatasetRef(_Strict):
    """A dataset the run read, with the view it was read through."""

    id: str
    sha256: str
    view: str


class RunResult(_Strict):
    """Everything about one run (method x task x seed x profile, or method x seed x profile)."""

    schema_version: Literal[1]
    suite: str
    profile: str
    method: str
    method_target: str
    task: str | None
    seed: int
    config: dict[str, Any]
    config_hash: str
    protocol: dict[str, Any]
    protocol_hash: str
    datasets: list[DatasetRef]
    code_version: str
    packages: dict[str, str]
    hardware: dict[str, Any]
    torch_threads: int
    wall_time_s: float
    started_at: str
    finished_at: str
    checkpoints: list[CheckpointRecord]

    @model_validator(mode="after")
    def _consistent(self) -> RunResult:
        if self.profile not in protocol_mod.PROFILES:
            raise ValueError(f"unknown profile {self.profile!r}")
        p = self.protocol
        steps = [c.step for c in self.checkpoints]
        if steps != list(range(p["checkpoint_every"], p["train_steps"] + 1, p["checkpoint_every"])):
            raise ValueError(f"checkpoint steps {steps} do not match the protocol")
        tasks = list(p["tasks"]) if p["multitask"] else [self.task]
        seeds = list(range(protocol_mod.EVAL_SEED_BASE, protocol_mod.EVAL_SEED_BASE
                           + p["eval_episodes"]))
        for c in self.checkpoints:
            if [e.task for e in c.evals] != tasks:
                got = [e.task for e in c.evals]
                raise ValueError(f"checkpoint {c.step}: tasks {got} != protocol's {tasks}")
            for e in c.evals:
                if [x.reset_seed for x in e.episodes] != seeds:
                    raise ValueError(f"checkpoint {c.step} task {e.task}: reset seeds differ "
                                     "from the protocol's evaluation seeds")
        return self


def json_schema() -> str:
    """The JSON Schema (draft 2020-12) of a result file, as committed in `SCHEMA_FILE`.

    It checks structure only; the cross-field checks (checkpoint steps and reset seeds against
    the protocol) live in `RunResult` and run in `load_result`.
    """
    schema = RunResult.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["$id"] = f"rewardless/result-v{SCHEMA_VERSION}"
    return json.dumps(schema, indent=1, sort_keys=True) + "\n"


def result_path(root: Path, profile: str, suite: str, method: str, task: str | None,
                seed: int) -> Path:
    """Where a run's result lives under `root` (see module docstring)."""
    base = Path(root) / profile / suite / method
    return (base / task if task else base) / f"seed{seed}.json"


def write_result(result: RunResult, path: Path) -> None:
    """Validate and atomically write `result` as indented JSON."""
    write_atomic(path, result.model_dump_json(indent=1) + "\n")


def parse_result(raw: Any, source: str = "<memory>") -> RunResult:
    """Validate a decoded JSON object; errors name `source`.

    Raises:
        ResultError: Not an object, unknown schema version, or schema violation.
    """
    if not isinstance(raw, dict):
        raise ResultError(f"{source}: a result must be a JSON object, got {type(raw).__name__}")
    version = raw.get("schema_version")
    if version not in SUPPORTED_VERSIONS:
        raise ResultError(
            f"{source}: schema_version {version!r} is not supported (this code reads "
            f"{list(SUPPORTED_VERSIONS)}); upgrade rewardless or regenerate the result"
        )
    try:
        return RunResult.model_validate(raw)
    except ValidationError as err:
        raise ResultError(f"{source}: invalid result:\n{err}") from None


def load_result(path: Path) -> RunResult:
    """Read and validate one result file.

    Raises:
        ResultError: The file is not valid JSON or not a valid result (message names the file).
    """
    try:
        raw = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ResultError(f"{path}: cannot read result: {err}") from None
    return parse_result(raw, str(path))


def iter_results(root: Path, profile: str) -> list[tuple[Path, RunResult]]:
    """Every result of `profile` under `root`, validated (the first bad file raises)."""
    base = Path(root) / profile
    return [(p, load_result(p)) for p in sorted(base.rglob("seed*.json"))]


def successes(result: RunResult, task: str, steps: tuple[int, ...] | None = None) -> np.ndarray:
    """(checkpoints, episodes) bool array of `task`'s raw outcomes, optionally only `steps`."""
    rows = []
    for c in result.checkpoints:
        if steps is not None and c.step not in steps:
            continue
        (ev,) = [e for e in c.evals if e.task == task]
        rows.append([x.success for x in ev.episodes])
    return np.asarray(rows, dtype=bool)


def scored_steps(result: RunResult) -> tuple[int, ...]:
    """The checkpoint steps the result's own protocol scores (the final few)."""
    p = result.protocol
    steps = range(p["checkpoint_every"], p["train_steps"] + 1, p["checkpoint_every"])
    return tuple(steps)[-p["scored_checkpoints"]:]


def task_score(result: RunResult, task: str) -> float:
    """Success rate of `task` over the scored checkpoints x evaluation episodes of one run."""
    return float(successes(result, task, scored_steps(result)).mean())


def learning_curve(result: RunResult, task: str) -> tuple[np.ndarray, np.ndarray]:
    """(steps, success rate per checkpoint) of `task`."""
    return (np.array([c.step for c in result.checkpoints]), successes(result, task).mean(axis=1))
