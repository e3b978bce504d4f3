"""User-level dataset operations: list, info, get (download or regenerate) and verify."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from benchmark.data.cache import dataset_dir
from benchmark.data.download import fetch_file, mirror_urls, sha256_file
from benchmark.data.generation import build_manifest, exclusive, fingerprint, generate
from benchmark.data.manifest import (
    MANIFEST_NAME,
    Manifest,
    check_files,
    compare_fingerprints,
    read_manifest,
    write_manifest,
)
from benchmark.data.reader import check_integrity, read_shard
from benchmark.data.spec import get_spec
from benchmark.errors import DatasetError, DownloadError


def reference_manifest(dataset_id: str) -> Manifest | None:
    """The committed manifest of `dataset_id`, or None when the version has none yet."""
    path = get_spec(dataset_id).folder / MANIFEST_NAME
    return read_manifest(path) if path.is_file() else None


@dataclass
class VerifyReport:
    """The outcome of `verify`: `ok` when every check passed."""

    target: str
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """No problem found."""
        return not self.problems


def _verify_file(path: Path, report: VerifyReport) -> VerifyReport:
    """One shard: readable (CRCs), and, where its folder has a manifest, the manifest's bytes."""
    manifest_path = path.parent / MANIFEST_NAME
    manifest = None
    if manifest_path.is_file():
        try:
            manifest = read_manifest(manifest_path)
        except DatasetError as exc:
            report.problems.append(str(exc))
            return report
        entry = next((f for f in manifest.files if f.path == path.name), None)
        if entry is None:
            report.problems.append(f"{path}: not listed in {manifest_path}")
            return report
        report.problems += check_files(manifest.model_copy(update={"files": [entry]}),
                                       path.parent)
        if report.problems:
            return report
    try:
        check_integrity(path)
        shard = read_shard(path, oracle=True, dataset_id=manifest.id if manifest else None)
        report.notes.append(f"{path}: {len(shard.episodes)} episodes, readable")
    except DatasetError as exc:
        report.problems.append(str(exc))
        return report
    if manifest is None:  # a lone file: held against the committed reference of its dataset
        _against_reference(path, shard.metadata.get("dataset_id"), report)
    return report


def _against_reference(path: Path, dataset_id: str | None, report: VerifyReport) -> None:
    """A shard without a manifest beside it, compared with its dataset's committed reference."""
    reference = reference_manifest(dataset_id) if dataset_id else None
    if reference is None:
        report.notes.append(f"{path}: no {MANIFEST_NAME} beside it and no committed reference "
                            f"for {dataset_id or 'its (unnamed) dataset'}; sha256 not checked")
        return
    entry = next((f for f in reference.files if f.path == path.name), None)
    if entry is None:
        report.problems.append(f"{path}: not a file of {dataset_id}'s committed reference "
                               f"(datasets/{dataset_id}/{MANIFEST_NAME})")
        return
    got = sha256_file(path)
    if got == entry.sha256:
        report.notes.append(f"{path}: byte-identical to {dataset_id}'s committed reference")
    else:
        report.problems.append(
            f"{path}: sha256 {got[:12]} differs from {dataset_id}'s committed reference "
            f"{entry.sha256[:12]} (datasets/{dataset_id}/{MANIFEST_NAME}); a regenerated shard "
            "is checked as part of its dataset, with its manifest beside it")


def verify(target: str | Path, *, root: Path | None = None) -> VerifyReport:
    """Verify a dataset id in the cache, a dataset folder, or a single MCAP file.

    A dataset passes when its manifest exists, every file matches its sha256, and its
    content agrees with the committed reference manifest: byte-identical, or (regenerated on
    another machine) its fingerprint within tolerance.
    """
    report = VerifyReport(str(target))
    path = Path(target)
    if path.suffix == ".mcap" and path.exists():
        return _verify_file(path, report)
    if path.is_dir():
        folder = path
    else:
        get_spec(str(target))  # unknown ids raise with suggestions
        folder = dataset_dir(str(target), root)
    try:
        manifest = read_manifest(folder / MANIFEST_NAME)
    except DatasetError as exc:
        report.problems.append(str(exc))
        return report
    report.problems += check_files(manifest, folder)
    if report.problems:
        return report
    # sha256 proves the bytes are those of the manifest; reading proves they parse, with their
    # CRCs, and belong to this dataset under these names; the fingerprint is recomputed from them
    # rather than trusted from the manifest.
    shards = []
    for entry in manifest.files:
        try:
            check_integrity(folder / entry.path)
            shards.append(read_shard(folder / entry.path, oracle=True, dataset_id=manifest.id))
        except DatasetError as exc:
            report.problems.append(str(exc))
    if report.problems:
        return report
    recomputed = fingerprint(get_spec(manifest.id), shards)
    if recomputed != manifest.fingerprint:
        report.problems += [f"the manifest's fingerprint is not that of its shards: {d}"
                            for d in compare_fingerprints(recomputed, manifest.fingerprint)
                            or ["(values differ)"]]
        return report
    reference = reference_manifest(manifest.id)
    if reference is None:
        report.notes.append("no committed reference manifest for this version")
    elif [f.sha256 for f in reference.files] == [f.sha256 for f in manifest.files]:
        report.notes.append("byte-identical to the committed reference")
    else:
        diffs = compare_fingerprints(manifest.fingerprint, reference.fingerprint)
        if diffs:
            report.problems += [f"fingerprint differs from the reference: {d}" for d in diffs]
        else:
            report.notes.append(
                "bytes differ from the committed reference (another machine or package build), "
                "fingerprint matches within tolerance"
            )
    return report


def get(
    dataset_id: str,
    *,
    root: Path | None = None,
    workers: int = 1,
    on_bytes: Callable[[int], None] | None = None,
    on_shard: Callable[[str, int, int], None] | None = None,
    log: Callable[[str], None] = lambda _: None,
) -> Manifest:
    """Make `dataset_id` present and verified in the cache: keep, download, or regenerate.

    Mirrors come from ``$REWARDLESS_MIRRORS`` and the committed manifest; when none is
    configured or every mirror fails, the dataset is regenerated from its spec.
    """
    folder = dataset_dir(dataset_id, root, create=True)

    def present() -> bool:
        return (folder / MANIFEST_NAME).is_file() and verify(dataset_id, root=root).ok

    if present():  # checked before locking: a present dataset needs no write access
        log(f"{dataset_id}: already present and verified in {folder}")
        return read_manifest(folder / MANIFEST_NAME)
    # A second process asking for the same dataset waits for the first, then finds it present.
    with exclusive(folder, wait=True, on_wait=lambda pid: log(
            f"{dataset_id}: waiting for process {pid}, which is writing it")):
        if present():
            log(f"{dataset_id}: made present by another process in {folder}")
            return read_manifest(folder / MANIFEST_NAME)
        return _fetch_or_generate(dataset_id, root, folder, workers, on_bytes, on_shard, log)


def _fetch_or_generate(dataset_id: str, root: Path | None, folder: Path, workers: int,
                       on_bytes: Callable[[int], None] | None,
                       on_shard: Callable[[str, int, int], None] | None,
                       log: Callable[[str], None]) -> Manifest:
    """`get`'s work under the folder's lock: download from a mirror, else regenerate."""
    reference = reference_manifest(dataset_id)
    if reference is not None:
        if mirror_urls(reference.mirrors, f"{dataset_id}/{MANIFEST_NAME}"):
            failed = _download_files(dataset_id, reference, folder, on_bytes, log)
            if not failed:
                write_manifest(reference, folder / MANIFEST_NAME)
                report = verify(dataset_id, root=root)
                if report.ok:
                    log(f"{dataset_id}: downloaded and verified")
                    return reference
                log(f"{dataset_id}: downloaded files failed verification: {report.problems}")
            else:  # only those: generation keeps every shard that is whole and of this generator
                log(f"{dataset_id}: {len(failed)} of {len(reference.files)} file(s) could not be "
                    f"downloaded ({', '.join(failed)}); generating what is missing")
    log(f"{dataset_id}: generating from datasets/{dataset_id}/spec.toml")
    manifest = generate(dataset_id, out=root, workers=workers, on_shard=on_shard,
                        locked=True)
    report = verify(dataset_id, root=root)
    if not report.ok:
        raise DatasetError(f"{dataset_id}: regenerated data failed verification: {report.problems}")
    return manifest


def _download_files(dataset_id: str, reference: Manifest, folder: Path,
                    on_bytes: Callable[[int], None] | None,
                    log: Callable[[str], None]) -> list[str]:
    """Fetch every file of `reference` not already present intact; return those that failed.

    A file already there is kept only when its sha256 matches; a file no mirror delivers costs
    only itself (the others are still fetched), and the caller generates what is missing. A
    mirror that stalls on one file is not asked for the others (`fetch_file`'s ``given_up``).
    """
    failed = []
    given_up: dict[str, str] = {}
    for entry in reference.files:
        target = folder / entry.path
        if target.is_file() and target.stat().st_size == entry.bytes and (
                sha256_file(target) == entry.sha256):
            continue
        try:
            fetch_file(mirror_urls(reference.mirrors, f"{dataset_id}/{entry.path}"), target,
                       sha256=entry.sha256, size=entry.bytes, progress=on_bytes,
                       given_up=given_up)
        except DownloadError as exc:
            log(f"{dataset_id}: {entry.path}: {exc}")
            failed.append(entry.path)
    return failed


def publish_reference(dataset_id: str, *, root: Path | None = None) -> Path:
    """Copy the cache's manifest of `dataset_id` to ``datasets/<id>/manifest.json``."""
    folder = dataset_dir(dataset_id, root)
    manifest = read_manifest(folder / MANIFEST_NAME)
    reference = reference_manifest(dataset_id)
    if reference is not None:
        manifest.mirrors = reference.mirrors
    target = get_spec(dataset_id).folder / MANIFEST_NAME
    write_manifest(manifest, target)
    return target


__all__ = ["VerifyReport", "build_manifest", "get", "publish_reference", "verify"]
