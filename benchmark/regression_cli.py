"""``rewardless regression``: the command line of `benchmark.regression`.

Apart from the check itself so that the command line starts without it: `benchmark.regression`
builds its pydantic band models at import (~0.15 s), paid only by the commands that read bands.
"""

from __future__ import annotations

import json
import shlex
import subprocess
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from benchmark.files import write_atomic

if TYPE_CHECKING:
    from benchmark import regression as reg

app = typer.Typer(help="Regression check of the reference baselines (toy suite, ci profile).",
                  no_args_is_help=True)

BandsOption = Annotated[Path | None, typer.Option(
    "--bands", help="Band file; default: the checkout's leaderboard/regression/bands.json.")]
MethodsOption = Annotated[str | None, typer.Option(
    "--methods", help="Comma-separated methods; default: every reference baseline.")]
WorkersOption = Annotated[int, typer.Option(help="Parallel runs (the runner's worker pool).")]


def _methods(text: str | None) -> list[str] | None:
    return [m.strip() for m in text.split(",") if m.strip()] if text else None


def _provenance(bands: reg.BandFile, path: Path) -> str:
    hw = bands.hardware
    text = (f"made at code {bands.code_version} on {hw.get('cpu', '?')} ({hw.get('cores', '?')} "
            f"cores), {bands.made_at}, by `{bands.command}`")
    change = last_change(path)
    return text + (f"; last committed in {change}" if change else "")


def last_change(path: Path) -> str | None:
    """``<commit> <date> <subject>`` of the last commit that changed `path`, if git knows it."""
    try:
        out = subprocess.run(["git", "log", "-1", "--format=%h %cs %s", "--", Path(path).name],
                             cwd=Path(path).parent, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


@app.command("check")
def check_command(
    seeds: Annotated[str | None, typer.Option(
        help="Seeds to run, e.g. 0,1 or 0-4; default: the check's, 0,1.")] = None,
    methods: MethodsOption = None,
    workers: WorkersOption = 2,
    bands: BandsOption = None,
    results: Annotated[Path | None, typer.Option(
        help="Keep the runs' result files here (default: a temporary folder).")] = None,
    json_out: Annotated[Path | None, typer.Option(
        "--json", help="Also write the report as JSON to this file.")] = None,
    verbose: Annotated[bool, typer.Option("--verbose", help="List every value checked.")] = False,
) -> None:
    """Retrain the baselines at the ci profile and compare them with the committed bands.

    Exit status 0: every value in its band; 1: some are not (one line each: method, seed,
    metric, expected band, got); 2: the band file or an argument is unusable.
    """
    from benchmark import regression as reg

    path = bands or reg.default_bands_file()
    file = reg.read_bands(path)
    seed_list = reg.parse_seeds(seeds) if seeds is not None else list(reg.CHECK_SEEDS)
    typer.echo(f"regression check: {reg.SUITE}/{reg.PROFILE}, seeds "
               f"{','.join(map(str, seed_list))}, bands {path}\n  ({_provenance(file, path)})")
    report = reg.check(path, _methods(methods), seed_list, workers, results)
    if json_out is not None:
        write_atomic(json_out, json.dumps(report.to_dict(), indent=1) + "\n")
    failed = {f.method for f in report.failures}
    if verbose:
        _print_values(file, report)
    for name in report.methods:
        if name not in failed:
            n = len(file.methods[name].metrics) if name in file.methods else 0
            typer.echo(f"ok    {name:<17} {n} metrics x {len(seed_list)} seeds in their bands")
    if report.failures:
        typer.echo(f"\n      {'method':<17} {'seed':>4}  {'metric':<28} expected band / got")
        for f in report.failures:
            typer.echo(f"FAIL  {f}")
        typer.echo(f"\nregression check FAILED: {len(report.failures)} failure(s) in "
                   f"{', '.join(sorted(failed))} ({report.checked} values checked, runs "
                   f"{report.wall_time_s:.0f} s). {reg.UPDATE_HINT}")
        raise typer.Exit(1)
    typer.echo(f"regression check passed: {report.checked} values of {len(report.methods)} "
               f"methods in their bands (runs {report.wall_time_s:.0f} s)")


def _print_values(file: reg.BandFile, report: reg.CheckReport) -> None:
    """Every band of the checked methods and what each seed gave (``--verbose``)."""
    for name in report.methods:
        mb = file.methods.get(name)
        runs = report.measured.get(name, {})
        for metric, b in sorted(mb.metrics.items()) if mb else []:
            got = "  ".join(f"seed {s}: {reg.value_text(r.get(metric))}"
                            for s, r in sorted(runs.items()))
            typer.echo(f"      {name:<17} {metric:<28} [{reg.fmt(b.lo)}, {reg.fmt(b.hi)}]  "
                       f"{got}")


@app.command("update")
def update_command(
    seeds: Annotated[str, typer.Option(help="Seeds to make the bands from, e.g. 0-4.")],
    methods: MethodsOption = None,
    workers: WorkersOption = 2,
    bands: BandsOption = None,
) -> None:
    """Remake the bands from fresh runs, print them and what moved, and rewrite the band file.

    Commit the file with a message that says why the bands moved: they never move silently.
    """
    from benchmark import regression as reg

    path = bands or reg.default_bands_file()
    args = ["--seeds", seeds, *(["--methods", methods] if methods else []),
            "--workers", str(workers), *(["--bands", str(bands)] if bands else [])]
    command = "rewardless regression update " + shlex.join(args)
    try:
        new, diff = reg.update(path, reg.parse_seeds(seeds), _methods(methods), workers, command)
    except reg.RunsFailed as err:
        typer.echo(str(err), err=True)
        raise typer.Exit(1) from None
    for name, mb in new.methods.items():
        for metric, b in sorted(mb.metrics.items()):
            values = " ".join(reg.fmt(v) for v in b.values.values())
            typer.echo(f"{name:<17} {metric:<28} [{reg.fmt(b.lo)}, {reg.fmt(b.hi)}]  "
                       f"seeds: {values}")
    typer.echo("\nchanges:" if diff else "\nno band moved")
    for line in diff:
        typer.echo(f"  {line}")
    typer.echo(f"\nwrote {path} (runs {new.wall_time_s:.0f} s). Commit it with a message that "
               "says why the bands moved.")
