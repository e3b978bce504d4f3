"""The score layer: tidy score records from validated results, which every renderer reads.

`collect` reads every result file of one profile under one or more roots (each a `Source` with an
origin label: the suite's own results, or one outside submission), asks `benchmark.results.check`
about each (the one answer to "valid and current?"), sets stale and rejected files aside, and
turns the rest into `Score` records, one per (suite, method, task, seed, checkpoint), holding raw
counts. Tables, findings, aggregates, learning curves and the site are renderers of those records;
none reads a result file itself.
"""

from __future__ import annotations

import sys
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal

import numpy as np

from benchmark import protocol as protocol_mod
from benchmark import stats
from benchmark.results import (
    Problem,
    ResultError,
    RunResult,
    check_file,
    scored_steps,
    successes,
)

#: Where a result came from: the results root (``leaderboard/results``: reference baselines and
#: methods run here), or an outside submission (``leaderboard/submissions/<method>/``).
Origin = Literal["results", "submission"]


@dataclass(frozen=True)
class Source:
    """A root of ``<profile>/<suite>/<method>/...`` result files and where its results came from.

    Attributes:
        root: The folder holding ``<profile>/`` folders.
        origin: ``"results"`` or ``"submission"``.
    """

    root: Path
    origin: Origin = "results"


@dataclass(frozen=True)
class Score:
    """The evaluation of one task at one checkpoint of one run.

    Attributes:
        suite, method, task, seed: What was evaluated.
        step: The checkpoint's gradient step.
        successes: Successful evaluation episodes.
        episodes: Evaluation episodes.
        scored: Whether the protocol scores this checkpoint (the final few).
    """

    suite: str
    method: str
    task: str
    seed: int
    step: int
    successes: int
    episodes: int
    scored: bool


def records(result: RunResult) -> list[Score]:
    """The `Score` records of one result."""
    tasks = result.protocol["tasks"] if result.protocol["multitask"] else [result.task]
    scored = set(scored_steps(result))
    out = []
    for task in tasks:
        rows = successes(result, task)
        for c, row in zip(result.checkpoints, rows, strict=True):
            out.append(Score(result.suite, result.method, task, result.seed, c.step,
                             int(row.sum()), len(row), c.step in scored))
    return out


@dataclass
class Collection:
    """The valid, current results of one profile and their score records.

    Attributes:
        profile: The profile.
        runs: (suite, method) -> results (for provenance: seeds, code and dataset versions).
        scores: Every `Score` of those results.
        stale_tasks: (suite, method, task) of each result made under another protocol or config
            (task None for a multi-task run); `stale` has their (suite, method) pairs.
        rejected: Files that failed `check` for any other reason, with their problems.
        origins: (suite, method) -> the `Source.origin` its results came from.
        files: (suite, method, task, seed) of each result in `runs` -> the file it was read from.
        apart: (suite, method) -> the names its results of other numerics or data were set apart
            under (`variant`), with their seeds; empty when every result rests on one.
    """

    profile: str
    runs: dict[tuple[str, str], list[RunResult]]
    scores: list[Score] = field(default_factory=list)
    stale_tasks: set[tuple[str, str, str | None]] = field(default_factory=set)
    rejected: dict[Path, list[Problem]] = field(default_factory=dict)
    origins: dict[tuple[str, str], Origin] = field(default_factory=dict)
    files: dict[tuple[str, str, str | None, int], Path] = field(default_factory=dict)
    apart: dict[tuple[str, str], dict[str, list[int]]] = field(
        default_factory=lambda: defaultdict(dict))

    @property
    def stale(self) -> set[tuple[str, str]]:
        """(suite, method) pairs with results made under another protocol or config."""
        return {(suite, method) for suite, method, _ in self.stale_tasks}

    def file_of(self, result: RunResult) -> Path:
        """The file `result` (one of `runs`) was read from."""
        return self.files[(result.suite, result.method, result.task, result.seed)]

    def seed_counts(self, suite: str, method: str) -> dict[int, dict[str, tuple[int, int]]]:
        """Seed -> task -> (successes, episodes) over the scored checkpoints x episodes."""
        counts: dict[int, dict[str, list[int]]] = defaultdict(lambda: defaultdict(lambda: [0, 0]))
        for s in self.scores:
            if s.suite == suite and s.method == method and s.scored:
                c = counts[s.seed][s.task]
                c[0] += s.successes
                c[1] += s.episodes
        return {seed: {t: (hits, n) for t, (hits, n) in tasks.items()}
                for seed, tasks in sorted(counts.items())}

    def seed_scores(self, suite: str, method: str) -> dict[int, dict[str, float]]:
        """Seed -> task -> success rate over the scored checkpoints x evaluation episodes."""
        return {seed: {t: hits / n for t, (hits, n) in tasks.items()}
                for seed, tasks in self.seed_counts(suite, method).items()}

    def counts(self, suite: str, method: str,
               tasks: Sequence[str] = ()) -> tuple[stats.Counts, tuple[int, ...]] | None:
        """(`stats.Counts` over `tasks`, their seeds) of the seeds that have every task, or None.

        `tasks` defaults to every task of the suite; the intervals of cells and findings are
        drawn from these (`benchmark.stats.INTERVAL_METHOD`).
        """
        tasks = tuple(tasks) or protocol_mod.get(suite, self.profile).tasks
        by_seed = {k: s for k, s in self.seed_counts(suite, method).items()
                   if all(t in s for t in tasks)}
        if not by_seed:
            return None
        hits = [[s[t][0] for t in tasks] for s in by_seed.values()]
        episodes = [[s[t][1] for t in tasks] for s in by_seed.values()]
        return stats.Counts(np.asarray(hits), np.asarray(episodes)), tuple(by_seed)

    def suite_scores(self, suite: str, method: str,
                     tasks: tuple[str, ...] = ()) -> np.ndarray | None:
        """(seeds, tasks) matrix of the seeds that have every task of `tasks`, or None.

        `tasks` defaults to every task of the suite.
        """
        tasks = tasks or protocol_mod.get(suite, self.profile).tasks
        rows = [[s[t] for t in tasks] for _, s in sorted(self.seed_scores(suite, method).items())
                if all(t in s for t in tasks)]
        return np.asarray(rows) if rows else None

    def lacking(self, suite: str, method: str, tasks: Sequence[str]) -> list[str]:
        """The tasks of `tasks` that no seed of `method` has a current result for."""
        have = set().union(*self.seed_scores(suite, method).values())
        return [t for t in tasks if t not in have]

    def curves(self, suite: str, method: str, task: str) -> dict[int, list[tuple[int, float]]]:
        """Seed -> [(step, success rate)] of every checkpoint, in step order."""
        out: dict[int, list[tuple[int, float]]] = defaultdict(list)
        for s in self.scores:
            if (s.suite, s.method, s.task) == (suite, method, task):
                out[s.seed].append((s.step, s.successes / s.episodes))
        return {seed: sorted(points) for seed, points in sorted(out.items())}


def variant(result: RunResult) -> str:
    """What a result's numbers rest on besides its method: numerics and dataset content ids."""
    from benchmark.numerics import label

    data = ", ".join(f"{d.id}@{d.sha256[:12]}" for d in result.datasets)
    return f"{label(result)}; {data}"


def _set_apart(coll: Collection) -> None:
    """Keep results of other numerics or other data out of a method's cells: shown apart, named.

    A (suite, method) whose current results rest on more than one `variant` keeps, under its
    own name, the variant with the most results (ties: the first by name); each other variant
    becomes a method of its own, ``"<method> [<variant>]"``, in `Collection.runs` and the score
    records, so the leaderboard lists it by itself and no cell averages across them.
    `Collection.apart` records each such split.
    """
    for key, results in list(coll.runs.items()):
        groups: dict[str, list[RunResult]] = defaultdict(list)
        for r in results:
            groups[variant(r)].append(r)
        if len(groups) < 2:
            continue
        keep = sorted(groups, key=lambda v: (-len(groups[v]), v))[0]
        suite, method = key
        coll.runs[key] = groups[keep]
        for name, group in groups.items():
            if name == keep:
                continue
            other = f"{method} [{name}]"
            coll.apart[key][other] = [r.seed for r in group]
            coll.runs[(suite, other)] = group
            coll.origins[(suite, other)] = coll.origins[key]
            seeds = {(r.task, r.seed) for r in group}
            coll.scores = [replace(s, method=other) if s.suite == suite and s.method == method
                           and ((None, s.seed) in seeds or (s.task, s.seed) in seeds) else s
                           for s in coll.scores]


def _sources(roots: Path | str | Source | Sequence[Path | str | Source]) -> list[Source]:
    """`roots` as a list of `Source`s (a bare path is the ``results`` origin)."""
    if isinstance(roots, (str, Path, Source)):
        roots = [roots]
    return [r if isinstance(r, Source) else Source(Path(r)) for r in roots]


def collect(roots: Path | str | Source | Sequence[Path | str | Source], profile: str, *,
            strict: bool = True) -> Collection:
    """Every valid, current result of `profile` under `roots`, as score records.

    `roots` is one results root or several `Source`s (the suite's results and each submission).
    A file filed under another profile, one whose run (suite, method, task, seed) another root
    already supplied, a method whose results come from two origins, or a file failing `check`
    for a reason other than staleness is never scored: with `strict` (the tables) it is an error
    naming every such file and its problems; otherwise it is listed in `Collection.rejected` and
    on stderr.

    Raises:
        ResultError: `strict` and some file was rejected.
    """
    runs: dict[tuple[str, str], list[RunResult]] = defaultdict(list)
    coll = Collection(profile, {})
    seen = coll.files
    for source in _sources(roots):
        for path in sorted((Path(source.root) / profile).rglob("seed*.json")):
            result, problems = check_file(path)
            if result is not None and result.profile != profile:
                problems = [*problems, Problem("path", f"profile {result.profile!r} filed under "
                                                       f"{profile!r}")]
            if result is not None and not problems:
                key = (result.suite, result.method)
                run = (*key, result.task, result.seed)
                if run in seen:
                    problems = [Problem("path", f"the same run as {seen[run]}")]
                elif coll.origins.get(key, source.origin) != source.origin:
                    problems = [Problem("name", f"{result.method!r} already has results of "
                                                f"origin {coll.origins[key]!r}")]
            if result is not None and problems and all(p.code == "stale" for p in problems):
                coll.stale_tasks.add((result.suite, result.method, result.task))
                continue
            if problems:
                coll.rejected[path] = problems
                if not strict:
                    print(f"{path}: rejected: " + "; ".join(map(str, problems)), file=sys.stderr)
                continue
            assert result is not None
            seen[(result.suite, result.method, result.task, result.seed)] = path
            coll.origins[(result.suite, result.method)] = source.origin
            runs[(result.suite, result.method)].append(result)
            coll.scores.extend(records(result))
    coll.runs = dict(runs)
    _set_apart(coll)
    if strict and coll.rejected:
        raise ResultError("results that cannot be scored:\n" + "\n".join(
            f"{path}: " + "; ".join(map(str, problems))
            for path, problems in coll.rejected.items()))
    return coll
