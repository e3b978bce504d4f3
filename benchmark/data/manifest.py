"""Manifests: sha256 of every file of a dataset plus a fingerprint of its content.

The committed manifest (``datasets/<id>/manifest.json``) is the reference. A copy sits beside the
data files in the cache; it is written last and atomically, so a dataset whose generation or
download was interrupted has no manifest and never passes `verify`.

The fingerprint (transition and episode counts, per-task success rates, observation and action
means) lets a regeneration on another machine be checked where floating point makes bytes differ:
counts must match exactly, rates and means within `FINGERPRINT_TOLERANCE`.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from benchmark.data.download import sha256_file
from benchmark.errors import DatasetError
from benchmark.files import UnreadableFile, read_json, write_atomic

MANIFEST_VERSION = 1
MANIFEST_NAME = "manifest.json"
#: Absolute tolerance on rates and means when comparing fingerprints of regenerated data.
FINGERPRINT_TOLERANCE = 0.05


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class FileEntry(_Strict):
    """One data file."""

    path: str
    sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    bytes: int = Field(ge=0)


class TaskStats(_Strict):
    """Per-task statistics of the fingerprint."""

    episodes: int
    transitions: int
    success_rate: float = Field(description="fraction of the task's episodes that ever succeed")
    reward_mean: float = Field(description="mean own-task reward per transition")


class Fingerprint(_Strict):
    """Content statistics, comparable across machines."""

    episodes: int
    transitions: int
    per_task: dict[str, TaskStats]
    observation_mean: list[float]
    action_mean: list[float]


class Manifest(_Strict):
    """The manifest of one dataset version."""

    manifest_version: int
    id: str
    schema_version: int
    spec_hash: str
    code_version: str
    packages: dict[str, str]
    generation_seconds: float | None = None
    hardware: dict[str, Any] = Field(default_factory=dict)
    mirrors: list[str] = Field(default_factory=list)
    files: list[FileEntry]
    fingerprint: Fingerprint

    @property
    def total_bytes(self) -> int:
        """Size of all data files."""
        return sum(f.bytes for f in self.files)

    @property
    def content_id(self) -> str:
        """sha256 identifying the data bytes, which results record per dataset read.

        The sha256 of the canonical JSON of the sorted ``[[path, sha256], ...]`` file list: it
        changes with any data byte and not with the generation time or host (other fields).
        """
        listing = sorted([f.path, f.sha256] for f in self.files)
        return hashlib.sha256(json.dumps(listing).encode()).hexdigest()


def read_manifest(path: Path) -> Manifest:
    """Read and validate a manifest file.

    Raises:
        DatasetError: naming the file when it is missing, not JSON, of an unknown version or
            missing fields.
    """
    path = Path(path)
    try:
        raw = read_json(path, "manifest")
    except FileNotFoundError as exc:
        raise DatasetError(f"{path}: no manifest (the dataset is missing or incomplete)") from exc
    except UnreadableFile as exc:
        raise DatasetError(f"{path}: unreadable manifest "
                           f"({str(exc).removeprefix(f'{path}: ')})") from None
    except OSError as exc:
        raise DatasetError(f"{path}: unreadable manifest ({exc})") from exc
    if not isinstance(raw, dict):
        raise DatasetError(f"{path}: unreadable manifest (a JSON {type(raw).__name__}, "
                           "not an object)")
    if raw.get("manifest_version") != MANIFEST_VERSION:
        raise DatasetError(
            f"{path}: manifest version {raw.get('manifest_version')!r} is not supported "
            f"(supported: {MANIFEST_VERSION})"
        )
    try:
        return Manifest.model_validate(raw)
    except ValidationError as exc:
        raise DatasetError(f"{path}: invalid manifest:\n{exc}") from exc


def write_manifest(manifest: Manifest, path: Path) -> None:
    """Write `manifest` to `path` atomically."""
    write_atomic(path, manifest.model_dump_json(indent=2).encode() + b"\n")


def check_files(manifest: Manifest, folder: Path) -> list[str]:
    """Return one problem string per file of `manifest` that is missing or fails its sha256."""
    problems = []
    for entry in manifest.files:
        file = Path(folder) / entry.path
        if not file.is_file():
            problems.append(f"{file}: missing")
            continue
        size = file.stat().st_size
        if size != entry.bytes:
            problems.append(f"{file}: {size} bytes, manifest says {entry.bytes} (truncated?)")
            continue
        digest = sha256_file(file)
        if digest != entry.sha256:
            problems.append(f"{file}: sha256 {digest[:12]}... != manifest {entry.sha256[:12]}...")
    return problems


def compare_fingerprints(ours: Fingerprint, reference: Fingerprint) -> list[str]:
    """Differences between two fingerprints beyond `FINGERPRINT_TOLERANCE` (empty if they agree)."""
    diffs = []
    for key in ("episodes", "transitions"):
        if getattr(ours, key) != getattr(reference, key):
            diffs.append(f"{key}: {getattr(ours, key)} != reference {getattr(reference, key)}")
    for task, ref in reference.per_task.items():
        got = ours.per_task.get(task)
        if got is None:
            diffs.append(f"task {task}: missing")
            continue
        if (got.episodes, got.transitions) != (ref.episodes, ref.transitions):
            diffs.append(
                f"task {task}: counts {got.episodes}/{got.transitions} != "
                f"{ref.episodes}/{ref.transitions}"
            )
        for key in ("success_rate", "reward_mean"):
            a, b = getattr(got, key), getattr(ref, key)
            if abs(a - b) > FINGERPRINT_TOLERANCE:
                diffs.append(f"task {task}: {key} {a:.3f} != reference {b:.3f}")
    for key in ("observation_mean", "action_mean"):
        a, b = np.asarray(getattr(ours, key)), np.asarray(getattr(reference, key))
        if a.shape != b.shape or np.max(np.abs(a - b), initial=0.0) > FINGERPRINT_TOLERANCE:
            diffs.append(f"{key}: differs from the reference by more than {FINGERPRINT_TOLERANCE}")
    return diffs
