"""Verified submissions (issue 47): each submitted agent's final evaluation, run again here.

A result file records what its run scored; read alone it proves only that it is well formed
and current (`benchmark.results.check`): numbers can be typed in. A bundle may also carry, for
each run, its final agent and its method's source::

    my-bundle/
      submission.toml, <profile>/<suite>/<method>/[<task>/]seed<k>.json   # as `submission`
      agents/final/<profile>/<suite>/<method>/[<task>/]seed<k>.pt         # the runner's final agent
      source/<package>/...                                                # the method's package

(`pack` copies both in from a checkout's runs). `verify` then takes each result file, in a
fresh process of its own (`benchmark.processes.FreshProcesses`: a hostile agent cannot reach
the verifier or the next file), and

1. imports the method from ``source/`` and checks that its sha256 is the result's
   ``method_source`` (the code that trained is the code that acts);
2. checks that the agent was saved under the result's protocol and config hashes;
3. re-runs the protocol's evaluation of the final checkpoint (`benchmark.evaluate.evaluate`, the
   protocol's fixed reset seeds) and compares every episode - reset seed, success, first
   successful step - with the one the result records.

Each file is ``verified``, ``failed`` (and why) or ``unverified`` (no agent in the bundle); the
outcomes go to ``verification.json`` in the bundle, which the site shows beside the rows.

What verification proves: the submitted agent, acting through the submitted code, scores what
the result says on the final checkpoint's episodes, on this machine. What it cannot: that the
agent was trained as claimed (from the declared data view only, for the stated steps), or the
earlier checkpoints; deterministic rollouts on another CPU may also differ (a ``failed`` then
names the first episode that does). Running it executes the submission's code: do it in a
sandbox (a container without network or secrets).
"""

from __future__ import annotations

import json
import shutil
import sys
from dataclasses import replace
from pathlib import Path

from benchmark.files import write_atomic
from benchmark.submission import FAILED, UNVERIFIED, VERIFICATION_FILE, VERIFIED

AGENTS = "agents"
SOURCE = "source"


def _spec_of(result):  # noqa: ANN001, ANN202 - a RunResult -> its RunSpec
    from benchmark.runner.plan import RunSpec

    shared = tuple(result.trained_with or ())
    return RunSpec(result.profile, result.suite, result.method, None if shared else result.task,
                   result.seed, result.method_target, covers=shared)


def agent_file(bundle: Path, result) -> Path:  # noqa: ANN001 - a RunResult
    """Where a bundle keeps the final agent of `result`'s run (one for a shared training)."""
    from benchmark.runner.loop import final_agent_path

    return final_agent_path(_spec_of(result), Path(bundle) / AGENTS)


def pack(bundle: Path, work_root: Path | None = None) -> list[Path]:
    """Copy into `bundle` the final agents of its results' runs and its method's source.

    The agents come from the runs root (`benchmark.runner.loop.final_agent_path`), where
    `rewardless run` keeps them; the source is the top-level package of each result's
    ``method_target``, as `benchmark.agent.Method.source_hash` hashes it.

    Raises:
        FileNotFoundError: A run's final agent is not in the runs root (made elsewhere).
    """
    from benchmark.agent import load_method
    from benchmark.results import load_result
    from benchmark.runner.loop import final_agent_path
    from benchmark.submission import result_files

    bundle = Path(bundle)
    written: list[Path] = []
    sources: dict[str, tuple[str, bool, list[tuple[str, Path]]]] = {}
    for path in result_files(bundle):
        result = load_result(path)
        kept = final_agent_path(_spec_of(result), work_root)
        if not kept.is_file():
            raise FileNotFoundError(f"{kept}: no final agent of {path.relative_to(bundle)} in "
                                    "the runs root (rerun it here, or verify without agents)")
        dest = agent_file(bundle, result)
        if not dest.exists():
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(kept, dest)
            written.append(dest)
        source = load_method(result.method_target).source_files()  # what source_hash hashed
        if source is not None:
            sources[source[0]] = source
    for top, package, files in sources.values():
        for rel, f in files:
            dest = bundle / SOURCE / (f"{top}/{rel}" if package else rel)
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(f, dest)
            written.append(dest)
    return written


def replay(result_path: str, agent_path: str, source: str | None) -> str | None:
    """In a fresh process: None when the agent replays the result's final evaluation, else why."""
    from benchmark.agent import config_hash, load_method
    from benchmark.evaluate import evaluate
    from benchmark.results import load_result
    from benchmark.runner import checkpoints
    from benchmark.runner.loop import setup

    if source is not None:
        sys.path.insert(0, source)
    result = load_result(Path(result_path))
    method = load_method(result.method_target)
    if method.source_hash != result.method_source:
        return (f"the method's source hashes to {str(method.source_hash)[:12]}, the result "
                f"records {str(result.method_source)[:12]}: not the code that trained")
    try:
        state = checkpoints.load(Path(agent_path))
    except checkpoints.CheckpointError as err:
        return f"{Path(agent_path).name}: {err}"
    spec = _spec_of(result)
    s = setup(replace(spec, covers=()) if spec.covers else spec)
    try:
        if (state.get("protocol_hash"), state.get("config_hash")) != (
                result.protocol_hash, result.config_hash) or result.config_hash != config_hash(
                s.config):
            return "the agent was saved under another protocol or config than the result's"
        _, agent = s.fresh()
        agent.load_state_dict(state["agent"])
        last = result.checkpoints[-1]
        for ev in last.evals:
            outcomes = evaluate(agent.act, s.env, ev.task, s.protocol.eval_seeds,
                                s.protocol.success_metric)
            for recorded, got in zip(ev.episodes, outcomes, strict=True):
                want = (recorded.reset_seed, recorded.success, recorded.first_success)
                have = (got.reset_seed, got.success, got.first_success)
                if want != have:
                    return (f"{ev.task}, reset seed {recorded.reset_seed}: the result records "
                            f"success={recorded.success} (first at {recorded.first_success}), "
                            f"the agent gives success={got.success} (first at "
                            f"{got.first_success})")
    finally:
        s.env.close()
    return None


def verify(bundle: Path, workers: int = 1) -> dict[str, dict[str, str]]:
    """Verify every result file of `bundle` (module docstring); write and return the outcomes.

    Returns:
        Result file (relative to the bundle) -> ``{"status": ..., "detail": ...}``.
    """
    from benchmark.processes import FreshProcesses
    from benchmark.provenance import code_version, hardware
    from benchmark.results import load_result
    from benchmark.submission import result_files

    bundle = Path(bundle)
    source = bundle / SOURCE
    todo: list[tuple[str, Path, Path]] = []
    outcomes: dict[str, dict[str, str]] = {}
    for path in result_files(bundle):
        rel = path.relative_to(bundle).as_posix()
        agent = agent_file(bundle, load_result(path))
        if not agent.is_file():
            outcomes[rel] = {"status": UNVERIFIED, "detail": "no final agent in the bundle"}
        else:
            todo.append((rel, path, agent))
    with FreshProcesses(workers) as procs:
        while todo or procs.running:
            while todo and procs.free:
                rel, path, agent = todo.pop(0)
                procs.start(rel, replay, str(path), str(agent),
                            str(source) if source.is_dir() else None)
            for done in procs.wait(timeout=1.0):
                if not done.ok:
                    outcomes[done.key] = {"status": FAILED, "detail": f"crashed: {done.error}"}
                elif done.value is None:
                    outcomes[done.key] = {"status": VERIFIED, "detail": "every final-evaluation "
                                          "episode replayed as recorded"}
                else:
                    outcomes[done.key] = {"status": FAILED, "detail": done.value}
    report = {"verified_by": {"code_version": code_version(), "hardware": hardware()},
              "files": dict(sorted(outcomes.items()))}
    write_atomic(bundle / VERIFICATION_FILE, json.dumps(report, indent=2) + "\n")
    return report["files"]

