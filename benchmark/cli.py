"""The ``rewardless`` command line."""

from __future__ import annotations

import errno
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    DownloadColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
    TransferSpeedColumn,
)
from rich.table import Table

from benchmark.errors import RewardlessError
from benchmark.regression_cli import app as regression_app

app = typer.Typer(help="Rewardless: reproducible offline RL without rewards.", no_args_is_help=True)
datasets_app = typer.Typer(
    help="List, generate, download and verify datasets.", no_args_is_help=True
)
app.add_typer(datasets_app, name="datasets")
leaderboard_app = typer.Typer(help="Build the static leaderboard site.", no_args_is_help=True)
app.add_typer(leaderboard_app, name="leaderboard")
submit_app = typer.Typer(help="Check and add outside submissions.", no_args_is_help=True)
app.add_typer(submit_app, name="submit")
results_app = typer.Typer(help="Check result files.", no_args_is_help=True)
app.add_typer(results_app, name="results")
app.add_typer(regression_app, name="regression")


def _mount_runner() -> None:
    # Experiments and tables live in benchmark.runner; mounted here as top-level commands.
    from benchmark.runner import cli as runner_cli

    app.command("run")(runner_cli.run)
    app.command("tables")(runner_cli.tables)
    app.command("reproduce")(runner_cli.reproduce)


_mount_runner()
console = Console(stderr=True)

OutOption = Annotated[
    Path | None, typer.Option("--out", help="Root folder to use instead of the cache.")
]


def _fail(exc: RewardlessError | ValueError) -> None:
    console.print(f"[red]error:[/red] {exc}", highlight=False, soft_wrap=True)
    raise typer.Exit(2)


@datasets_app.command("list")
def datasets_list(
    as_json: Annotated[bool, typer.Option("--json", help="One JSON object per dataset.")] = False,
) -> None:
    """List every dataset version with its kind, size and whether it is in the cache.

    On a terminal: a table. Piped or redirected: a header line of column names, then one
    tab-separated line per dataset with whole ids (``--json``: JSON lines), for scripts.
    """
    import json

    from benchmark.data import available_ids, dataset_dir, get_spec
    from benchmark.data.catalog import reference_manifest

    rows = []
    for did in available_ids():
        spec = get_spec(did)
        ref = reference_manifest(did)
        rows.append({
            "id": did, "kind": spec.kind, "domain": spec.domain,
            "episodes": sum((g.episodes or g.examples or 0) for g in spec.groups),
            "transitions": ref.fingerprint.transitions if ref else None,
            "cached": (dataset_dir(did) / "manifest.json").is_file(),
        })
    if as_json:
        for row in rows:
            typer.echo(json.dumps(row))
        return
    if not sys.stdout.isatty():  # a header line, then one line per dataset
        typer.echo("\t".join(rows[0]) if rows else "id")
        for r in rows:
            typer.echo("\t".join(str(r[k]) for k in r))
        return
    table = Table("id", "kind", "domain", "episodes/examples", "reference", "cached")
    for r in rows:
        ref_text = f"{r['transitions']:,} transitions" if r["transitions"] is not None else "-"
        table.add_row(r["id"], r["kind"], r["domain"], f"{r['episodes']:,}", ref_text,
                      "yes" if r["cached"] else "no")
    Console().print(table)


@datasets_app.command("info")
def datasets_info(dataset_id: str) -> None:
    """Show a dataset's spec, card summary and reference fingerprint."""
    from benchmark.data import get_spec
    from benchmark.data.catalog import reference_manifest

    try:
        spec = get_spec(dataset_id)
    except RewardlessError as exc:
        _fail(exc)
    out = Console()
    out.print(f"[bold]{spec.id}[/bold] ({spec.kind}, domain {spec.domain}, images={spec.images})")
    if spec.description:
        out.print(spec.description)
    table = Table("task", "episodes/examples", "behaviours")
    for g in spec.groups:
        mix = ", ".join(f"{b.weight:g}x {b.to_behaviour().name}" for b in g.behaviours)
        table.add_row(g.task, str(g.episodes or g.examples), mix)
    out.print(table)
    ref = reference_manifest(dataset_id)
    if ref:
        fp = ref.fingerprint
        out.print(
            f"reference: {fp.episodes:,} episodes, {fp.transitions:,} transitions, "
            f"{ref.total_bytes / 1e6:.1f} MB in {len(ref.files)} files"
        )
        for task, st in fp.per_task.items():
            out.print(f"  {task}: {st.episodes} episodes, success rate {st.success_rate:.1%}")
    card = spec.folder / "card.md"
    if card.is_file():
        out.print(f"card: {card}")


def _shard_progress() -> Progress:
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        disable=not console.is_terminal,  # a log gets `_step` lines, not redraws
    )


def _step(label: str, done: int, total: int, name: str) -> None:
    """One plain progress line per finished file, where stderr is a log, not a terminal."""
    if not console.is_terminal:
        console.print(f"{label}: {done}/{total} files ({name})", highlight=False)


@datasets_app.command("generate")
def datasets_generate(
    dataset_id: str,
    workers: Annotated[int, typer.Option(help="Worker processes.")] = 1,
    out: OutOption = None,
    publish: Annotated[
        bool, typer.Option(help="Copy the manifest to datasets/ as the committed reference.")
    ] = False,
) -> None:
    """Generate a dataset from its spec (resumes an interrupted generation)."""
    from benchmark.data import generate
    from benchmark.data.catalog import publish_reference, verify

    try:
        with _shard_progress() as progress:
            bar = progress.add_task(f"generating {dataset_id}", total=None)

            def on_shard(name: str, done: int, total: int) -> None:
                progress.update(bar, completed=done, total=total)
                _step(f"generating {dataset_id}", done, total, name)

            manifest = generate(dataset_id, out=out, workers=workers, on_shard=on_shard)
        report = verify(dataset_id, root=out)
        console.print(
            f"{dataset_id}: {manifest.fingerprint.transitions:,} transitions in "
            f"{manifest.generation_seconds}s; verify: {'ok' if report.ok else 'FAILED'}"
        )
        for line in report.problems + report.notes:
            console.print(f"  {line}")
        if publish:
            console.print(
                f"reference manifest written to {publish_reference(dataset_id, root=out)}"
            )
        if not report.ok:
            raise typer.Exit(1)
    except RewardlessError as exc:
        _fail(exc)


@datasets_app.command("get")
def datasets_get(
    dataset_ids: Annotated[list[str], typer.Argument(help="One or more dataset ids.")],
    workers: Annotated[int, typer.Option(help="Worker processes if regenerating.")] = 1,
    out: OutOption = None,
) -> None:
    """Download a dataset from a mirror when one is configured and reachable, else regenerate."""
    from benchmark.data import get

    for dataset_id in dataset_ids:
        try:
            with Progress(
                TextColumn("{task.description}"),
                BarColumn(),
                DownloadColumn(),
                TransferSpeedColumn(),
                TimeRemainingColumn(),
                console=console,
                disable=not console.is_terminal,
            ) as progress, _shard_progress() as shards:
                # Two counters, each in its own unit: bytes downloaded, files generated.
                dl = progress.add_task(f"downloading {dataset_id}", total=None)
                gen = shards.add_task(f"generating {dataset_id}", total=None)

                def on_shard(name: str, done: int, total: int, gen=gen, did=dataset_id) -> None:
                    shards.update(gen, completed=done, total=total)
                    _step(f"generating {did}", done, total, name)

                manifest = get(
                    dataset_id,
                    root=out,
                    workers=workers,
                    on_bytes=lambda n, dl=dl: progress.advance(dl, n),
                    on_shard=on_shard,
                    log=progress.console.print,
                )
            console.print(f"{dataset_id}: ready, {manifest.fingerprint.transitions:,} transitions")
        except RewardlessError as exc:
            _fail(exc)


@datasets_app.command("verify")
def datasets_verify(
    target: Annotated[str, typer.Argument(help="A dataset id, a dataset folder or an .mcap file.")],
    out: OutOption = None,
) -> None:
    """Check sha256 of every file, that each file parses, and the fingerprint."""
    from benchmark.data import verify

    try:
        report = verify(target, root=out)
    except RewardlessError as exc:
        _fail(exc)
    for line in report.notes:
        console.print(f"  {line}")
    for line in report.problems:
        console.print(f"  [red]{line}[/red]")
    console.print(f"{target}: {'[green]ok[/green]' if report.ok else '[red]FAILED[/red]'}")
    if not report.ok:
        raise typer.Exit(1)


@datasets_app.command("montage")
def datasets_montage(
    dataset_id: str,
    png: Annotated[
        Path | None, typer.Option(help="Output PNG (default: the dataset's card folder).")
    ] = None,
    out: OutOption = None,
) -> None:
    """Draw start and success frames of each task of an image dataset (for its card)."""
    from benchmark.data import get_spec
    from benchmark.data.montage import save_montage

    try:
        target = png or get_spec(dataset_id).folder / "montage.png"
        console.print(f"montage written to {save_montage(dataset_id, target, root=out)}")
    except RewardlessError as exc:
        _fail(exc)


@datasets_app.command("export")
def datasets_export(
    dataset_id: str,
    format: Annotated[str, typer.Option("--format", help="npz or minari.")],
    view: Annotated[
        str, typer.Option(help="unlabeled, labeled, labeled:TASK or oracle.")
    ] = "labeled",
    out: Annotated[Path | None, typer.Option(
        "--out", help="npz: the folder to write into (default: the working directory). minari: "
        "the Minari datasets root (default: $MINARI_DATASETS_PATH, else ~/.minari/datasets).")
    ] = None,
    images: Annotated[bool, typer.Option(help="Include the image frames (npz).")] = False,
    force: Annotated[bool, typer.Option(help="Replace an export of the same name.")] = False,
    cache: Annotated[Path | None, typer.Option(
        help="Data cache root holding the dataset (default: $REWARDLESS_DATA).")] = None,
) -> None:
    """Write a dataset's view for other libraries: a D4RL-style .npz or a Minari dataset.

    npz: <ns>-<name>-<view>-vN.npz (observations, actions, rewards, next_observations,
    terminals, timeouts, task_ids, ...) and a .json sidecar naming the dataset, its content
    sha256, the view and the Rewardless version. minari: the dataset
    rewardless/<ns>/<name>-<view>-vN (minari.load_dataset). Rewards are NaN where the view carries
    no label. The dataset must be in the cache (`rewardless datasets get ID`).
    """
    from benchmark.export import export

    try:
        done = export(dataset_id, format, view=view, out=out, images=images, root=cache,
                      force=force)
    except (RewardlessError, ValueError) as exc:
        _fail(exc)
    console.print(f"{dataset_id} ({view}): {done.episodes:,} episodes, {done.transitions:,} "
                  f"transitions -> {done.path}", highlight=False, soft_wrap=True)
    if done.format == "minari":
        console.print(f"load it with minari.load_dataset({done.name!r})"
                      + ("" if out is None else f" and MINARI_DATASETS_PATH={out}"),
                      highlight=False, soft_wrap=True)


ResultsOption = Annotated[Path | None, typer.Option(
    "--results", help="Results root; default: $REWARDLESS_RESULTS, or leaderboard/results in a "
                      "checkout, or ./rewardless/results.")]
SubmissionsOption = Annotated[Path | None, typer.Option(
    "--submissions", help="Submissions root; default: $REWARDLESS_SUBMISSIONS, or "
                          "leaderboard/submissions in a checkout, or ./rewardless/submissions.")]
SiteOption = Annotated[Path | None, typer.Option(
    "--out", help="Site folder; default: $REWARDLESS_SITE, or leaderboard/site in a checkout, "
                  "or ./rewardless/site.")]


@app.command("filmstrip")
def filmstrip_command(
    method: Annotated[str, typer.Option(help="Method (registry name or module:factory).")],
    suite: Annotated[str, typer.Option(help="Suite.")] = "multimodal",
    profile: Annotated[str, typer.Option(help="Profile of the run.")] = "cpu",
    seed: Annotated[int, typer.Option(help="Training seed of the run.")] = 0,
    tasks: Annotated[str | None, typer.Option(help="Comma-separated tasks (default all).")] = None,
    frames: Annotated[int, typer.Option(help="Frames per episode strip.")] = 8,
    png: Annotated[Path | None, typer.Option(
        help="Output PNG; default: beside the profile's tables, "
             "filmstrip_<suite>_<method>_seed<seed>.png.")] = None,
    results: Annotated[Path | None, typer.Option(help="Results root of the run.")] = None,
    runs: Annotated[Path | None, typer.Option(
        help="Checkpoints root holding its final agent under final/ (default "
             "$REWARDLESS_RUNS, runs/checkpoints in a checkout).")] = None,
) -> None:
    """Strips of frames of a finished run's best and worst evaluation episode, per task (PNG)."""
    from benchmark import paths
    from benchmark.agent import load_method
    from benchmark.filmstrip import filmstrip

    try:
        name = load_method(method).name
        target = png or (paths.tables_root() / profile /
                         f"filmstrip_{suite}_{name}_seed{seed}.png")
        written = filmstrip(profile, suite, method, seed, target,
                            tasks.split(",") if tasks else None, frames, results, runs)
        console.print(f"filmstrip written to {written}")
    except (RewardlessError, ValueError) as exc:
        _fail(exc)


def _build_site(results: Path | None, submissions: Path | None, out: Path | None) -> int:
    """Build the site; report where; 1 when some result files were left out, else 0."""
    from benchmark import paths
    from benchmark.files import check_output_dir
    from benchmark.tables.site import build

    site = paths.site_root(out)
    check_output_dir(site.parent, "the site")  # built beside it, then renamed into place
    built = build(paths.results_root(results), site, paths.submissions_root(submissions))
    typer.echo(f"wrote {len(built.files)} files; open {site / 'index.html'}")
    for path, problems in sorted(built.rejected.items()):
        typer.echo(f"{path}: rejected: " + "; ".join(map(str, problems)), err=True)
    return 1 if built.rejected else 0


@leaderboard_app.command("build")
def leaderboard_build(
    results: ResultsOption = None,
    submissions: SubmissionsOption = None,
    out: SiteOption = None,
) -> None:
    """Render the static leaderboard site from validated results and submissions only.

    One page per suite and profile (sortable leaderboard, learning curves, provenance), the
    paper tables beside the published values, and the scores as JSON. A result file that fails
    `benchmark.results.check` is named and left out; the command then exits with status 1.
    """
    code = _build_site(results, submissions, out)
    if code:
        raise typer.Exit(code)


def _report_bundle(path: Path) -> str:
    """Print every problem of the bundle at `path`, one line each; exit 2 if any; its method."""
    from benchmark.submission import check_bundle, result_files

    meta, problems = check_bundle(path)
    for p in problems:
        typer.echo(f"{path / p.file if p.file != '.' else path}: {p.message}", err=True)
    if problems or meta is None:
        typer.echo(f"{path}: {len(problems)} problem(s); nothing was added", err=True)
        raise typer.Exit(2)
    typer.echo(f"{path}: ok, {len(result_files(path))} result files of {meta.method!r}")
    return meta.method


@submit_app.command("check")
def submit_check(
    path: Annotated[Path, typer.Argument(help="The bundle: submission.toml + result files.")],
) -> None:
    """Check a submission bundle: every result valid and current, metadata complete.

    Each problem is one line naming its file; exit status 2 if there is any.
    """
    _report_bundle(path)


@submit_app.command("pack")
def submit_pack(
    path: Annotated[Path, typer.Argument(help="The bundle: submission.toml + result files.")],
) -> None:
    """Copy into a bundle its runs' final agents (from the runs root) and its method's source.

    With them, `submit verify` (anyone's, after `submit add`) can replay each agent's final
    evaluation against its result (`benchmark.verify`).
    """
    from benchmark.verify import pack

    written = pack(path)
    typer.echo(f"{path}: {len(written)} file(s) added (agents/, source/); now `rewardless submit "
               f"verify {path}`")


@submit_app.command("verify")
def submit_verify(
    path: Annotated[Path, typer.Argument(help="A bundle or an accepted submission folder.")],
    workers: Annotated[int, typer.Option(min=1, help="Files replayed at once.")] = 1,
) -> None:
    """Replay each result's final evaluation with the submitted agent and code, episode by episode.

    Each file is verified, failed (why) or unverified (no agent); the outcomes go to
    verification.json in the folder, which the site shows. Runs the submission's code: do it in
    a sandbox. Exit status 1 if any file failed.
    """
    from benchmark.verify import FAILED, verify

    outcomes = verify(path, workers=workers)
    for rel, o in outcomes.items():
        typer.echo(f"{rel}: {o['status']}" + (f": {o['detail']}" if o["status"] != "verified"
                                               else ""))
    counts = [o["status"] for o in outcomes.values()]
    typer.echo(", ".join(f"{counts.count(k)} {k}" for k in sorted(set(counts))) or "no results",
               err=True)
    if FAILED in counts:
        raise typer.Exit(1)


@results_app.command("check")
def results_check(
    paths_: Annotated[list[Path] | None, typer.Argument(
        metavar="[PATH]...", help="Result files or folders of them (seed*.json, searched "
                                  "below); default: the results root.")] = None,
) -> None:
    """Check result files as the tables do: each file's problems, one line each.

    A file is current when it validates, its protocol, config, method source and numerics are
    today's, and its datasets' content ids are their committed references' (`results.check`).
    Exit status 1 if any file has a problem (stale files included), 0 when all are current.
    """
    from benchmark import paths
    from benchmark.results import check_file

    targets = paths_ or [paths.results_root()]
    files: list[Path] = []
    for target in targets:
        if target.is_dir():
            files += sorted(target.rglob("seed*.json"))
        elif target.is_file():
            files.append(target)
        else:
            raise FileNotFoundError(f"{target}: no such file or folder")
    bad = 0
    for path in files:
        _, problems = check_file(path)
        if problems:
            bad += 1
            typer.echo(f"{path}: " + "; ".join(map(str, problems)))
    typer.echo(f"{len(files)} result file(s), {len(files) - bad} current, {bad} with problems",
               err=True)
    if bad:
        raise typer.Exit(1)


@submit_app.command("add")
def submit_add(
    path: Annotated[Path, typer.Argument(help="The bundle: submission.toml + result files.")],
    submissions: SubmissionsOption = None,
    results: ResultsOption = None,
    out: SiteOption = None,
) -> None:
    """Check a bundle, copy it to <submissions>/<method>/ (atomically), rebuild the site."""
    from benchmark import paths
    from benchmark.submission import add

    _report_bundle(path)
    dest = add(path, paths.submissions_root(submissions), paths.results_root(results))
    typer.echo(f"added {dest}")
    code = _build_site(results, submissions, out)
    if code:
        raise typer.Exit(code)


#: Exceptions that mean "the user asked for something that does not exist or is malformed":
#: an unknown suite, profile, method or dataset, a bad seed list, a malformed file. They are shown
#: as one plain message (exit status 2); anything else is a bug and keeps its traceback.
USER_ERRORS = (RewardlessError, KeyError, ValueError, FileNotFoundError)
#: A write the machine refused (exit 1, a plain message): full disk or quota, read-only, denied.
MACHINE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM})

EXIT_CODES = """Exit status: 0 done; 1 done, but some runs failed or some result files were rejected
(each named above); 2 a user error (unknown name, bad argument, malformed file; the message says
which and what to do; --debug shows the traceback); 130 interrupted."""


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``rewardless`` and ``python -m benchmark.cli``; returns the exit status.

    ``--debug`` anywhere on the command line shows the full traceback of a user error.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    args = [a for a in args if a != "--debug"]
    try:
        code = app(args=args, prog_name="rewardless", standalone_mode=False)
    except typer.Exit as exc:
        return exc.exit_code
    except (typer.Abort, KeyboardInterrupt):
        console.print("interrupted")
        return 130
    except typer.TyperException as exc:  # bad usage: the parser's own message
        if not hasattr(exc, "show"):
            raise
        exc.show()
        return int(getattr(exc, "exit_code", 2))
    except USER_ERRORS as exc:
        if debug:
            raise
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        console.print(f"[red]error:[/red] {message}", highlight=False, soft_wrap=True)
        console.print("(rewardless ... --debug shows the traceback)", highlight=False)
        return 2
    except OSError as exc:  # the machine: a full disk, a read-only or forbidden folder
        if debug or exc.errno not in MACHINE_ERRNOS:
            raise
        where = f"{exc.filename}: " if exc.filename else ""
        console.print(f"[red]error:[/red] {where}{exc.strerror} (nothing half-written is "
                      "left; free space or choose another folder, then run again)",
                      highlight=False, soft_wrap=True)
        return 1
    return code if isinstance(code, int) else 0


app.info.epilog = EXIT_CODES


if __name__ == "__main__":
    sys.exit(main())
