"""Outside submissions: a bundle of result files plus ``submission.toml``, checked and added.

A bundle is a folder laid out like ``leaderboard/results``, with one metadata file at its top::

    my-bundle/
      submission.toml                                 # `SubmissionMeta`
      cpu/doordrawer/my-method/seed0.json             # multi-task: <profile>/<suite>/<method>/
      smoke/multimodal/my-method/door-open/seed0.json # per-task: .../<method>/<task>/

`check_bundle` asks `benchmark.results.check` about every result file (the one validity check:
staleness included, so the protocol and dataset ids must be the current ones) and adds what a
submission needs: readable, strict metadata; a method name that is no installed (reference)
method's and that every result carries; a recorded ``method_source`` sha256 in every result; no
other files. `add` copies a valid bundle into ``leaderboard/submissions/<method>/`` through a
temporary folder renamed into place, so a submission is never half there.
"""

from __future__ import annotations

import re
import shutil
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from benchmark.errors import RewardlessError
from benchmark.files import UnreadableFile, read_json, read_text
from benchmark.results import check_file

#: The metadata file at the top of a bundle.
META_FILE = "submission.toml"
#: What `benchmark.verify` found, written in the bundle (or accepted submission) folder.
VERIFICATION_FILE = "verification.json"
VERIFIED, FAILED, UNVERIFIED = "verified", "failed", "unverified"
#: Files a bundle may hold besides its metadata and result files.
EXTRA_FILES = ("README.md", VERIFICATION_FILE)
#: Folders a bundle may hold for verification (`benchmark.verify`): its runs' final agents
#: (``.pt``) and its method's source (``.py``).
EXTRA_TREES = {"agents": ".pt", "source": ".py"}

_SHA256 = re.compile(r"^[0-9a-f]{64}$")
_EMAIL = re.compile(r"^[^@\s<>\"']+@[^@\s<>\"']+\.[^@\s<>\"']+$")
_URL = re.compile(r"^https?://[^\s<>\"']+$")


class SubmissionError(RewardlessError):
    """A submission bundle cannot be read or added (the message names the file)."""


class SubmissionMeta(BaseModel):
    """``submission.toml``: who submits which method (unknown keys and wrong types rejected).

    Example::

        method = "my-method"
        description = "Success-filtered BC (examples/my_method)"
        contact = "me@example.org"            # an e-mail address or an http(s) URL
        url = "https://example.org/my-method" # optional: the method's code or paper
    """

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    method: str = Field(pattern=r"^[a-z0-9][a-z0-9_-]{0,63}$")
    """The method's name: every result's ``method``; not an installed method's."""
    description: str = Field(min_length=1, max_length=500)
    """One or two sentences: what the method is."""
    contact: str = Field(min_length=3, max_length=200)
    """An e-mail address or an http(s) URL where the submitter answers questions."""
    url: str | None = Field(default=None, max_length=300)
    """The method's code or paper, an http(s) URL."""

    @field_validator("contact")
    @classmethod
    def _contact(cls, value: str) -> str:
        if not (_EMAIL.match(value) or _URL.match(value)):
            raise ValueError("must be an e-mail address or an http(s):// URL")
        return value

    @field_validator("url")
    @classmethod
    def _url(cls, value: str | None) -> str | None:
        if value is not None and not _URL.match(value):
            raise ValueError("must be an http(s):// URL")
        return value


@dataclass(frozen=True)
class BundleProblem:
    """One thing wrong with a bundle.

    Attributes:
        file: The file at fault, relative to the bundle (``.`` for the bundle itself).
        message: What is wrong (a `benchmark.results.Problem` keeps its code in front).
    """

    file: str
    message: str

    def __str__(self) -> str:
        return f"{self.file}: {self.message}"


def load_meta(bundle: Path) -> SubmissionMeta:
    """Read and validate ``<bundle>/submission.toml``.

    Raises:
        SubmissionError: Missing, not TOML, or not a valid `SubmissionMeta` (names the file).
    """
    path = Path(bundle) / META_FILE
    try:
        raw = tomllib.loads(read_text(path))
    except FileNotFoundError:
        raise SubmissionError(f"{path}: missing; a bundle needs {META_FILE} with method, "
                              "description and contact") from None
    except UnreadableFile as err:
        raise SubmissionError(f"{path}: cannot read: {str(err).removeprefix(f'{path}: ')}"
                              ) from None
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise SubmissionError(f"{path}: cannot read: {err}") from None
    try:
        return SubmissionMeta.model_validate(raw)
    except ValidationError as err:
        lines = [f"{'.'.join(map(str, e['loc'])) or '(top)'}: {e['msg']}" for e in err.errors()]
        raise SubmissionError(f"{path}: " + "; ".join(lines)) from None


def result_files(bundle: Path) -> list[Path]:
    """The bundle's result files (``**/seed*.json``), sorted."""
    return sorted(p for p in Path(bundle).rglob("seed*.json") if p.is_file())


def extra_tree_files(bundle: Path) -> list[Path]:
    """The bundle's verification files: agents (``agents/**.pt``), source (``source/**.py``)."""
    return sorted(p for tree, suffix in EXTRA_TREES.items()
                  for p in (Path(bundle) / tree).rglob(f"*{suffix}")
                  if p.is_file() and not p.is_symlink())


def check_bundle(bundle: Path) -> tuple[SubmissionMeta | None, list[BundleProblem]]:
    """Everything wrong with the submission bundle at `bundle`; ([]: it can be added).

    Returns:
        The metadata (None when unreadable) and every problem, each naming its file.
    """
    bundle = Path(bundle)
    if not bundle.is_dir():
        return None, [BundleProblem(str(bundle), "not a folder")]
    from benchmark.agent import methods

    problems: list[BundleProblem] = []
    try:
        meta: SubmissionMeta | None = load_meta(bundle)
    except SubmissionError as err:
        meta = None
        problems.append(BundleProblem(META_FILE, str(err).partition(": ")[2]))
    if meta is not None and meta.method in methods():
        problems.append(BundleProblem(META_FILE, f"method {meta.method!r} is the name of the "
                                                 f"installed reference method "
                                                 f"{methods()[meta.method]}: choose another"))
    files = result_files(bundle)
    if not files:
        problems.append(BundleProblem(".", "no result files (<profile>/<suite>/<method>/"
                                           "[<task>/]seed<k>.json)"))
    allowed = {bundle / META_FILE, *(bundle / f for f in EXTRA_FILES), *files,
               *extra_tree_files(bundle)}
    links = [p for p in sorted(bundle.rglob("*")) if p.is_symlink()]
    for path in links:  # add would copy what a link points at, which may lie outside the bundle
        problems.append(BundleProblem(_rel(path, bundle), "a symbolic link: a bundle holds plain "
                                                          "files and folders only"))
    if links:
        files = [p for p in files if not any(p == ln or ln in p.parents for ln in links)]
    for path in sorted(bundle.rglob("*")):
        if path.is_file() and not path.is_symlink() and path not in allowed:
            problems.append(BundleProblem(_rel(path, bundle), "not a result file (seed<k>.json) "
                                                              f"nor {META_FILE}"))
    for path in files:
        rel = _rel(path, bundle)
        result, found = check_file(path)
        problems += [BundleProblem(rel, _strip(str(p), path)) for p in found]
        if result is None:
            continue
        if meta is not None and result.method != meta.method:
            problems.append(BundleProblem(rel, f"method {result.method!r}, but {META_FILE} "
                                               f"says {meta.method!r}"))
        if result.method_source is None:
            problems.append(BundleProblem(rel, "no method_source: run the method with "
                                               "`rewardless run --methods module:factory` so "
                                               "its source's sha256 is recorded"))
        elif not _SHA256.match(result.method_source):
            problems.append(BundleProblem(rel, f"method_source {result.method_source!r} is "
                                               "not a sha256"))
    return meta, problems


def add(bundle: Path, submissions_root: Path, results_root: Path | None = None) -> Path:
    """Copy a valid bundle to ``<submissions_root>/<method>/`` (temp folder, then rename).

    Args:
        bundle: The bundle folder.
        submissions_root: Where accepted submissions live.
        results_root: The suite's results root: a method with results there cannot be added
            as a submission under the same name.

    Returns:
        The new submission folder.

    Raises:
        SubmissionError: The bundle has problems (all listed), or the method is already
            submitted or has results under `results_root`.
    """
    meta, problems = check_bundle(bundle)
    if problems or meta is None:
        raise SubmissionError(f"{bundle}: not a valid submission:\n"
                              + "\n".join(f"  {p}" for p in problems))
    root = Path(submissions_root)
    dest = root / meta.method
    if dest.exists():
        raise SubmissionError(f"{dest}: {meta.method!r} is already submitted; remove that "
                              "folder first to replace it")
    if results_root is not None:
        taken = sorted(Path(results_root).glob(f"*/*/{meta.method}"))
        if taken:
            raise SubmissionError(f"{taken[0]}: the results root already has results of "
                                  f"{meta.method!r}; a submission needs a name of its own")
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=root, prefix=f".{meta.method}.", suffix=".partial"))
    try:
        for path in [Path(bundle) / META_FILE, *result_files(bundle), *extra_tree_files(bundle),
                     *(Path(bundle) / f for f in EXTRA_FILES if (Path(bundle) / f).is_file())]:
            target = tmp / path.relative_to(bundle)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(path, target)
        tmp.chmod(0o755)
        tmp.rename(dest)  # fails, leaving nothing half-written, if dest appeared meanwhile
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return dest


def _rel(path: Path, bundle: Path) -> str:
    return path.relative_to(bundle).as_posix()


def _strip(message: str, path: Path) -> str:
    """A problem message without the leading absolute path (the line already names the file)."""
    return message.replace(f"{path}: ", "")


def verification_status(folder: Path) -> str:
    """One word for a submission folder: verified (every file), failed (any), else unverified.

    Read from its ``verification.json`` (`benchmark.verify`); none, or unreadable: unverified.
    """
    try:
        files = read_json(Path(folder) / VERIFICATION_FILE, "verification").get("files", {})
    except (OSError, UnreadableFile, AttributeError):
        return UNVERIFIED
    states = {v.get("status") for v in files.values() if isinstance(v, dict)}
    if FAILED in states:
        return FAILED
    return VERIFIED if states == {VERIFIED} else UNVERIFIED
