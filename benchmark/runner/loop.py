"""Execute one run: load the method's view, train in chunks, evaluate every checkpoint, record.

The loop is the benchmark's, not the method's. It is deterministic given the run's seed on one
machine with a fixed thread count, and resumable: after each checkpoint the agent's
``state_dict()`` (weights + optimizers), the runner's numpy generator, torch's and Python's RNG
states, the step and the evaluation records so far are written atomically; a restarted run
continues from there and produces the same result file as an uninterrupted one (except wall times).
"""

from __future__ import annotations

import datetime as dt
import math
import random
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from benchmark import configs, numerics, paths, provenance
from benchmark import protocol as protocol_mod
from benchmark.agent import (
    AgentSpec,
    Method,
    config_hash,
    config_to_dict,
    load_method,
    run_config,
)
from benchmark.data import dataset_dir, load, views
from benchmark.data.manifest import MANIFEST_NAME, read_manifest
from benchmark.evaluate import evaluate_protocol, make_env
from benchmark.processes import keep_freed_memory
from benchmark.protocol import Protocol
from benchmark.results import (
    CheckpointRecord,
    DatasetRef,
    EpisodeRecord,
    RunResult,
    TaskEval,
    move_to_history,
    write_result,
)
from benchmark.runner import checkpoints
from benchmark.runner.plan import RunSpec


def load_data(method: Method, protocol: Protocol, task: str | None) -> tuple[Any, Any, list]:
    """Load what the method's `DataRequest` grants: (transitions, success examples, refs)."""
    request = method.data
    view = views.for_run(request.view, task)
    # The name results record (kept as first written: "labeled(door-open)", not "labeled:...").
    name = f"labeled({view.task})" if isinstance(view, views.Labeled) and view.task else str(view)
    data = load(protocol.dataset_id, view=view, images=protocol.images)
    refs = [DatasetRef(id=protocol.dataset_id, sha256=_content_id(protocol.dataset_id), view=name)]
    examples = None
    if request.success_examples:
        se_id = protocol.success_examples_id or protocol.dataset_id
        tasks = [task] if task is not None else list(protocol.tasks)
        examples = {t: load(se_id, view=views.success_examples(t), images=protocol.images)
                    for t in tasks}
        refs.append(DatasetRef(id=se_id, sha256=_content_id(se_id),
                               view=f"success_examples({','.join(tasks)})"))
    return data, examples, refs


def _content_id(dataset_id: str) -> str:
    """The content id of the cached dataset that `load` just verified and read."""
    return read_manifest(dataset_dir(dataset_id) / MANIFEST_NAME).content_id


def _seed_all(seed: int) -> np.random.Generator:
    random.seed(seed)
    torch.manual_seed(seed)
    return np.random.default_rng(np.random.SeedSequence([seed, 0x5EED]))


#: Folder under the runs root that keeps every finished run's final agent (`final_agent_path`).
FINAL = "final"


def final_agent_path(spec: RunSpec, work_root: Path | None = None) -> Path:
    """Where a finished run keeps its final agent (weights at the last checkpoint).

    A shared training (``covers``) keeps one agent per seed whatever tasks it covered: its
    training does not depend on them.
    """
    own = replace(spec, task=None, covers=()) if spec.covers else spec
    return own.result_path(paths.runs_root(work_root) / FINAL).with_suffix(".pt")


@dataclass
class Setup:
    """What a run trains and evaluates with (`setup`).

    Attributes:
        protocol: The run's protocol.
        method: The method.
        config: Its config at this suite and profile.
        refs: The datasets it reads, as results record them.
        env: The evaluation env.
        tasks: The tasks it is evaluated on.
        fresh: A new (generator, agent) pair, seeded by the run's seed.
    """

    protocol: Protocol
    method: Method
    config: Any
    refs: list
    env: Any
    tasks: list[str]
    fresh: Callable[[], tuple[np.random.Generator, Any]]


class Trainer:
    """One run's agent and RNGs at a step: the one training loop of the suite.

    The runner (`run`), the curve tool (experiments/diagnostics/curve.py) and the screens built
    on it
    all train through it: ``train_to(step)`` calls ``agent.update(agent.sample(rng))`` until the
    agent has made `step` updates and returns the mean of each logged scalar since the last
    call; ``evaluate()`` is the protocol's evaluation (`benchmark.evaluate.evaluate_protocol`);
    ``state()`` / ``restore(state)`` are everything a resume needs (the agent's state dict, the
    numpy, torch and Python RNGs, the step), saved by each caller in its own checkpoint.
    """

    def __init__(self, setup: Setup) -> None:
        self.setup = setup
        self.restart()

    def restart(self) -> None:
        """A fresh agent and RNGs, seeded by the run's seed, at step 0."""
        self.rng, self.agent = self.setup.fresh()
        self.step = 0

    def train_to(self, target: int) -> dict[str, float]:
        """Update until `target` updates are done; the mean of each scalar over these updates."""
        n = target - self.step
        if n <= 0:
            return {}
        sums: dict[str, float] = {}
        for _ in range(n):
            for k, v in self.agent.update(self.agent.sample(self.rng)).items():
                sums[k] = sums.get(k, 0.0) + float(v)
        self.step = target
        return {k: v / n for k, v in sums.items()}

    def evaluate(self) -> dict[str, list]:
        """The protocol's evaluation of the agent now: task -> episode outcomes."""
        s = self.setup
        return evaluate_protocol(self.agent.act, s.env, s.protocol, s.tasks)

    def state(self) -> dict[str, Any]:
        """What resuming needs: the step, the agent's state dict and the three RNGs' states."""
        return {"step": self.step, "agent": self.agent.state_dict(),
                "np_rng": self.rng.bit_generator.state, "torch_rng": torch.get_rng_state(),
                "py_random": random.getstate()}

    def restore(self, state: Mapping[str, Any]) -> None:
        """Continue from what `state` returned (raises what the agent's loader raises)."""
        self.agent.load_state_dict(state["agent"])
        self.rng.bit_generator.state = state["np_rng"]
        torch.set_rng_state(state["torch_rng"])
        random.setstate(state["py_random"])
        self.step = int(state["step"])


def _report(key: str, step: int, steps: int, seconds: float, outcomes: dict) -> None:
    """One line a checkpoint on stderr: a run of hours shows where it is, in a log too."""
    scores = ", ".join(f"{t} {sum(o.success for o in eps)}/{len(eps)}"
                       for t, eps in outcomes.items())
    print(f"{key}: {step:,}/{steps:,} updates, {seconds / 60:.1f} min; {scores}",
          file=sys.stderr, flush=True)


def setup(spec: RunSpec, render_mode: str | None = None,
          overrides: Mapping[str, Any] | None = None, device: str = "cpu") -> Setup:
    """Load the run's data and env and say how to build its agent (`run`, `benchmark.filmstrip`).

    `overrides` (nested field -> value, checked as an override file's are) change the run's
    config on top of its suite and profile file: for diagnostics that train outside the protocol
    (a sweep of one setting), never for a result. `device`: the torch device the agent is asked
    to train on (`AgentSpec.device`; checked by `provenance.check_device`).
    """
    provenance.check_device(device)
    protocol = protocol_mod.get(spec.suite, spec.profile)
    method = load_method(spec.target)
    config = run_config(method, spec.suite, spec.profile)
    if overrides:
        config = configs.build(type(config), (configs.to_dict(config), f"{spec.key} config"),
                               (overrides, "overrides"))
    # A shared training (spec.covers, `benchmark.runner.plan.share_training`) is told no task:
    # the method is task-agnostic, and its one agent is evaluated on every covered task.
    agent_task = None if spec.covers else spec.task
    data, examples, refs = load_data(method, protocol, agent_task)
    env = make_env(protocol, spec.task, render_mode)
    tasks = list(spec.covers) or (list(protocol.tasks) if protocol.multitask else [spec.task])

    def fresh() -> tuple[np.random.Generator, Any]:
        rng = _seed_all(spec.seed)
        env.action_space.seed(spec.seed)
        return rng, method(config, AgentSpec(
            suite=spec.suite, tasks=protocol.tasks, task=agent_task,
            observation_space=env.observation_space, action_space=env.action_space,
            data=data, success_examples=examples, seed=spec.seed, device=device,
        ))

    return Setup(protocol, method, config, refs, env, tasks, fresh)


def run(spec: RunSpec, results_root: Path, work_root: Path | None = None,
        threads: int | None = None, device: str = "cpu") -> Path:
    """Train and evaluate one run, resuming from its checkpoint if one exists.

    Args:
        spec: The run.
        results_root: Root of ``<profile>/<suite>/<method>/...`` result files.
        work_root: Root of resumable checkpoints (default `benchmark.paths.runs_root`); the
            final agent of a finished run stays under its ``final/`` (`final_agent_path`).
        threads: torch intra-op threads for this run (None: leave torch's setting).
        device: torch device the agent trains on (``cpu``, ``cuda``, ``cuda:1``); the result's
            ``hardware`` names it. On CUDA the same seed need not give the same bytes.

    Returns:
        The path of the written result file.
    """
    keep_freed_memory()  # large activation buffers are reused, not faulted in every update
    if threads is not None:
        torch.set_num_threads(threads)
    out_path = spec.result_path(results_root)
    ckpt_path = spec.result_path(paths.runs_root(work_root)).with_suffix(".pt")
    s = setup(spec, device=device)
    protocol, method, config, refs, env, tasks = (
        s.protocol, s.method, s.config, s.refs, s.env, s.tasks)

    trainer = Trainer(s)
    records: list[CheckpointRecord] = []
    elapsed = 0.0
    started = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
    here = numerics.of_run(config_to_dict(config), device)
    state = checkpoints.read(ckpt_path)
    if state is not None and (state.get("protocol_hash"), state.get("config_hash"),
                              state.get("covers", [])) != (
            protocol.hash, config_hash(config), list(spec.covers)):
        state = None  # made under another protocol, config or task set: start over, never mix
    if state is not None and state.get("numerics") is None:
        checkpoints.set_aside(ckpt_path, "does not record the numerics it was made with")
        state = None
    if state is not None:  # the same run, but never continued with other arithmetic
        numerics.check_resume(str(ckpt_path), state["numerics"], here)
    if state is not None:
        try:
            trainer.restore(state)
            elapsed, started = state["wall_time_s"], state["started_at"]
            records = [CheckpointRecord.model_validate(r) for r in state["records"]]
        except Exception as err:  # a checkpoint this code cannot restore: keep it, start over
            checkpoints.set_aside(ckpt_path, f"cannot be restored ({type(err).__name__}: {err})")
            trainer.restart()
            records, elapsed = [], 0.0

    t0 = time.perf_counter() - elapsed
    for target in protocol.checkpoint_steps:
        if target <= trainer.step:
            continue
        info = trainer.train_to(target)
        outcomes = trainer.evaluate()
        records.append(CheckpointRecord(
            step=target, wall_time_s=round(time.perf_counter() - t0, 3),
            train={k: (float(v) if math.isfinite(v) else None) for k, v in info.items()},
            evals=[TaskEval(task=t, episodes=[EpisodeRecord(**vars(o)) for o in outcomes[t]])
                   for t in tasks],
        ))
        _report(spec.key, target, protocol.train_steps, time.perf_counter() - t0, outcomes)
        checkpoints.save(ckpt_path, {
            "run": spec.key, "protocol_hash": protocol.hash, "config_hash": config_hash(config),
            "covers": list(spec.covers), "numerics": here, **trainer.state(),
            "records": [r.model_dump() for r in records],
            "wall_time_s": time.perf_counter() - t0, "started_at": started,
        })
    step, agent = trainer.step, trainer.agent
    env.close()

    common = dict(
        schema_version=1, suite=spec.suite, profile=spec.profile, method=spec.method,
        method_target=spec.target, method_source=method.source_hash, seed=spec.seed,
        config=config_to_dict(config), config_hash=config_hash(config),
        protocol=protocol.to_dict(), protocol_hash=protocol.hash, datasets=refs,
        code_version=provenance.code_version(), packages=dict(provenance.package_versions()),
        hardware=dict(provenance.hardware(device)),
        torch_threads=torch.get_num_threads(), numerics=here,
        wall_time_s=round(time.perf_counter() - t0, 3),
        started_at=started, finished_at=dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
    )
    if not spec.covers:
        written = [(out_path, RunResult(**common, task=spec.task, checkpoints=records))]
    else:  # one file per covered task, each with its own task's evaluations
        written = [(replace(spec, task=t, covers=()).result_path(results_root), RunResult(
            **common, task=t, trained_with=list(spec.covers),
            checkpoints=[r.model_copy(update={"evals": [e for e in r.evals if e.task == t]})
                         for r in records])) for t in spec.covers]
    # The final agent before the results: a run killed in between is resumed (its checkpoint
    # is kept until the results are written), never left done without its agent.
    checkpoints.save(final_agent_path(spec, work_root), {
        "run": spec.key, "protocol_hash": protocol.hash, "config_hash": config_hash(config),
        "covers": list(spec.covers), "step": step, "agent": agent.state_dict()})
    for path, result in written:
        if path.exists():  # a rerun keeps what it replaces (the CLI refuses without --force)
            move_to_history(path, results_root, "replaced by a rerun")
        write_result(result, path)
    ckpt_path.unlink(missing_ok=True)
    return out_path
