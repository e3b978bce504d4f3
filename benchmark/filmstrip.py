"""Film a trained policy: for each task, frames of its best and its worst evaluation episode.

    rewardless filmstrip --profile cpu --suite multimodal --method ceborl --seed 0

The montage-style picture of a policy (`benchmark.data.montage` draws a dataset's): strips of
frames, as papers show their policies.
It loads the final agent a finished run keeps (`benchmark.runner.loop.final_agent_path`), rolls
it out with THE evaluation (`benchmark.evaluate.evaluate`, the protocol's reset seeds, an
observer that renders every step), and writes one PNG: per task two rows, the best episode (the
earliest first success) and the worst (a failure, else the latest first success), each as
`frames` frames spaced evenly over the episode, with the first successful frame among them.

The rollouts must reproduce the run's own final evaluation, episode for episode (same agent,
same seeds, deterministic actions): `film` compares them with the result file and refuses a
picture of episodes the result does not record. A run whose final agent is missing (trained
before agents were kept, or elsewhere) or was made under another protocol or config is refused
with the command that retrains it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from benchmark import paths
from benchmark import protocol as protocol_mod
from benchmark.agent import config_hash
from benchmark.errors import RewardlessError
from benchmark.evaluate import EpisodeOutcome, evaluate
from benchmark.files import write_atomic
from benchmark.results import load_result
from benchmark.runner import checkpoints
from benchmark.runner.loop import final_agent_path, setup
from benchmark.runner.plan import RunSpec, plan, share_training

#: Display size of one frame (the env's 64x64 frames, upscaled without smoothing).
CELL = 128
#: Width of the label column.
LABEL_WIDTH = 260


class FilmstripError(RewardlessError):
    """The filmstrip cannot be made (no finished run, no final agent, a stale agent...)."""


@dataclass(frozen=True)
class Filmed:
    """One filmed episode.

    Attributes:
        task: Its task.
        outcome: As `evaluate` returns it.
        frames: Rendered frames (after the reset, then after each step), HxWx3 uint8.
    """

    task: str
    outcome: EpisodeOutcome
    frames: list[np.ndarray]


def best_and_worst(outcomes: Sequence[EpisodeOutcome]) -> tuple[EpisodeOutcome, EpisodeOutcome]:
    """The earliest first success (else the first episode), and a failure (else the latest)."""
    def rank(o: EpisodeOutcome) -> tuple[int, int]:
        return (0, o.first_success) if o.first_success is not None else (1, 0)
    ordered = sorted(outcomes, key=rank)  # stable: ties keep the seeds' order
    return ordered[0], ordered[-1]


def pick_frames(n_frames: int, count: int, must: int | None) -> list[int]:
    """`count` frame indices spread evenly over ``range(n_frames)``, `must` among them."""
    idx = sorted({round(i * (n_frames - 1) / max(count - 1, 1)) for i in range(count)})
    if must is not None and must not in idx:
        idx[min(range(len(idx)), key=lambda i: abs(idx[i] - must))] = must
    return sorted(set(idx))


def _label(text: list[str], height: int) -> np.ndarray:
    panel = np.full((height, LABEL_WIDTH, 3), 255, np.uint8)
    for i, line in enumerate(text):
        cv2.putText(panel, line, (8, 24 + 22 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                    (0, 0, 0), 1, cv2.LINE_AA)
    return panel


def _cell(frame: np.ndarray, step: int) -> np.ndarray:
    """A frame upscaled to `CELL` with its step number in the corner."""
    cell = np.ascontiguousarray(cv2.resize(frame, (CELL, CELL), interpolation=cv2.INTER_NEAREST))
    for colour, width in (((0, 0, 0), 3), ((255, 255, 255), 1)):  # outlined, legible anywhere
        cv2.putText(cell, f"t={step}", (4, CELL - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.4, colour,
                    width, cv2.LINE_AA)
    return cell


def compose(rows: list[tuple[list[str], list[np.ndarray], list[int]]], title: str) -> np.ndarray:
    """One RGB image: a title line, then per row a label panel and its frames (with steps)."""
    width = LABEL_WIDTH + CELL * max(len(frames) for _, frames, _ in rows)
    out = [np.full((36, width, 3), 255, np.uint8)]
    cv2.putText(out[0], title, (8, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1,
                cv2.LINE_AA)
    for text, frames, steps in rows:
        cells = [_cell(f, s) for f, s in zip(frames, steps, strict=True)]
        line = np.concatenate([_label(text, CELL), *cells], axis=1)
        out.append(np.pad(line, ((0, 2), (0, width - line.shape[1]), (0, 0)),
                          constant_values=255))
    return np.concatenate(out, axis=0)


def _run_of(profile: str, suite: str, method: str, seed: int, task: str | None) -> RunSpec:
    """The run (shared training included) whose final agent plays `task` (None: multi-task)."""
    for r in share_training(plan(profile, [suite], [method], seeds=[seed])):
        if r.task is None or r.task == task or task in r.covers:
            return r
    raise FilmstripError(f"{suite}/{profile}: no run of {method} seed {seed} plays task {task}")


def film(profile: str, suite: str, method: str, seed: int, tasks: Sequence[str] | None = None,
         results_root: Path | None = None, work_root: Path | None = None
         ) -> dict[str, list[Filmed]]:
    """Roll out the final agent of each task's run with rendering; task -> its filmed episodes.

    Raises:
        FilmstripError: A run has no result or final agent, the agent is stale, or the rollouts
            differ from the result's final evaluation.
    """
    results_root = paths.results_root(results_root)
    p = protocol_mod.get(suite, profile)
    tasks = list(tasks or p.tasks)
    retrain = (f"rewardless run --profile {profile} --suite {suite} --methods {method} "
               f"--seeds {seed} --force")
    # One agent per run: a multi-task run (or a shared training) plays several of the tasks.
    runs: dict[RunSpec, list[tuple[str, Path]]] = {}
    for task in tasks:
        spec = _run_of(profile, suite, method, seed, None if p.multitask else task)
        result_file = (spec if not spec.covers else RunSpec(
            spec.profile, spec.suite, spec.method, task, spec.seed, spec.target)
        ).result_path(results_root)
        if not result_file.exists():
            raise FilmstripError(f"{result_file}: no result of {spec.key}; run `{retrain}`")
        runs.setdefault(spec, []).append((task, result_file))
    out: dict[str, list[Filmed]] = {}
    for spec, played in runs.items():
        agent_file = final_agent_path(spec, work_root)
        if not agent_file.exists():
            raise FilmstripError(f"{agent_file}: no final agent of {spec.key} (runs keep it since "
                                 f"this version; one made elsewhere is not here): `{retrain}`")
        try:
            state = checkpoints.load(agent_file)
        except checkpoints.CheckpointError as err:
            raise FilmstripError(f"{agent_file}: {err}: `{retrain}`") from None
        s = setup(spec, render_mode="rgb_array")
        try:
            if (state.get("protocol_hash"), state.get("config_hash")) != (
                    s.protocol.hash, config_hash(s.config)):
                raise FilmstripError(f"{agent_file}: made under another protocol or config than "
                                     f"the current {suite}/{profile} one: `{retrain}`")
            _, agent = s.fresh()
            agent.load_state_dict(state["agent"])
            for task, result_file in played:
                out[task] = _film_task(agent, s, task, agent_file, result_file)
        finally:
            s.env.close()
    return {task: out[task] for task in tasks}


def _film_task(agent, s, task: str, agent_file: Path, result_file: Path) -> list[Filmed]:
    """Roll `agent` out on `task` with rendering; the episodes must be the recorded ones."""
    frames: dict[int, list[np.ndarray]] = {}

    def observe(_task: str, reset_seed: int, t: int, env) -> None:
        frames.setdefault(reset_seed, []).append(np.asarray(env.render()).copy())

    outcomes = evaluate(agent.act, s.env, task, s.protocol.eval_seeds, s.protocol.success_metric,
                        observe=observe)
    recorded = [(e.reset_seed, e.success, e.first_success) for ev in
                load_result(result_file).checkpoints[-1].evals if ev.task == task
                for e in ev.episodes]
    if recorded != [(o.reset_seed, o.success, o.first_success) for o in outcomes]:
        raise FilmstripError(f"{task}: the rollouts of {agent_file} differ from the final "
                             f"evaluation recorded in {result_file} (another machine or thread "
                             "count?); no picture of episodes the result does not record")
    return [Filmed(task, o, frames[o.reset_seed]) for o in outcomes]


def filmstrip(profile: str, suite: str, method: str, seed: int, out: Path,
              tasks: Sequence[str] | None = None, frames: int = 8,
              results_root: Path | None = None, work_root: Path | None = None) -> Path:
    """Film the run's final agent (`film`) and write the best/worst strips as one PNG at `out`."""
    filmed = film(profile, suite, method, seed, tasks, results_root, work_root)
    rows = []
    for task, episodes in filmed.items():
        wins = sum(e.outcome.success for e in episodes)
        by_seed = {e.outcome.reset_seed: e for e in episodes}
        best, worst = best_and_worst([e.outcome for e in episodes])
        for kind, o in (("best", best), ("worst", worst)):
            ep = by_seed[o.reset_seed]
            # frames[t] is the state after step t; first_success counts steps from 0.
            hit = None if o.first_success is None else o.first_success + 1
            idx = pick_frames(len(ep.frames), frames, hit)
            end = (f"success at step {o.first_success}" if o.success
                   else f"no success in {o.length} steps")
            rows.append(([f"{task}: {kind}", f"reset seed {o.reset_seed}", end,
                          f"task: {wins}/{len(episodes)} successes"],
                         [ep.frames[i] for i in idx], idx))
    title = (f"{method} on {suite}, profile {profile}, seed {seed}: final agent, "
             "the protocol's evaluation episodes")
    image = compose(rows, title)
    ok, png = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    if not ok:
        raise FilmstripError(f"{out}: PNG encoding failed")
    write_atomic(Path(out), png.tobytes())
    return Path(out)
