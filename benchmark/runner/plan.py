"""Expand suites x methods x seeds (x tasks) at one profile into runs.

For a per-task suite (multimodal) a run is method x task x seed; for a multi-task suite
(door/drawer) a run is method x seed and its agent is evaluated on every task. A task-agnostic
method (`benchmark.agent.DataRequest.task_agnostic`, e.g. BC) in a per-task suite has one run per
task in the plan, one result file each, but `share_training` lets one training per seed write
them all.
"""

from __future__ import annotations

import json
import statistics
import time
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from benchmark import protocol as protocol_mod

if TYPE_CHECKING:
    from benchmark.results import Problem

# `benchmark.agent` (numpy, the registry) and `benchmark.results` (pydantic, the domains) are
# imported where a function needs them: this module is on the command line's start-up path
# (`benchmark.runner` -> ``rewardless --help``), which must not pay for them.


@dataclass(frozen=True, order=True)
class RunSpec:
    """One run.

    Attributes:
        profile: Protocol profile.
        suite: Suite name.
        method: Method name (results directory; the `Method`'s own name).
        task: Task of a per-task run, None for a multi-task run.
        seed: Training seed.
        target: ``module:factory`` of the method.
        covers: Tasks whose results this run's one training writes (`share_training`); empty
            for an ordinary run, which writes the result of `task` (or of the multi-task run).
    """

    profile: str
    suite: str
    method: str
    task: str | None
    seed: int
    target: str
    covers: tuple[str, ...] = ()

    @property
    def key(self) -> str:
        """A readable unique id, e.g. ``cpu/doordrawer/bc/seed0``."""
        parts = [self.profile, self.suite, self.method, *([self.task] if self.task else []),
                 f"seed{self.seed}"]
        return "/".join(parts)

    def result_path(self, root: Path) -> Path:
        """Path of this run's file under `root`."""
        from benchmark.results import result_path

        return result_path(root, self.profile, self.suite, self.method, self.task, self.seed)


def resolve_methods(methods: Iterable[str]) -> list[tuple[str, str]]:
    """(name, ``module:factory``) for registered names and ``module:factory`` strings alike."""
    from benchmark.agent import load_method

    out = []
    for m in methods:
        loaded = load_method(m)
        out.append((loaded.name, loaded.target))
    return out


def plan(profile: str, suites: Sequence[str], methods: Sequence[str],
         seeds: Sequence[int] | None = None, tasks: Sequence[str] | None = None) -> list[RunSpec]:
    """Every run of `methods` on `suites` at `profile`, seed-major (default: the protocol seeds).

    Args:
        profile: Profile name.
        suites: Suite names.
        methods: Registry names or ``module:factory`` strings.
        seeds: Restrict to these seeds (default: the protocol's seeds).
        tasks: Restrict per-task suites to these tasks (default: all).
    """
    runs = []
    resolved = resolve_methods(methods)
    for suite in suites:
        p = protocol_mod.get(suite, profile)
        run_seeds = tuple(seeds) if seeds is not None else p.seeds
        outside = [s for s in run_seeds if s not in p.seeds]
        if outside:
            raise ValueError(f"seed(s) {outside} are not seeds of the {suite}/{profile} protocol "
                             f"{p.seeds}: results of other seeds would not count")
        unknown = sorted(set(tasks or ()) - set(p.tasks))
        if unknown:
            raise ValueError(f"task(s) {unknown} are not tasks of {suite}: {p.tasks}")
        run_tasks: Sequence[str | None] = [None] if p.multitask else [
            t for t in p.tasks if tasks is None or t in tasks]
        # Seeds outermost: a sweep cut short still has every method at the first seeds.
        for seed in run_seeds:
            for name, target in resolved:
                for task in run_tasks:
                    runs.append(RunSpec(profile, suite, name, task, seed, target))
    return runs


def share_training(runs: Sequence[RunSpec]) -> list[RunSpec]:
    """Merge the per-task runs of a task-agnostic method into one run per seed.

    Runs of one (profile, suite, method, seed) whose method is task-agnostic and whose suite is
    per-task become their first run, with ``covers`` = their tasks in plan order; every other
    run is kept as it is. Order: where the first of a group stood.
    """
    from benchmark.agent import load_method

    out: list[RunSpec] = []
    lead: dict[tuple[str, str, str, int, str], int] = {}
    agnostic: dict[str, bool] = {}
    for r in runs:
        if r.task is None:
            out.append(r)
            continue
        if r.target not in agnostic:
            agnostic[r.target] = load_method(r.target).data.task_agnostic
        if not agnostic[r.target]:
            out.append(r)
            continue
        group = (r.profile, r.suite, r.method, r.seed, r.target)
        if group in lead:
            first = out[lead[group]]
            out[lead[group]] = replace(first, covers=(*first.covers, r.task))
        else:
            lead[group] = len(out)
            out.append(replace(r, covers=(r.task,)))
    return out


def is_done(run: RunSpec, results_root: Path) -> bool:
    """A run is done when its result file passes `benchmark.results.check` (valid and current)."""
    from benchmark.results import check_file

    path = run.result_path(results_root)
    return path.exists() and not check_file(path)[1]


def pending(runs: Sequence[RunSpec], results_root: Path) -> list[RunSpec]:
    """The runs whose results are missing (finished runs are skipped)."""
    return [r for r in runs if not is_done(r, results_root)]


def replaced(runs: Sequence[RunSpec], results_root: Path) -> list[tuple[RunSpec, list[Problem]]]:
    """The runs whose result file exists but is not valid and current, with its problems.

    Running them replaces a file (moved to the results' history, `benchmark.results.
    move_to_history`), so the command line asks for ``--force`` first.
    """
    from benchmark.results import check_file

    out = []
    for r in runs:
        path = r.result_path(results_root)
        if path.exists():
            problems = check_file(path)[1]
            if problems:
                out.append((r, problems))
    return out


def median_wall_times(runs: Sequence[RunSpec], results_root: Path,
                      exclude: Iterable[str] = (), cpu_id: str | None = None,
                      ) -> dict[tuple[str, str, str], float]:
    """Median ``wall_time_s`` of the finished runs of each (profile, suite, method) in `runs`.

    Measured on the machines that made them; with `cpu_id` (`benchmark.provenance.hardware`),
    a method with runs made on that CPU counts those only. Runs whose key is in `exclude` (still
    to do, so their file, if any, is stale) and unreadable files do not count.
    """
    skip = set(exclude)
    walls: dict[tuple[str, str, str], list[float]] = defaultdict(list)
    here: dict[tuple[str, str, str], list[float]] = defaultdict(list)
    for r in runs:
        if r.key in skip:
            continue
        try:
            raw = json.loads(r.result_path(results_root).read_text())
            wall = float(raw["wall_time_s"])
        except (OSError, ValueError, KeyError, TypeError):  # an estimate, never an error
            continue
        walls[r.profile, r.suite, r.method].append(wall)
        if cpu_id is not None and (raw.get("hardware") or {}).get("cpu_id") == cpu_id:
            here[r.profile, r.suite, r.method].append(wall)
    return {k: statistics.median(here.get(k) or v) for k, v in walls.items()}


def deadline_gate(runs: Sequence[RunSpec], results_root: Path, deadline: float,
                  clock: Callable[[], float] = time.time) -> Callable[[RunSpec], str | None]:
    """An `admit` for `benchmark.runner.execute` that starts no run that cannot end by `deadline`.

    `deadline`: seconds since the epoch. A run is held back when now plus the median wall time
    of its method's finished runs in `runs` (`median_wall_times`, those made on this CPU where
    there are some; asked again at each start, so a run finished meanwhile counts) is past it. A
    method with no finished run yet goes by the median of the other methods of its suite and
    profile; with none at all there is nothing to go by and it starts. A run resuming from a
    checkpoint counts whole: an overestimate, never an overrun.
    """
    from benchmark.provenance import hardware

    cpu_id = str(hardware()["cpu_id"])

    def admit(spec: RunSpec) -> str | None:
        done = [r for r in runs if is_done(r, results_root)]
        medians = median_wall_times(done, results_root, cpu_id=cpu_id)
        median = medians.get((spec.profile, spec.suite, spec.method))
        whose = "its method's finished runs"
        if median is None:  # no run of its own yet: the suite's others are the best evidence
            others = [v for (p, s, _), v in medians.items()
                      if (p, s) == (spec.profile, spec.suite)]
            median = statistics.median(others) if others else None
            whose = "the finished runs of the other methods of its suite"
        now = clock()
        if median is not None and now + median > deadline:
            end = time.strftime("%H:%M", time.gmtime(deadline))
            return (f"it would take {median / 60:.0f} min (median of {whose}) and the "
                    f"deadline {end} UTC is {max(0, deadline - now) / 60:.0f} min away")
        return None

    return admit


def run_estimates(runs: Sequence[RunSpec], todo: Sequence[RunSpec], results_root: Path,
                  reference_root: Path | None = None) -> dict[str, float]:
    """Expected seconds of each training still to do (by key), for plans and ETAs.

    The median ``wall_time_s`` of the finished runs of its profile, suite and method: those of
    `runs` under `results_root` (the `todo` files there are stale, so not counted), or, for a
    reproduction into an empty root, those under `reference_root` (the committed results).
    """
    if reference_root is not None:
        medians = median_wall_times(runs, reference_root)
    else:
        medians = median_wall_times(runs, results_root, exclude=(r.key for r in todo))
    return {r.key: medians[r.profile, r.suite, r.method] for r in share_training(todo)
            if (r.profile, r.suite, r.method) in medians}


def remaining_seconds(runs: Sequence[RunSpec], todo: Sequence[RunSpec],
                      results_root: Path, reference_root: Path | None = None
                      ) -> tuple[float, int]:
    """What the `todo` runs of a plan will take, by the wall times of its finished runs.

    Each training still to do (one per task-agnostic method and seed, `share_training`) counts
    the median ``wall_time_s`` of the finished runs of its profile, suite and method in `runs`
    (`median_wall_times`); a run that will resume counts whole.

    Returns:
        (seconds of the trainings with an estimate, how many trainings have none to go by).
    """
    estimates = run_estimates(runs, todo, results_root, reference_root)
    trainings = share_training(todo)
    return (sum(estimates.values()),
            sum(1 for r in trainings if r.key not in estimates))
