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
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError, model_validator

from benchmark import envs, numerics, paths
from benchmark import protocol as protocol_mod
from benchmark.configs import to_dict as config_to_dict
from benchmark.errors import RewardlessError
from benchmark.files import UnreadableFile, read_json, write_atomic

SCHEMA_VERSION = 1
SUPPORTED_VERSIONS = (1,)

#: The default results root when this module was imported (`benchmark.paths.results_root`).
RESULTS_ROOT = paths.results_root()
#: The JSON Schema of `RunResult`, committed for outside submitters (regenerate: `json_schema`);
#: only in a checkout.
SCHEMA_FILE = paths.PACKAGE_PARENT / "leaderboard" / f"result-v{SCHEMA_VERSION}.schema.json"


class ResultError(RewardlessError, ValueError):
    """A result file is malformed, of an unknown version, or inconsistent with its protocol."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class EpisodeRecord(_Strict):
    """One evaluation episode (strict types: ``success`` is a JSON boolean, not 1 or "yes")."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    reset_seed: int
    success: bool
    length: int
    first_success: int | None = None

    @model_validator(mode="after")
    def _consistent(self) -> EpisodeRecord:
        if self.length < 0:
            raise ValueError(f"episode length {self.length} < 0")
        if self.success != (self.first_success is not None):
            raise ValueError("success must be true exactly when first_success is set")
        if self.first_success is not None and not 0 <= self.first_success < self.length:
            raise ValueError(f"first_success {self.first_success} outside the episode's "
                             f"{self.length} steps")
        return self


class TaskEval(_Strict):
    """The evaluation episodes of one task at one checkpoint."""

    task: str
    episodes: list[EpisodeRecord]


class CheckpointRecord(_Strict):
    """One checkpoint: its step, the training scalars averaged over its chunk, its evaluations.

    A training scalar whose average is not finite (NaN or inf: the run diverged) is recorded as
    None (JSON null), so a diverged run is a result that reads back and scores what it scored.
    """

    step: int
    wall_time_s: float
    train: dict[str, float | None]
    evals: list[TaskEval]

    @property
    def diverged(self) -> bool:
        """Whether some training scalar of this checkpoint's chunk was not finite."""
        return any(v is None for v in self.train.values())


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
    method_source: str | None = None
    """sha256 of an outside method's source (`benchmark.agent.Method.source_hash`); None for the
    suite's own methods, whose code ``code_version`` names."""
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
    numerics: dict[str, str] | None = None
    """What the run's arithmetic was (`benchmark.numerics.of_run`: matmul dtype, float32 matmul
    precision, torch, CPU kernel flags); None in results made before 2026-12-25, whose dtype
    `benchmark.numerics.effective_config` reads from their config and training scalars."""
    wall_time_s: float
    started_at: str
    finished_at: str
    checkpoints: list[CheckpointRecord]
    trained_with: list[str] | None = None
    """The tasks one training served (a task-agnostic method in a per-task suite,
    `benchmark.runner.plan.share_training`): each of their result files holds the same agent's
    evaluations on its own task. None: this run was trained for this file alone."""

    @property
    def diverged_at(self) -> int | None:
        """The first checkpoint step whose training scalars were not finite, or None."""
        return next((c.step for c in self.checkpoints if c.diverged), None)

    @model_validator(mode="after")
    def _consistent(self) -> RunResult:
        if self.profile not in protocol_mod.PROFILES:
            raise ValueError(f"unknown profile {self.profile!r}")
        p = self.protocol
        steps = [c.step for c in self.checkpoints]
        if steps != list(range(p["checkpoint_every"], p["train_steps"] + 1, p["checkpoint_every"])):
            raise ValueError(f"checkpoint steps {steps} do not match the protocol")
        if self.trained_with is not None and (p["multitask"] or self.task not in self.trained_with):
            raise ValueError(f"trained_with {self.trained_with} needs a per-task run of one of "
                             f"those tasks (task {self.task!r})")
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
        raw = read_json(Path(path), "result")
    except UnreadableFile as err:  # names the file already
        raise ResultError(f"{path}: cannot read result: {str(err).removeprefix(f'{path}: ')}"
                          ) from None
    except OSError as err:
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


@dataclass(frozen=True)
class Problem:
    """Why a result file is not a valid, current result.

    Attributes:
        code: ``unreadable`` | ``schema`` | ``name`` | ``path`` | ``protocol`` | ``config`` |
            ``dataset`` (the file is wrong), or ``stale`` (valid, but made under another protocol
            or config than the current one: rerun it).
        message: What is wrong, for a person.
    """

    code: str
    message: str

    def __str__(self) -> str:
        return f"{self.code}: {self.message}"


def check(result: RunResult, path: Path | None = None) -> list[Problem]:
    """Every reason `result` (read from `path`) is not a valid, current result; [] when it is.

    The one answer to "is this result valid and current?": the plan's "done?", the tables and
    submissions all ask it. Checked: the method name's alphabet and owner (a registered name
    belongs to its registered factory), the path against the content (profile, suite, method,
    task, seed), the suite, profile, seed and task against the current protocol, the recorded
    protocol and config against their recorded hashes, the datasets against the protocol's
    dataset ids, and finally whether the protocol and the method's config are still the current
    ones (``stale``).
    """
    from benchmark.agent import NAME_PATTERN, hash_config_dict, load_method, methods, run_config

    problems: list[Problem] = []
    r = result
    if not NAME_PATTERN.match(r.method):
        problems.append(Problem("name", f"method name {r.method!r} is not of the form "
                                        f"{NAME_PATTERN.pattern}"))
        return problems  # nothing else can be trusted to name a path or a table row
    owner = methods().get(r.method)
    if owner is not None and owner != r.method_target:
        problems.append(Problem("name", f"{r.method!r} is the installed method {owner}, but this "
                                        f"result was made by {r.method_target}"))
    if path is not None:
        want = result_path(Path(), r.profile, r.suite, r.method, r.task, r.seed).parts
        got = Path(path).parts[-len(want):]
        if got != want:
            problems.append(Problem("path", f"content says {'/'.join(want)}, the file is at "
                                            f"{'/'.join(got)}"))
    if protocol_mod.protocol_hash(r.protocol) != r.protocol_hash:
        problems.append(Problem("protocol", "the recorded protocol does not hash to the "
                                            "recorded protocol_hash"))
    if hash_config_dict(r.config) != r.config_hash:
        problems.append(Problem("config", "the recorded config does not hash to the recorded "
                                          "config_hash"))
    try:
        current = protocol_mod.get(r.suite, r.profile)
    except KeyError as err:
        problems.append(Problem("protocol", str(err.args[0])))
        return problems
    p = r.protocol
    if (p.get("suite"), p.get("profile")) != (r.suite, r.profile):
        problems.append(Problem("protocol", f"recorded protocol is {p.get('suite')}/"
                                            f"{p.get('profile')}, result says {r.suite}/"
                                            f"{r.profile}"))
    if r.seed not in current.seeds:
        problems.append(Problem("protocol", f"seed {r.seed} is not a seed of the protocol "
                                            f"{current.seeds}"))
    if current.multitask and r.task is not None:
        problems.append(Problem("protocol", f"{r.suite} trains one agent for every task, but "
                                            f"the result names task {r.task!r}"))
    if not current.multitask and r.task not in current.tasks:
        problems.append(Problem("protocol", f"task {r.task!r} is not a task of {r.suite} "
                                            f"{current.tasks}"))
    steps = envs.get(current.domain).episode_steps
    long = sorted({e.length for c in r.checkpoints for t in c.evals for e in t.episodes
                   if e.length > steps})
    if long:
        problems.append(Problem("protocol", f"episode lengths {long} exceed the {steps} steps of "
                                            f"a {current.domain} episode"))
    allowed = {p.get("dataset_id"), p.get("success_examples_id") or p.get("dataset_id")}
    for d in r.datasets:
        if d.id not in allowed:
            problems.append(Problem("dataset", f"dataset {d.id!r} is not one of the protocol's "
                                               f"{sorted(x for x in allowed if x)}"))
        if not _SHA256.match(d.sha256):
            problems.append(Problem("dataset", f"dataset {d.id!r}: content id {d.sha256!r} is "
                                               "not a sha256"))
    if r.numerics is not None:
        dtype = numerics.dtype_of(r.config)
        if r.numerics.get("matmul_dtype") != dtype:
            problems.append(Problem("numerics", f"records matmul dtype "
                                                f"{r.numerics.get('matmul_dtype')!r}, its config "
                                                f"says {dtype!r}"))
    if problems:
        return problems
    if r.protocol_hash != current.hash:
        problems.append(Problem("stale", f"made under protocol {r.protocol_hash}, the current "
                                         f"one is {current.hash}"))
    try:
        method = load_method(r.method if owner is not None else r.method_target)
    except ValueError:
        method = None  # an outside method not importable here: its recorded config stands
    if method is not None:
        now = hash_config_dict(config_to_dict(run_config(method, r.suite, r.profile)))
        try:  # a retired "auto" dtype counts as what the run's records show it ran
            made = r.config_hash if "auto" not in numerics.matmul_dtypes(r.config) else (
                hash_config_dict(numerics.effective_config(
                    r.config, ((c.step, c.train) for c in r.checkpoints))))
        except numerics.NumericsError as err:
            problems.append(Problem("stale", str(err)))
        else:
            if now != made:
                problems.append(Problem("stale", f"made with config {r.config_hash}, the "
                                                 f"method's current config is {now}"))
        source = method.source_hash
        if r.method_source is not None and source != r.method_source:
            problems.append(Problem("stale", f"made by method source {r.method_source[:12]}, "
                                             f"the method's source is now "
                                             f"{(source or 'unhashed')[:12]}"))
    return problems


#: Folder under a results root where superseded result files are kept (never scored).
HISTORY = "history"


def move_to_history(path: Path, results_root: Path, why: str = "") -> Path:
    """Move the result file `path` (under `results_root`) into ``<results_root>/history/``.

    A result is never overwritten or deleted by a rerun: the old file keeps its place in the
    layout under ``history/`` with the first 12 hex digits of its sha256 in its name
    (``history/cpu/doordrawer/uds/seed0.3f2a9c1b7d4e.json``), so a run's earlier results sit
    side by side and the same bytes always get the same name. The tables do not score the history
    (they read ``<root>/<profile>/...`` only). Returns the new path; says where it went on stderr.
    """
    import hashlib
    import sys

    path, root = Path(path), Path(results_root)
    rel = path.resolve().relative_to(root.resolve())
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:12]
    dest = root / HISTORY / rel.parent / f"{path.stem}.{digest}{path.suffix}"
    dest.parent.mkdir(parents=True, exist_ok=True)
    path.replace(dest)
    print(f"{path}: kept as {dest}" + (f" ({why})" if why else ""), file=sys.stderr)
    return dest


def check_file(path: Path) -> tuple[RunResult | None, list[Problem]]:
    """Read `path` and `check` it: (the result or None when unreadable, its problems)."""
    try:
        result = load_result(path)
    except ResultError as err:
        return None, [Problem("unreadable" if "cannot read" in str(err) else "schema", str(err))]
    return result, check(result, path)


_SHA256 = re.compile(r"^[0-9a-f]{64}$")
