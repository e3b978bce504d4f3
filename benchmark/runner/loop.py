"""Execute one run: load the method's view, train in chunks, evaluate every checkpoint, record.

The loop is the benchmark's, not the method's. It is deterministic given the run's seed on one
machine with a fixed thread count, and resumable: after each checkpoint the agent's
``state_dict()`` (weights + optimizers), the runner's numpy generator, torch's and Python's RNG
states, the step and the evaluation records so far are written atomically; a restarted run
continues from there and produces the same result file as an uninterrupted one (except wall times).
"""

from __future__ import annotations

import datetime as dt
import hashlib
import importlib
import json
import os
import platform
import random
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from benchmark import paths
from benchmark import protocol as protocol_mod
from benchmark.agent import (
    AgentSpec,
    Method,
    config_hash,
    config_to_dict,
    load_method,
    run_config,
)
from benchmark.evaluate import evaluate_protocol, make_env
from benchmark.protocol import Protocol
from benchmark.results import (
    CheckpointRecord,
    DatasetRef,
    EpisodeRecord,
    RunResult,
    TaskEval,
    write_result,
)
from benchmark.runner.plan import RunSpec


def _loader(protocol: Protocol) -> tuple[Any, Any, Any]:
    """(load, views, module) named by the protocol's ``data_loader``."""
    module_name, _, fn = protocol.data_loader.partition(":")
    module = importlib.import_module(module_name)
    return getattr(module, fn), module.views, module


def _dataset_sha256(module: Any, dataset_id: str) -> str:
    """sha256 identifying the bytes of the dataset that was read.

    The sha256 of the canonical JSON of the cache manifest's ``[[path, sha256], ...]`` file list:
    it changes with any data byte and not with generation time or host (other manifest fields).
    """
    if hasattr(module, "sha256"):
        return str(module.sha256(dataset_id))
    candidates = [paths.datasets_root() / dataset_id / "manifest.json"]
    if hasattr(module, "dataset_dir"):
        candidates.insert(0, Path(module.dataset_dir(dataset_id)) / "manifest.json")
    for manifest in candidates:
        if manifest.exists():
            files = json.loads(manifest.read_text()).get("files", [])
            listing = sorted([f["path"], f["sha256"]] for f in files)
            return hashlib.sha256(json.dumps(listing).encode()).hexdigest()
    return "unknown"


def load_data(method: Method, protocol: Protocol, task: str | None) -> tuple[Any, Any, list]:
    """Load what the method's `DataRequest` grants: (transitions, success examples, refs)."""
    load, views, module = _loader(protocol)
    request = method.data
    if request.view == "unlabeled":
        view, name = views.unlabeled(), "unlabeled"
    elif request.view == "labeled_task" and task is not None:
        view, name = views.labeled(task), f"labeled({task})"
    elif request.view in ("labeled", "labeled_task"):
        view, name = views.labeled(), "labeled"
    else:
        view, name = views.oracle(), "oracle"
    data = load(protocol.dataset_id, view=view, images=protocol.images)
    refs = [DatasetRef(id=protocol.dataset_id, sha256=_dataset_sha256(module, protocol.dataset_id),
                       view=name)]
    examples = None
    if request.success_examples:
        se_id = protocol.success_examples_id or protocol.dataset_id
        tasks = [task] if task is not None else list(protocol.tasks)
        examples = {t: load(se_id, view=views.success_examples(t), images=protocol.images)
                    for t in tasks}
        refs.append(DatasetRef(id=se_id, sha256=_dataset_sha256(module, se_id),
                               view=f"success_examples({','.join(tasks)})"))
    return data, examples, refs


def _code_version() -> str:
    try:
        from benchmark import provenance

        return provenance.code_version()
    except ImportError:
        try:
            out = subprocess.run(["git", "describe", "--always", "--dirty=+dirty"],
                                 cwd=paths.PACKAGE_PARENT, capture_output=True, text=True,
                                 timeout=10, check=True)
            return out.stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return "unknown"


def _packages() -> dict[str, str]:
    try:
        from benchmark import provenance

        return dict(provenance.package_versions())
    except ImportError:
        import importlib.metadata as md

        return {n: md.version(n) for n in ("numpy", "torch", "gymnasium")}


def _hardware() -> dict[str, Any]:
    try:
        from benchmark import provenance

        return dict(provenance.hardware())
    except ImportError:
        return {"cores": os.cpu_count() or 0, "platform": platform.platform()}


def _save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    torch.save(state, tmp)
    os.replace(tmp, path)


def _seed_all(seed: int) -> np.random.Generator:
    random.seed(seed)
    torch.manual_seed(seed)
    return np.random.default_rng(np.random.SeedSequence([seed, 0x5EED]))


def run(spec: RunSpec, results_root: Path, work_root: Path | None = None,
        threads: int | None = None) -> Path:
    """Train and evaluate one run, resuming from its checkpoint if one exists.

    Args:
        spec: The run.
        results_root: Root of ``<profile>/<suite>/<method>/...`` result files.
        work_root: Root of resumable checkpoints (default `benchmark.paths.runs_root`).
        threads: torch intra-op threads for this run (None: leave torch's setting).

    Returns:
        The path of the written result file.
    """
    if threads is not None:
        torch.set_num_threads(threads)
    work_root = paths.runs_root(work_root)
    out_path = spec.result_path(results_root)
    ckpt_path = spec.result_path(work_root).with_suffix(".pt")
    protocol = protocol_mod.get(spec.suite, spec.profile)
    method = load_method(spec.target)
    config = run_config(method, spec.suite, spec.profile)
    data, examples, refs = load_data(method, protocol, spec.task)
    env = make_env(protocol, spec.task)
    tasks = list(protocol.tasks) if protocol.multitask else [spec.task]

    rng = _seed_all(spec.seed)
    env.action_space.seed(spec.seed)
    agent = method(config, AgentSpec(
        suite=spec.suite, tasks=protocol.tasks, task=spec.task,
        observation_space=env.observation_space, action_space=env.action_space,
        data=data, success_examples=examples, seed=spec.seed,
    ))
    step, records, elapsed = 0, [], 0.0
    started = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
    state = torch.load(ckpt_path, weights_only=False) if ckpt_path.exists() else None
    if state is not None and (state.get("protocol_hash"), state.get("config_hash")) != (
            protocol.hash, config_hash(config)):
        state = None  # made under another protocol or config: start over, never mix
    if state is not None:
        agent.load_state_dict(state["agent"])
        rng.bit_generator.state = state["np_rng"]
        torch.set_rng_state(state["torch_rng"])
        random.setstate(state["py_random"])
        step, elapsed, started = state["step"], state["wall_time_s"], state["started_at"]
        records = [CheckpointRecord.model_validate(r) for r in state["records"]]

    t0 = time.perf_counter() - elapsed
    for target in protocol.checkpoint_steps:
        if target <= step:
            continue
        sums: dict[str, float] = {}
        for _ in range(target - step):
            for k, v in agent.update(agent.sample(rng)).items():
                sums[k] = sums.get(k, 0.0) + float(v)
        info = {k: v / (target - step) for k, v in sums.items()}
        step = target
        outcomes = evaluate_protocol(agent.act, env, protocol, tasks)
        records.append(CheckpointRecord(
            step=step, wall_time_s=round(time.perf_counter() - t0, 3),
            train={k: float(v) for k, v in info.items()},
            evals=[TaskEval(task=t, episodes=[EpisodeRecord(**vars(o)) for o in outcomes[t]])
                   for t in tasks],
        ))
        _save_checkpoint(ckpt_path, {
            "run": spec.key, "protocol_hash": protocol.hash, "config_hash": config_hash(config),
            "step": step, "agent": agent.state_dict(),
            "np_rng": rng.bit_generator.state, "torch_rng": torch.get_rng_state(),
            "py_random": random.getstate(), "records": [r.model_dump() for r in records],
            "wall_time_s": time.perf_counter() - t0, "started_at": started,
        })
    env.close()

    result = RunResult(
        schema_version=1, suite=spec.suite, profile=spec.profile, method=spec.method,
        method_target=spec.target, task=spec.task, seed=spec.seed,
        config=config_to_dict(config), config_hash=config_hash(config),
        protocol=protocol.to_dict(), protocol_hash=protocol.hash, datasets=refs,
        code_version=_code_version(), packages=_packages(), hardware=_hardware(),
        torch_threads=torch.get_num_threads(), wall_time_s=round(time.perf_counter() - t0, 3),
        started_at=started, finished_at=dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        checkpoints=records,
    )
    write_result(result, out_path)
    ckpt_path.unlink(missing_ok=True)
    return out_path
