"""``rewardless run`` / ``rewardless tables`` / ``rewardless reproduce``: plan, execute, render.

Mounted into the main CLI (``benchmark/cli.py``); also runnable as
``python -m benchmark.runner.cli run --profile smoke --suite doordrawer --methods bc``.
"""

from __future__ import annotations

import datetime as dt
import os
from pathlib import Path
from typing import Annotated

import typer

from benchmark import paths, provenance
from benchmark import protocol as protocol_mod

app = typer.Typer(help="Run experiments and render tables.", no_args_is_help=True)


def paper_suites() -> list[str]:
    """The registered suites that the paper tables and ``reproduce`` run (not the toy suite)."""
    return [name for name, s in sorted(protocol_mod.suites().items()) if s.in_tables]

#: The default profile, the same as the Makefile's PROFILE: the fast one.
DEFAULT_PROFILE = "smoke"
Profile = Annotated[str, typer.Option(help=f"One of {protocol_mod.PROFILES}.")]
Results = Annotated[Path | None, typer.Option(
    help="Results root; default: $REWARDLESS_RESULTS, or leaderboard/results in a checkout, "
         "or ./rewardless/results.")]
Workers = Annotated[int, typer.Option(help="Parallel runs (1: in this process).")]
Ray = Annotated[bool, typer.Option("--ray", help="Execute on Ray.")]
RayAddress = Annotated[
    str | None, typer.Option(help="Existing Ray cluster address; default: start a local one.")]


def _split(values: list[str] | None) -> list[str] | None:
    if not values:
        return None
    return [v.strip() for item in values for v in item.split(",") if v.strip()]


def table_methods(suite: str) -> list[str]:
    """Registered methods that some paper table needs on `suite`."""
    from benchmark.agent import methods
    from benchmark.tables.specs import TABLES

    installed = methods()
    wanted = [m for spec in TABLES if any(c.suite == suite for c in spec.columns)
              for m, _ in spec.methods]
    return [m for m in dict.fromkeys(wanted) if m in installed]


def _seeds(values: list[str] | None) -> list[int] | None:
    """``--seeds 0,1,2`` as integers; a value that is not one is a user error naming it."""
    if not values:
        return None
    bad = [v for v in values if not v.lstrip("-").isdigit()]
    if bad:
        raise ValueError(f"--seeds: {', '.join(map(repr, bad))} is not an integer; "
                         "give seeds like --seeds 0,1,2")
    return [int(v) for v in values]


def _time_left(runs: list, todo: list, results: Path, workers: int,
               reference: Path | None = None) -> str:
    """``": ~N run-hours ..."`` for the plan summary, from its finished runs; "" without any."""
    from benchmark.runner.plan import remaining_seconds

    seconds, unknown = remaining_seconds(runs, todo, results, reference) if todo else (0.0, 0)
    if not seconds:
        return ""
    hours = seconds / 3600
    return (f": ~{hours:.1f} run-hours by the median wall time of each method's finished runs"
            + (f", {unknown} training(s) with none to go by" if unknown else "")
            + (f" (~{hours / workers:.1f} h over {workers} workers)" if workers > 1 else ""))


def parse_deadline(text: str, now: dt.datetime | None = None) -> float:
    """``--deadline`` as seconds since the epoch (see `run`); a bad value is a user error."""
    now = now or dt.datetime.now(dt.UTC)
    value = text.strip()
    minutes = value[:-1] if value.endswith("m") else value
    if minutes.replace(".", "", 1).isdigit():
        return (now + dt.timedelta(minutes=float(minutes))).timestamp()
    try:
        if len(value) <= 5 and ":" in value:
            hour, minute = (int(x) for x in value.split(":"))
            when = now.replace(hour=hour, minute=minute, second=0, microsecond=0)
            return (when if when > now else when + dt.timedelta(days=1)).timestamp()
        when = dt.datetime.fromisoformat(value)
        return (when if when.tzinfo else when.replace(tzinfo=dt.UTC)).timestamp()
    except ValueError:
        raise ValueError(f"--deadline {text!r}: give a UTC clock time (11:45), an ISO date-time "
                         "(2026-12-25T11:45) or minutes from now (90)") from None


@app.command()
def run(
    profile: Profile = DEFAULT_PROFILE,
    suite: Annotated[
        list[str] | None, typer.Option(help="Suite(s), comma-separated, e.g. doordrawer,"
                                     "multimodal (an unknown one is named with the known "
                                     "ones); default: the paper suites.")] = None,
    methods: Annotated[list[str] | None, typer.Option(
        help="Registry names or module:factory, comma-separated; default: the tables'.")] = None,
    seeds: Annotated[list[str] | None, typer.Option(
        help="Seeds, comma-separated; default: the protocol's.")] = None,
    tasks: Annotated[list[str] | None, typer.Option(
        help="Restrict per-task suites to these tasks.")] = None,
    workers: Workers = 1,
    threads: Annotated[int | None, typer.Option(
        help="Torch threads per run; default: cores // workers.")] = None,
    device: Annotated[str, typer.Option(
        help="Torch device the agents train on: cpu, or cuda / cuda:N on a GPU machine (the "
             "reference baselines place their learners there; results name the GPU).")] = "cpu",
    ray: Ray = False,
    ray_address: RayAddress = None,
    results: Results = None,
    force: Annotated[bool, typer.Option(
        "--force", help="Rerun runs whose existing result is stale or invalid; the old file is "
                        "kept under <results>/history/.")] = False,
    deadline: Annotated[str | None, typer.Option(
        help="Start no run that cannot end by then, by the median wall time of its method's "
             "finished runs: a UTC clock time (HH:MM, the next one), an ISO date-time, or "
             "minutes from now (90 or 90m).")] = None,
    estimates_from: Annotated[Path | None, typer.Option(
        hidden=True, help="Results whose wall times estimate these runs (a reproduction's "
                          "reference).")] = None,
) -> None:
    """Plan the runs and execute the missing ones (finished runs are skipped, others resume).

    A run whose result file exists but is stale (the protocol, config or method source changed)
    or invalid is not rerun without ``--force``: the command names those files and exits with
    status 2. With ``--force`` each is moved to ``<results>/history/<UTC time>/`` when its
    replacement is written, so no result is ever lost.
    """
    from benchmark.results import load_result, task_score
    from benchmark.runner import execute, pending, plan, replaced

    provenance.check_device(device)  # a user error (exit 2) before any planning or data work
    from benchmark.files import check_output_dir
    suites = _split(suite) or paper_suites()
    seed_list = _seeds(_split(seeds))
    runs = []
    for s in suites:
        ms = _split(methods) or table_methods(s)
        runs += plan(profile, [s], ms, seeds=seed_list, tasks=_split(tasks))
    results = _results_root(results, runs)
    check_output_dir(results, "result files")  # read-only or full: said now, not hours in
    check_output_dir(paths.runs_root(), "run checkpoints")
    todo = pending(runs, results)
    typer.echo(f"{len(runs)} runs planned, {len(runs) - len(todo)} done, {len(todo)} to run"
               + _time_left(runs, todo, results, 1 if ray else workers, estimates_from))
    old = replaced(todo, results)
    if old and not force:
        for r, problems in old:
            typer.echo(f"{r.result_path(results)}: " + "; ".join(map(str, problems)), err=True)
        typer.echo(f"{len(old)} existing result file(s) above would be replaced; rerun with "
                   "--force to keep them under history/ and run again", err=True)
        raise typer.Exit(2)
    problems = fetch_datasets(profile, sorted({r.suite for r in todo}), workers)
    for problem in problems:
        typer.echo(f"dataset unavailable: {problem}", err=True)
    if problems:
        raise typer.Exit(1)
    from benchmark.runner.backends import RunFailures
    from benchmark.runner.plan import deadline_gate

    admit = None
    if deadline is not None:
        until = parse_deadline(deadline)
        typer.echo(f"deadline {dt.datetime.fromtimestamp(until, dt.UTC):%Y-%m-%d %H:%M} UTC: "
                   "a run starts only if its method's median wall time ends before it")
        admit = deadline_gate(runs, results, until)
    failed: RunFailures | None = None
    try:
        from benchmark.runner.plan import run_estimates

        execute(todo, workers=workers, results_root=results, ray=ray, ray_address=ray_address,
                threads=threads, device=device, admit=admit,
                estimates=run_estimates(runs, todo, results, estimates_from))
    except RunFailures as err:
        failed = err
    from benchmark.runner.plan import is_done

    held = 0
    for r in todo:  # where each result went, and what it scored
        path = r.result_path(results)
        if not is_done(r, results):  # not started (--deadline) or failed: its old file, if any,
            held += 1                # is not this command's result
            continue
        if path.exists():
            result = load_result(path)
            tasks = result.protocol["tasks"] if result.task is None else [result.task]
            scores = ", ".join(f"{t} {task_score(result, t):.2f}" for t in tasks)
            typer.echo(f"{r.key}: {scores} -> {path}")
    if held and deadline is not None:
        typer.echo(f"{held} run(s) not done: held back by the deadline or failed (named above)",
                   err=True)
    if failed is not None:
        typer.echo(str(failed), err=True)
        raise typer.Exit(1)


def _results_root(given: Path | None, runs: list) -> Path:
    """Where these runs' results go: `given`, else by whose methods they are.

    The reference baselines' results go to the results root (committed in a checkout); any
    other method's to the own-results root (`benchmark.paths.own_results_root`, never tracked),
    so that a researcher's results are theirs to check and submit. One command mixing both
    without ``--results`` is refused: the two go to different places.
    """
    if given is not None or os.environ.get(paths.RESULTS_VAR):
        return paths.results_root(given)
    from benchmark.agent import reference_methods

    reference = reference_methods()
    own = sorted({r.method for r in runs if reference.get(r.method) != r.target})
    if not own:
        return paths.results_root()
    if len(own) < len({r.method for r in runs}):
        raise typer.BadParameter(
            f"{', '.join(own)} {'is' if len(own) == 1 else 'are'} not a reference baseline: its "
            f"results go to {paths.own_results_root()}, the baselines' to "
            f"{paths.results_root()}; run them in two commands, or give --results",
            param_hint="--methods")
    return paths.own_results_root()


@app.command()
def tables(
    profile: Profile = DEFAULT_PROFILE,
    results: Results = None,
    out: Annotated[Path | None, typer.Option(
        help="Tables root; default: $REWARDLESS_TABLES, or leaderboard/tables in a checkout, "
             "or ./rewardless/tables.")] = None,
    curves: Annotated[bool, typer.Option(help=(
        "Also plot learning curves (PNG). Without, earlier curve PNGs in the output are "
        "removed (they would not match the new tables)."))] = True,
) -> None:
    """Render every table of both papers from existing results only.

    A result file that fails `benchmark.results.check` is named (stderr and ``rejected.md``) and
    left out; the other tables still render, and the command then exits with status 1.
    """
    from benchmark.files import check_output_dir
    from benchmark.tables.render import REJECTED, render

    out = paths.tables_root(out)
    check_output_dir(out, "tables")
    written = render(profile, paths.results_root(results), out, curves=curves)
    typer.echo(f"wrote {len(written)} files under {out / profile}")
    if any(p.name == REJECTED for p in written):
        typer.echo(f"some result files were rejected: see {out / profile / REJECTED}", err=True)
        raise typer.Exit(1)


def fetch_datasets(profile: str, suites: list[str], workers: int = 1) -> list[str]:
    """Make each suite's datasets present (download, or regenerate over `workers` processes).

    Returns the problems, one line per dataset that could not be made present.
    """
    from benchmark.data import get

    problems = []
    for suite in suites:
        p = protocol_mod.get(suite, profile)
        for dataset_id in dict.fromkeys(filter(None, (p.dataset_id, p.success_examples_id))):
            try:
                get(dataset_id, workers=max(1, workers), log=typer.echo)
            except Exception as err:  # a missing suite must not block the others
                problems.append(f"{dataset_id}: {type(err).__name__}: {err}")
    return problems


@app.command()
def reproduce(
    profile: Profile = DEFAULT_PROFILE,
    workers: Workers = 1,
    ray: Ray = False,
    ray_address: RayAddress = None,
    results: Annotated[Path | None, typer.Option(
        help="The reproduction's results root (never the committed one); its tables go beside "
             "it, in ../tables. Default: $REWARDLESS_REPRODUCE/results, or runs/reproduce/"
             "results in a checkout, or ./rewardless/reproduce/results.")] = None,
    reference: Annotated[Path | None, typer.Option(
        help="The results to compare with; default: the committed ones (as `run`'s default).")
    ] = None,
    quick: Annotated[bool, typer.Option(
        "--quick", help="Retrain only the quick slice of the committed cpu results "
                        "(benchmark.tables.compare.QUICK: door/drawer BC and Random, seed 0; "
                        "~6 min on 2 cores with the data cached) instead of every cell of "
                        "--profile.")] = False,
) -> None:
    """Retrain every run the paper tables need at `profile`, render them, compare with ours.

    ``--quick`` retrains a slice of the committed ``cpu`` results instead (the main job's
    default, `make reproduce-tables`): real numbers, compared cell by cell, in minutes.

    Runs go into a results folder of their own, never the committed one; finished runs found
    there (an earlier reproduction, or an interrupted one) are reused and listed as such. The
    tables are rendered beside that folder, with ``comparison.md``: per cell, the reproduced
    and the committed number and whether they agree within evaluation noise
    (`benchmark.tables.compare`).
    """
    from benchmark.runner import plan
    from benchmark.runner.plan import is_done
    from benchmark.tables import compare
    from benchmark.tables.scores import collect

    out_root = paths.reproductions_root()
    results = Path(results) if results is not None else out_root / "results"
    reference = paths.results_root(reference)
    if results.resolve() == reference.resolve():
        raise ValueError(f"--results {results} is the reference results folder; a reproduction "
                         "never writes into the results it is compared with")
    tables_out = results.parent / "tables"
    only = compare.QUICK if quick else None
    if only is not None:
        profile = only.profile
    committed = collect(reference, profile, strict=False)
    from benchmark.agent import methods

    installed = methods()  # the entry-point scan, once
    runs = []  # what the tables need, and every installed method the reference has results of
    if only is not None:
        runs = plan(profile, [only.suite], list(only.methods), seeds=list(only.seeds))
    for s in paper_suites() if only is None else []:
        ms = dict.fromkeys([*table_methods(s), *sorted(m for suite, m in committed.runs
                                                        if suite == s and m in installed)])
        runs += plan(profile, [s], list(ms))
    reused = [r.key for r in runs if is_done(r, results)]
    if reused:
        typer.echo(f"reusing {len(reused)} finished run(s) found in {results} (delete it to "
                   "retrain them): " + ", ".join(reused))
    failed = None
    seeds = [",".join(map(str, only.seeds))] if only is not None else None
    for s in sorted({r.suite for r in runs}):
        try:
            run(profile=profile, suite=[s], methods=sorted({r.method for r in runs
                                                            if r.suite == s}),
                seeds=seeds, tasks=None, workers=workers, threads=None, ray=ray,
                ray_address=ray_address, results=results, force=False,
                estimates_from=reference)
        except Exception as err:  # render and compare what exists, then report the failure
            failed = failed or err
    try:
        tables(profile=profile, results=results, out=tables_out, curves=True)
    except typer.Exit as err:
        failed = failed or err
    cells = compare.compare(collect(results, profile, strict=False), committed, only)
    path = compare.write(cells, tables_out, profile, results, reference, reused, only)
    typer.echo(compare.lead(cells, profile, only).replace("**", ""))
    verdicts = [c.verdict for c in cells]
    typer.echo(f"compared {len(cells)} cells with {reference}: "
               + ", ".join(f"{verdicts.count(v)} {v}" for v in sorted(set(verdicts)))
               + f" -> {path}")
    if failed is not None:
        typer.echo("some runs failed" + (f": {failed}" if str(failed) else " (listed above)"),
                   err=True)
        raise typer.Exit(1)


if __name__ == "__main__":
    app()
