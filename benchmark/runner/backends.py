"""Where runs execute: each in a fresh local process, or on Ray; progress via rich.

Locally every run gets a process of its own, started for it and ended with it, ``--workers 1``
included (`benchmark.processes.FreshProcesses`): a method that changes library state, global
defaults or RNGs cannot change the scores of the runs after it, and a run whose process dies is
named with its exit code or signal and counted failed while the others go on (issue 47). A
fresh process costs ~2-3 s of imports, nothing beside a run's minutes. Each pins its torch
threads (``cores // workers``, at least 1) so parallel runs do not oversubscribe the cores; on
Ray each task asks for that many CPUs.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from benchmark import paths
from benchmark.processes import FreshProcesses
from benchmark.results import RESULTS_ROOT
from benchmark.runner import loop as execute_mod
from benchmark.runner.plan import RunSpec, pending, share_training


class RunFailures(RuntimeError):
    """Some runs raised; the others finished. Carries (run key, error text) pairs."""

    def __init__(self, failures: list[tuple[str, str]]) -> None:
        self.failures = failures
        lines = "\n".join(f"  {k}: {e}" for k, e in failures)
        super().__init__(f"{len(failures)} run(s) failed:\n{lines}")


def threads_per_worker(workers: int, cores: int | None = None) -> int:
    """Torch threads each of `workers` parallel runs may use."""
    return max(1, (cores or os.cpu_count() or 1) // max(1, workers))


def _pin(threads: int) -> None:
    import torch

    torch.set_num_threads(threads)
    os.environ["OMP_NUM_THREADS"] = str(threads)


class _Tracker:
    """Done / running / left counts and one ETA that falls as the work gets done.

    The ETA is the work still to do divided among the workers: each run not started counts its
    estimate (`estimates`, the median wall time of its method's finished runs, when the caller
    has one; else the mean duration of the runs finished here), each running one what is left
    of its estimate. Before anything finishes and without estimates it is "?".
    """

    def __init__(self, total: int, workers: int, show: bool,
                 estimates: Mapping[str, float] | None = None, keys: Sequence[str] = ()) -> None:
        self.total, self.workers, self.done, self.running = total, workers, 0, 0
        self.durations: list[float] = []
        self.estimates = dict(estimates or {})
        self.waiting = list(keys)  # not started yet, in plan order
        self.started: dict[str, float] = {}
        self.progress = Progress(
            TextColumn("[bold]runs"), BarColumn(), TextColumn("{task.description}"),
            TimeElapsedColumn(), disable=not show, transient=False,
        )
        # In a log (stderr not a terminal) one plain line per finished run replaces the redraws.
        self.plain = show and not self.progress.console.is_terminal
        self._said = 0
        self.task = self.progress.add_task("", total=total)

    def start(self, key: str) -> None:
        """`key` started now."""
        self.started[key] = time.perf_counter()
        if key in self.waiting:
            self.waiting.remove(key)

    def skip(self, key: str) -> None:
        """`key` will not start (held back by `admit`)."""
        if key in self.waiting:
            self.waiting.remove(key)

    def finish(self, key: str, result: Callable[[], Any], out: list,
               failures: list[tuple[str, str]]) -> None:
        """Collect one finished run: its result into `out`, or its error into `failures`."""
        try:
            out.append(result())
        except Exception as err:  # one failing run must not stop the others
            text = str(err) if isinstance(err, _RunError) else f"{type(err).__name__}: {err}"
            failures.append((key, text))
        self.durations.append(time.perf_counter() - self.started.pop(key))
        self.done += 1

    def eta_seconds(self) -> float | None:
        """Seconds of work left per worker, or None with nothing to go by."""
        mean = sum(self.durations) / len(self.durations) if self.durations else None

        def estimate(key: str) -> float | None:
            return self.estimates.get(key, mean)

        now, left = time.perf_counter(), 0.0
        for key in self.waiting:
            if (e := estimate(key)) is None:
                return None
            left += e
        for key, t0 in self.started.items():
            if (e := estimate(key)) is None:
                return None
            left += max(0.0, e - (now - t0))
        return left / max(1, self.workers)

    def update(self) -> None:
        left = self.total - self.done - self.running
        seconds = self.eta_seconds()
        eta = "?" if seconds is None else time.strftime("%H:%M:%S", time.gmtime(seconds))
        description = f"done {self.done}  running {self.running}  left {left}  ETA {eta}"
        self.progress.update(self.task, completed=self.done, description=description)
        if self.plain and self.done > self._said:
            self._said = self.done
            print(f"runs: {description}", file=sys.stderr, flush=True)


#: Says why a run must not start now (a reason to print), or None to start it (`execute`).
Admit = Callable[[RunSpec], "str | None"]


class _Queue:
    """The runs still to start, in plan order; `admit` may hold a run back (then it is skipped)."""

    def __init__(self, todo: Sequence[RunSpec], admit: Admit | None,
                 tracker: _Tracker | None = None) -> None:
        self.todo, self.admit, self.tracker = list(todo), admit, tracker
        self.skipped: list[tuple[str, str]] = []

    def next(self) -> RunSpec | None:
        """The next run to start now, or None when none is left (held ones are skipped)."""
        while self.todo:
            spec = self.todo.pop(0)
            why = self.admit(spec) if self.admit is not None else None
            if why is None:
                return spec
            self.skipped.append((spec.key, why))
            if self.tracker is not None:
                self.tracker.skip(spec.key)
            print(f"{spec.key}: not started: {why}", file=sys.stderr, flush=True)
        return None


def execute(
    runs: Sequence[RunSpec],
    workers: int = 1,
    results_root: Path = RESULTS_ROOT,
    work_root: Path | None = None,
    ray: bool = False,
    ray_address: str | None = None,
    show_progress: bool = True,
    threads: int | None = None,
    device: str = "cpu",
    admit: Admit | None = None,
    estimates: Mapping[str, float] | None = None,
) -> list[Path]:
    """Run every pending run of `runs`; return the result paths written.

    Args:
        runs: The plan (finished runs are skipped).
        workers: Parallel runs, each in a fresh process (1 too).
        results_root: Root of result files.
        work_root: Root of resumable checkpoints.
        ray: Run on Ray instead of a local pool.
        ray_address: Address of an existing Ray cluster (None: start a local one).
        show_progress: Show a rich progress bar.
        threads: torch threads per run (default: `threads_per_worker`).
        device: torch device each run trains on (`benchmark.runner.loop.run`).
        admit: Asked as each run is about to start (a slot just freed): None starts it, a
            reason skips it (printed; `deadline_gate`). Runs start one by one, never all queued
            at once, so the answer is given at the time the run would really start.
        estimates: Seconds each run (by key) is expected to take, for an ETA that falls
            (`_Tracker`); runs without one count the mean of those finished so far.
    """
    todo = share_training(pending(runs, results_root))
    if not todo:
        return []
    work_root = paths.runs_root(work_root)  # here, not in a worker that may start elsewhere
    if ray:
        return _execute_ray(todo, workers, results_root, work_root, ray_address, show_progress,
                            threads, device, admit)
    threads = threads or threads_per_worker(workers)
    slots = max(1, workers)
    tracker = _Tracker(len(todo), slots, show_progress, estimates, [r.key for r in todo])
    queue = _Queue(todo, admit, tracker)
    out: list[Path] = []
    failures: list[tuple[str, str]] = []
    with tracker.progress, FreshProcesses(slots, initializer=_pin, initargs=(threads,)) as procs:

        def fill() -> None:  # each run admitted at the moment it would start
            while procs.free and (spec := queue.next()) is not None:
                procs.start(spec.key, execute_mod.run, spec, results_root, work_root, threads,
                            device)
                tracker.start(spec.key)

        fill()
        while procs.running:
            tracker.running = procs.running
            tracker.update()
            for outcome in procs.wait(timeout=1.0):
                tracker.finish(outcome.key, lambda o=outcome: _value(o), out, failures)
                if not outcome.ok:
                    _report_failure(outcome, work_root)
            fill()
        tracker.running = 0
        _skipped(tracker, queue)
    if failures:
        raise RunFailures(failures)
    return out


def _report_failure(outcome: Any, work_root: Path) -> None:
    """Say that a run failed; its traceback goes to a file under the work root, named."""
    where = ""
    if outcome.detail:
        path = work_root / "failures" / f"{outcome.key.replace('/', '__')}.txt"
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(outcome.detail)
        tmp.replace(path)
        where = f" (traceback: {path})"
    print(f"{outcome.key}: failed: {outcome.error}{where}", file=sys.stderr, flush=True)


class _RunError(Exception):
    """A run's failure as its process reported it ("TypeName: message" or how it died)."""


def _value(outcome: Any) -> Path:
    if not outcome.ok:
        raise _RunError(outcome.error)
    return outcome.value


def _skipped(tracker: _Tracker, queue: _Queue) -> None:
    """Count the runs `admit` held back as done for the bar (they are not failures)."""
    tracker.done += len(queue.skipped)
    tracker.update()


def _run_remote(spec: RunSpec, results_root: Path, work_root: Path | None, threads: int,
                device: str) -> str:
    _pin(threads)
    return str(execute_mod.run(spec, results_root, work_root, threads, device))


def _execute_ray(todo: Sequence[RunSpec], workers: int, results_root: Path,
                 work_root: Path | None, address: str | None, show: bool,
                 threads: int | None, device: str, admit: Admit | None = None) -> list[Path]:
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        if address:
            ray.init(address=address)
        else:
            ray.init(num_cpus=max(1, workers * (threads or threads_per_worker(workers))),
                     include_dashboard=False, log_to_driver=False)
    try:
        cpus = ray.cluster_resources().get("CPU", 1)
        # Local Ray: split its CPUs between `workers`; an existing cluster: one thread per run
        # unless told otherwise, and Ray schedules as many runs as the cluster has CPUs.
        threads = threads or (1 if address else threads_per_worker(workers, int(cpus)))
        remote = ray.remote(num_cpus=threads)(_run_remote)
        slots = max(1, int(cpus) // threads)
        queue = _Queue(todo, admit)
        keys: dict[Any, str] = {}
        failures: list[tuple[str, str]] = []
        tracker = _Tracker(len(todo), slots, show)
        out: list[Path] = []
        refs: list = []

        def fill() -> None:  # as many as the cluster runs at once, each admitted when it starts
            while len(refs) < slots and (spec := queue.next()) is not None:
                ref = remote.remote(spec, results_root, work_root, threads, device)
                keys[ref] = spec.key
                tracker.start(spec.key)
                refs.append(ref)

        with tracker.progress:
            fill()
            while refs:
                tracker.running = len(refs)
                tracker.update()
                ready, refs[:] = ray.wait(refs, num_returns=1, timeout=1.0)
                for r in ready:
                    tracker.finish(keys[r], lambda r=r: Path(ray.get(r)), out,
                                   failures)
                fill()
            tracker.running = 0
            _skipped(tracker, queue)
        if failures:
            raise RunFailures(failures)
        return out
    finally:
        if started_here:
            ray.shutdown()
