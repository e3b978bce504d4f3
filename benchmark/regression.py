"""The regression check of the reference baselines: retrain them small, compare with bands.

    rewardless regression check [--seeds 0,1] [--methods bc,uds] [--workers 2] [--bands FILE]
    rewardless regression update --seeds 0-4 [--methods ...] [--workers 2] [--bands FILE]

``check`` retrains every reference baseline (the methods the installed ``baselines`` package
registers) on the toy suite at the ``ci`` profile (`benchmark.envs.toy`: 1000 updates with the
small configs of ``baselines/configs/toy-ci.toml``) through the ordinary runner, in a temporary
results folder, and compares each run with the committed bands (``leaderboard/regression/
bands.json``): the success rate of each task over the scored checkpoints, and the learner
statistics of `STATISTICS` that the method reports, read from the final checkpoint's ``train``
scalars (the mean of each ``update()`` key over the last 200 updates). It fails (exit status 1)
with one line per value outside its band: method, seed, metric, expected band, got.

A score alone is too coarse on the toy suite: with its rewards zeroed, No Sharing's CQL still
imitates the data (its conservative term pushes the data actions up) and scores 1.0, and UDS with
shared rows left under their source task's indicator scores 1.0 too. The statistics catch what
the score misses; `STATISTICS` says which mutation of the learners each one was measured to
expose (``tests/test_regression_mutations.py`` injects them and asserts the check fails).

``update`` makes the bands from fresh runs of several seeds (`band`: the seeds' range, widened by
the larger of that range, a quarter of the median's size and a floor; success rates clipped to
[0, 1]), prints them and their difference from the previous file, and rewrites the file
atomically with its provenance: seeds, code version, packages, machine, the command. The bands
never move silently: the file changes only through ``update``, and the commit that changes it says
why. A method or statistic without a band, a band of a method that is no longer registered, and a
protocol or method config that changed since the bands were made are failures of the check, so a
change of the ci setup cannot pass against stale bands either.

Every run uses one torch thread, whatever the worker count, so a run's numbers do not depend on
``--workers``; on the machine and code that made the bands, the check reproduces their seeds'
values exactly. Elsewhere (another CPU, another BLAS) they drift within the seed-to-seed spread
that the bands are widened by.
"""

from __future__ import annotations

import datetime as dt
import json
import statistics
import tempfile
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, ValidationError

from benchmark import paths
from benchmark import protocol as protocol_mod
from benchmark.errors import RewardlessError
from benchmark.files import write_atomic

#: The suite and profile the check trains at.
SUITE, PROFILE = "toy", "ci"

#: The seeds the check runs by default (the bands are made from all of the protocol's seeds).
CHECK_SEEDS = (0, 1)

#: Where the bands live in a checkout.
BANDS_FILE = Path("leaderboard") / "regression" / "bands.json"

SCHEMA_VERSION = 1

#: Torch threads per run, whatever the worker count (numbers independent of ``--workers``).
THREADS = 1

#: The learner statistics that get bands when a method reports them (its final checkpoint's
#: ``train`` scalars), each with what it was measured to expose (toy, ci, seed 0; normal values
#: from seeds 0-5). A statistic is listed only where a mutation moved it far outside the seeds'
#: spread; noisier ones would only make the check flaky.
STATISTICS: dict[str, str] = {
    "critic/q_mean": "Q at the data actions: rewards zeroed gave -0.6 (No Sharing, normally "
                     "7.2; UDS 3.8) while No Sharing still scored 1.0",
    "critic/cql_gap": "the conservative gap: its sign flipped, RCE's logit gap grew to 1.8e3 "
                      "(normally 2.0)",
    "actor/entropy": "the policy's entropy: with the actor never stepped it stays at its "
                     "initial 1.26 (normally -0.3 to 0.3)",
    "actor/bc_mse": "BC's loss: with the policy never stepped 0.65 (normally 0.35)",
    "reward/own_mean": "the training reward of own rows: rewards zeroed gave 0 (normally 0.65)",
    "reward/shared_mean": "the training reward of shared rows: with shared rows under their "
                          "source task's indicator Reward Predictor's classifier gave them 0.66 "
                          "(normally 0.004)",
    "sharing/q_shared_minus_own": "Q of shared minus own rows: with shared rows under their "
                                  "source task's indicator UDS gave 0.003 (normally -6.0)",
    "sharing/weight_shared_mean": "CDS/CUDS's sharing weight of shared rows: same mutation, "
                                  "0.41 (normally 0.26)",
    "critic/c_data_mean": "RCE's classifier at the data: same mutation 0.08, actor never "
                          "stepped 0.01, conservative sign flipped 0.95 (normally 0.37-0.42)",
    "critic/c_success_mean": "RCE's classifier at the success examples: same mutations 0.12, "
                             "0.002, 0.998 (normally 0.54-0.63)",
    "critic/conservative_gap": "CEBORL's term (a), C at uniform actions minus C at the data "
                               "actions: with its sign flipped 0.0003 (normally -0.12), "
                               "where only the entropy moved otherwise, and barely (1.35)",
}

#: How a band is widened beyond the seeds' range (`band`); recorded in the band file.
RULE = {
    "spread_factor": 1.0,     # pad >= the seeds' own range (another machine drifts about that)
    "relative_pad": 0.25,     # pad >= a quarter of |median| (statistics only)
    "statistic_floor": 0.05,  # pad >= this for statistics
    "success_floor": 0.2,     # pad >= 4 of a task score's 20 episodes
}

UPDATE_HINT = ("If the change is intended, remake the bands (rewardless regression update "
               "--seeds 0-4 --workers 2) and say why in the commit message.")


class BandFileError(RewardlessError):
    """The band file is missing, malformed or of an unknown schema version."""


class RunsFailed(RewardlessError):
    """Runs of an update failed or gave non-finite values: no band is made from a broken run."""


# ------------------------------------------------------------------------------------- the file


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Band(_Strict):
    """The accepted range of one metric of one method, and the per-seed values it was made from.

    Attributes:
        lo: Lowest accepted value.
        hi: Highest accepted value.
        values: Seed -> the value its run gave.
    """

    lo: float
    hi: float
    values: dict[int, float]

    def contains(self, value: float) -> bool:
        """Whether `value` lies in [lo, hi]."""
        return self.lo <= value <= self.hi


class MethodBands(_Strict):
    """The bands of one method and where they came from.

    Attributes:
        target: ``module:factory`` of the method.
        config_hash: Hash of the config it ran with (`benchmark.agent.config_hash`).
        seeds: The seeds its bands were made from.
        code_version: Code version of those runs.
        made_at: UTC time of the update.
        metrics: Metric name (``success/<task>`` or a `STATISTICS` key) -> band.
    """

    target: str
    config_hash: str
    seeds: list[int]
    code_version: str
    made_at: str
    metrics: dict[str, Band]


class BandFile(_Strict):
    """``leaderboard/regression/bands.json``: written by `update`, never by hand.

    Attributes:
        schema_version: `SCHEMA_VERSION`.
        note: What the file is and how it changes.
        suite: `SUITE`.
        profile: `PROFILE`.
        protocol_hash: Hash of the protocol the bands were made at.
        command: The command of the last update.
        code_version: Code version of the last update.
        made_at: UTC time of the last update.
        packages: Package versions of the last update.
        hardware: Machine of the last update.
        torch_threads: Torch threads per run.
        wall_time_s: Wall time of the last update's runs.
        rule: `RULE` at the last update.
        methods: Method name -> its bands.
    """

    schema_version: Literal[1]
    note: str
    suite: str
    profile: str
    protocol_hash: str
    command: str
    code_version: str
    made_at: str
    packages: dict[str, str]
    hardware: dict[str, str | int]
    torch_threads: int
    wall_time_s: float
    rule: dict[str, float]
    methods: dict[str, MethodBands]


NOTE = ("Regression bands of the reference baselines (benchmark/regression.py), made by "
        "`rewardless regression update` from the seeds named here; never edit by hand. The "
        "commit that changes this file says why the bands moved.")


def default_bands_file() -> Path:
    """The checkout's band file.

    Raises:
        BandFileError: Not running from a checkout (pass the file explicitly).
    """
    root = paths.checkout()
    if root is None:
        raise BandFileError("no checkout, so no default band file: pass --bands FILE")
    return root / BANDS_FILE


def read_bands(path: Path) -> BandFile:
    """The band file at `path`, validated.

    Raises:
        BandFileError: Missing, not JSON, an unknown schema version or a malformed field; the
            message names the file and the problem.
    """
    try:
        raw = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise BandFileError(f"{path}: no band file; make one with `rewardless regression "
                            "update --seeds 0-4`") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise BandFileError(f"{path}: cannot be read as JSON ({err})") from None
    if isinstance(raw, dict) and raw.get("schema_version") != SCHEMA_VERSION:
        raise BandFileError(f"{path}: schema_version {raw.get('schema_version')!r} is not "
                            f"{SCHEMA_VERSION}, the one this code reads")
    try:
        return BandFile.model_validate(raw)
    except ValidationError as err:
        problems = "; ".join(f"{'.'.join(map(str, e['loc'])) or '<file>'}: {e['msg']}"
                             for e in err.errors())
        raise BandFileError(f"{path}: malformed band file: {problems}") from None


def write_bands(path: Path, bands: BandFile) -> None:
    """Write `bands` to `path` atomically (temp file + rename), as sorted, indented JSON."""
    text = json.dumps(bands.model_dump(mode="json"), indent=1, sort_keys=True)
    write_atomic(Path(path), text + "\n")


# ------------------------------------------------------------------------------------- metrics

#: One run's metrics: name -> value (None: the run reported a non-finite value).
Metrics = dict[str, float | None]


def metrics_of(result: Any) -> Metrics:
    """The metrics of one `benchmark.results.RunResult`: each task's score and the statistics.

    ``success/<task>``: success rate over the scored checkpoints x evaluation episodes;
    every `STATISTICS` key the final checkpoint's ``train`` scalars hold, as recorded.
    """
    from benchmark.results import task_score

    tasks = result.protocol["tasks"] if result.task is None else [result.task]
    out: Metrics = {f"success/{t}": task_score(result, t) for t in tasks}
    train = result.checkpoints[-1].train
    out.update({k: train[k] for k in STATISTICS if k in train})
    return out


def band(metric: str, values: Sequence[float]) -> tuple[float, float]:
    """The band of `metric` from its per-seed `values`: their range, widened by `RULE`.

    pad = max(spread_factor * (max - min), relative_pad * |median|, floor) for a statistic and
    max(spread_factor * (max - min), success_floor) for a success rate, which is then clipped
    to [0, 1].
    """
    lo, hi = min(values), max(values)
    if metric.startswith("success/"):
        pad = max(RULE["spread_factor"] * (hi - lo), RULE["success_floor"])
        return max(0.0, round(lo - pad, 6)), min(1.0, round(hi + pad, 6))
    pad = max(RULE["spread_factor"] * (hi - lo),
              RULE["relative_pad"] * abs(statistics.median(values)), RULE["statistic_floor"])
    return round(lo - pad, 6), round(hi + pad, 6)


def method_bands(target: str, config_hash: str, runs: dict[int, Metrics], code_version: str,
                 made_at: str) -> MethodBands:
    """The bands of one method from its runs (seed -> metrics).

    Raises:
        ValueError: A run lacks a metric the others have, or reported a non-finite value: no
            band can be made from a broken run.
    """
    names = sorted({m for metrics in runs.values() for m in metrics})
    out = {}
    for name in names:
        values = {seed: metrics.get(name) for seed, metrics in sorted(runs.items())}
        bad = [seed for seed, v in values.items() if v is None]
        if bad:
            raise ValueError(f"{target}: {name} is missing or non-finite at seed(s) {bad}; "
                             "fix the run before making bands from it")
        finite = {seed: float(v) for seed, v in values.items() if v is not None}
        lo, hi = band(name, list(finite.values()))
        out[name] = Band(lo=lo, hi=hi, values=finite)
    return MethodBands(target=target, config_hash=config_hash, seeds=sorted(runs),
                       code_version=code_version, made_at=made_at, metrics=out)


# ------------------------------------------------------------------------------------- compare


@dataclass(frozen=True)
class Failure:
    """One thing the check rejects.

    Attributes:
        method: The method (or ``"*"`` for the whole file).
        seed: The run's seed, or None for a method-level problem.
        metric: The metric, or None.
        expected: What the bands expect (a band, a hash, "a band").
        got: What the run gave.
    """

    method: str
    seed: int | None
    metric: str | None
    expected: str
    got: str

    def __str__(self) -> str:
        seed = "-" if self.seed is None else str(self.seed)
        return (f"{self.method:<17} {seed:>4}  {self.metric or '-':<28} "
                f"expected {self.expected:<22} got {self.got}")


def fmt(x: float) -> str:
    """A band edge or a value as the check prints it."""
    return f"{x:.4g}"


def compare(bands: BandFile, measured: dict[str, dict[int, Metrics]],
            config_hashes: dict[str, str], protocol_hash: str,
            registered: Iterable[str]) -> tuple[list[Failure], int]:
    """Every failure of `measured` against `bands`, and how many values were checked.

    Args:
        bands: The band file.
        measured: Method -> seed -> metrics of this check's runs (a method whose runs failed
            is absent or lacks seeds; `check` reports those itself).
        config_hashes: Method -> hash of the config it ran with now.
        protocol_hash: Hash of the suite's ci protocol now.
        registered: The reference methods installed now (each needs bands).
    """
    failures: list[Failure] = []
    if bands.protocol_hash != protocol_hash:
        failures.append(Failure("*", None, "protocol", f"protocol {bands.protocol_hash}",
                                f"{protocol_hash}: the {SUITE}/{PROFILE} protocol changed"))
    for name in sorted(set(registered) - set(bands.methods)):
        failures.append(Failure(name, None, None, "bands", "none: a method without bands"))
    checked = 0
    for name, runs in sorted(measured.items()):
        mb = bands.methods.get(name)
        if mb is None:
            continue
        if config_hashes.get(name, mb.config_hash) != mb.config_hash:
            failures.append(Failure(name, None, "config", f"config {mb.config_hash}",
                                    f"{config_hashes[name]}: its ci config changed"))
        for seed, metrics in sorted(runs.items()):
            for metric in sorted(set(mb.metrics) | set(metrics)):
                checked += 1
                b, got = mb.metrics.get(metric), metrics.get(metric)
                if b is None:
                    failures.append(Failure(name, seed, metric, "a band", f"{value_text(got)} "
                                            "(a metric without a band)"))
                    continue
                expected = f"[{fmt(b.lo)}, {fmt(b.hi)}]"
                if metric not in metrics:
                    failures.append(Failure(name, seed, metric, expected,
                                            "nothing: the run no longer reports it"))
                elif got is None or not b.contains(got):
                    failures.append(Failure(name, seed, metric, expected, value_text(got)))
    return failures, checked


def value_text(x: float | None) -> str:
    """`fmt`, or "non-finite" for a value that was not finite (recorded as None)."""
    return "non-finite" if x is None else fmt(x)


def diff_bands(old: BandFile | None, new: BandFile) -> list[str]:
    """One line per band that an update adds, removes or moves."""
    if old is None:
        return [f"new band file: {len(new.methods)} methods"]
    lines = []
    if old.protocol_hash != new.protocol_hash:
        lines.append(f"protocol {old.protocol_hash} -> {new.protocol_hash}")
    for name in sorted(set(old.methods) | set(new.methods)):
        a, b = old.methods.get(name), new.methods.get(name)
        if a is None or b is None:
            lines.append(f"{name}: {'added' if a is None else 'removed'}")
            continue
        if a.config_hash != b.config_hash:
            lines.append(f"{name}: config {a.config_hash} -> {b.config_hash}")
        for metric in sorted(set(a.metrics) | set(b.metrics)):
            x, y = a.metrics.get(metric), b.metrics.get(metric)
            if x is None or y is None:
                lines.append(f"{name} {metric}: {'added' if x is None else 'removed'}")
            elif (x.lo, x.hi) != (y.lo, y.hi):
                lines.append(f"{name} {metric}: [{fmt(x.lo)}, {fmt(x.hi)}] -> "
                             f"[{fmt(y.lo)}, {fmt(y.hi)}]")
    return lines


# ------------------------------------------------------------------------------------- runs


def reference_methods() -> list[str]:
    """The installed methods of the suite's own packages (the reference baselines), by name."""
    from benchmark.agent import OWN_PACKAGES, methods

    return [n for n, target in methods().items() if target.partition(".")[0] in OWN_PACKAGES]


def parse_seeds(text: str) -> list[int]:
    """``"0-4"`` or ``"0,1,3"`` (or both, ``"0-2,4"``) as sorted distinct integers.

    Raises:
        ValueError: Something that is not such a list, naming it.
    """
    seeds: set[int] = set()
    for part in (p.strip() for p in text.split(",")):
        first, dash, last = part.partition("-")
        if not first.isdigit() or (dash and not last.isdigit()):
            raise ValueError(f"--seeds {text!r}: {part!r} is not a seed or a range like 0-4")
        seeds.update(range(int(first), int(last) + 1) if dash else [int(first)])
    return sorted(seeds)


@dataclass
class Measurement:
    """What one batch of ci runs gave.

    Attributes:
        metrics: Method -> seed -> metrics of the runs that finished.
        targets: Method -> ``module:factory``.
        config_hashes: Method -> hash of the config it ran with.
        errors: (method, seed, error) of runs that raised.
        wall_time_s: Wall time of the runs.
    """

    metrics: dict[str, dict[int, Metrics]]
    targets: dict[str, str]
    config_hashes: dict[str, str]
    errors: list[tuple[str, int, str]]
    wall_time_s: float


def measure(methods: Sequence[str], seeds: Sequence[int], workers: int,
            results: Path | None = None, show_progress: bool = True) -> Measurement:
    """Run `methods` x `seeds` on the ci protocol and read their metrics.

    Args:
        methods: Method names or ``module:factory`` targets.
        seeds: Seeds of the ci protocol.
        workers: Parallel runs (the runner's worker pool; 1 runs in this process).
        results: Keep the result files here (default: a temporary folder, removed).
        show_progress: Show the runner's progress.
    """
    import torch

    from benchmark.agent import config_hash, load_method, run_config
    from benchmark.data import get
    from benchmark.results import load_result
    from benchmark.runner import plan
    from benchmark.runner.backends import RunFailures, execute

    p = protocol_mod.get(SUITE, PROFILE)
    get(p.dataset_id)
    runs = plan(PROFILE, [SUITE], list(methods), seeds=list(seeds))
    by_key = {r.key: r for r in runs}
    errors: list[tuple[str, int, str]] = []
    with tempfile.TemporaryDirectory(prefix="rewardless-regression-") as tmp:
        root = Path(results) if results is not None else Path(tmp) / "results"
        t0 = time.perf_counter()
        threads = torch.get_num_threads()  # restored: in-process runs (workers=1) pin them
        try:
            execute(runs, workers=workers, results_root=root, work_root=Path(tmp) / "runs",
                    threads=THREADS, show_progress=show_progress)
        except RunFailures as err:
            errors = [(by_key[k].method, by_key[k].seed, e) for k, e in err.failures]
        finally:
            torch.set_num_threads(threads)
        wall = time.perf_counter() - t0
        out: dict[str, dict[int, Metrics]] = {}
        for r in runs:
            path = r.result_path(root)
            if path.exists():
                out.setdefault(r.method, {})[r.seed] = metrics_of(load_result(path))
    targets = {r.method: r.target for r in runs}
    hashes = {name: config_hash(run_config(load_method(t), SUITE, PROFILE))
              for name, t in targets.items()}
    return Measurement(out, targets, hashes, errors, wall)


# ------------------------------------------------------------------------------------- commands


@dataclass
class CheckReport:
    """The outcome of `check`.

    Attributes:
        failures: Everything rejected.
        checked: Values compared with a band.
        methods: The methods checked.
        seeds: The seeds run.
        wall_time_s: Wall time of the runs.
        measured: Method -> seed -> the metrics its run gave.
    """

    failures: list[Failure]
    checked: int
    methods: list[str]
    seeds: list[int]
    wall_time_s: float
    measured: dict[str, dict[int, Metrics]]

    @property
    def passed(self) -> bool:
        """No failures."""
        return not self.failures

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (``--json``)."""
        return {"passed": self.passed, "checked": self.checked, "methods": self.methods,
                "seeds": self.seeds, "wall_time_s": round(self.wall_time_s, 1),
                "failures": [vars(f) for f in self.failures],
                "measured": {m: {str(s): v for s, v in runs.items()}
                             for m, runs in self.measured.items()}}


def check(bands_path: Path, methods: Sequence[str] | None = None,
          seeds: Sequence[int] = CHECK_SEEDS, workers: int = 2, results: Path | None = None,
          show_progress: bool = True) -> CheckReport:
    """Retrain `methods` (default: every method with bands) and compare them with the bands.

    Raises:
        BandFileError: The band file cannot be used.
        ValueError: An unknown method or a seed outside the ci protocol.
    """
    from benchmark.agent import methods as installed

    bands = read_bands(bands_path)
    registered = reference_methods()
    names = list(methods) if methods else sorted(set(bands.methods) | set(registered))
    unknown = [n for n in names if n not in bands.methods and n not in registered]
    if unknown:
        raise ValueError(f"no bands and no reference baseline named {unknown}; methods with "
                         f"bands: {sorted(bands.methods)}")
    failures = [Failure(n, None, None, "an installed method", "not installed: its bands are "
                        "stale") for n in names if n not in installed()]
    # A method without bands is reported by `compare` and not run.
    runnable = [n for n in names if n in bands.methods and n in installed()]
    m = measure(runnable, seeds, workers, results, show_progress)
    failures += [Failure(name, seed, None, "a finished run", error)
                 for name, seed, error in m.errors]
    found, checked = compare(bands, m.metrics, m.config_hashes,
                             protocol_mod.get(SUITE, PROFILE).hash,
                             [n for n in names if n in registered])
    return CheckReport(failures + found, checked, names, list(seeds), m.wall_time_s, m.metrics)


def update(bands_path: Path, seeds: Sequence[int], methods: Sequence[str] | None = None,
           workers: int = 2, command: str = "", show_progress: bool = True
           ) -> tuple[BandFile, list[str]]:
    """Remake the bands of `methods` (default: every reference baseline) from `seeds` and write.

    The bands of methods not named are kept; a full update (no `methods`) drops bands of methods
    that are no longer registered. Returns the new file and its difference from the old one.

    Raises:
        RunsFailed: A run failed (no band is made from a broken run; nothing is written).
        RewardlessError: A partial update of a file made under another protocol.
    """
    from benchmark import provenance

    old = read_bands(bands_path) if Path(bands_path).exists() else None
    names = list(methods) if methods else reference_methods()
    code = provenance.code_version()  # of the code that runs (the tree may change meanwhile)
    now = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
    m = measure(names, seeds, workers, None, show_progress)
    if m.errors:
        raise RunsFailed("runs failed, no bands written:\n" + "\n".join(
            f"  {n} seed {s}: {e}" for n, s, e in m.errors))
    kept = dict(old.methods) if old is not None and methods else {}
    if old is not None and old.protocol_hash != protocol_mod.get(SUITE, PROFILE).hash and kept:
        raise RewardlessError(f"{bands_path}: the protocol changed since its bands were made; "
                              "update every method (no --methods)")
    for name in names:
        try:
            kept[name] = method_bands(m.targets[name], m.config_hashes[name], m.metrics[name],
                                      code, now)
        except ValueError as err:
            raise RunsFailed(f"no bands written: {err}") from None
    new = BandFile(
        schema_version=SCHEMA_VERSION, note=NOTE, suite=SUITE, profile=PROFILE,
        protocol_hash=protocol_mod.get(SUITE, PROFILE).hash, command=command,
        code_version=code, made_at=now, packages=dict(provenance.package_versions()),
        hardware=dict(provenance.hardware()), torch_threads=THREADS,
        wall_time_s=round(m.wall_time_s, 1), rule=dict(RULE),
        methods=dict(sorted(kept.items())))
    write_bands(bands_path, new)
    return new, diff_bands(old, new)
