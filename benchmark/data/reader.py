"""Read one MCAP shard back into columns, refusing files that are damaged or of unknown schema."""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from google.protobuf.message import DecodeError
from mcap.exceptions import McapError
from mcap.reader import make_reader

from benchmark.data import format as fmt
from benchmark.errors import DatasetError


@dataclass(frozen=True)
class ShardEpisode:
    """The reward-free part of one stored episode."""

    task_id: int
    reset_seed: int
    policy: str
    observations: np.ndarray
    actions: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray


@dataclass(frozen=True)
class Shard:
    """Everything read from one shard file; `oracle` and `frames` only when asked for."""

    path: Path
    metadata: dict[str, str]
    episodes: list[ShardEpisode]
    oracle_rewards: list[np.ndarray] | None = None
    oracle_successes: list[np.ndarray] | None = None
    frames: list[bytes] | None = None  # PNG payloads, T+1 per episode, in episode order


def check_integrity(path: Path) -> None:
    """Read every record of `path` once, checking every chunk's CRC and the data section's CRC.

    Catches a damaged byte anywhere in the data section, including parts a query never reads
    (message indexes, other topics' chunks). Used by ``verify`` and by generation before it keeps
    an existing shard; `load` relies on the manifest's sha256 and the chunk CRCs of what it reads.

    Raises:
        DatasetError: naming the file, when a CRC does not match or a record is malformed.
    """
    from mcap.stream_reader import StreamReader

    path = Path(path)
    with _open(path) as stream:
        try:
            for _ in StreamReader(stream, validate_crcs=True).records:
                pass
        except (McapError, ValueError, EOFError, OSError, struct.error) as exc:
            raise DatasetError(f"{path}: damaged MCAP data ({type(exc).__name__}: {exc})") from exc


def check_identity(path: Path, metadata: dict[str, str],
                   dataset_id: str | None = None) -> dict[str, str]:
    """`metadata` if it names the file itself (``shard``) and, when given, `dataset_id`.

    Raises:
        DatasetError: A renamed or swapped file, or a shard of another dataset.
    """
    if metadata.get("shard") != path.name:
        raise DatasetError(f"{path}: its metadata names shard {metadata.get('shard')!r}, not "
                           f"{path.name!r}: a renamed or swapped file")
    if dataset_id is not None and metadata.get("dataset_id") != dataset_id:
        raise DatasetError(f"{path}: a shard of dataset {metadata.get('dataset_id')!r}, not of "
                           f"{dataset_id!r}")
    return metadata


def read_metadata(path: Path) -> dict[str, str]:
    """Return the ``rewardless`` metadata record, checking the schema version."""
    path = Path(path)
    with _open(path) as stream:
        try:
            reader = make_reader(stream, validate_crcs=True)
            for record in reader.iter_metadata():
                if record.name == fmt.METADATA_NAME:
                    return _check_metadata(path, dict(record.metadata))
        except (McapError, ValueError, EOFError, OSError) as exc:
            raise DatasetError(f"{path}: not a readable MCAP file ({exc})") from exc
    raise DatasetError(f"{path}: no '{fmt.METADATA_NAME}' metadata record; not a Rewardless file")


def read_shard(path: Path, *, oracle: bool = False, images: bool = False,
               dataset_id: str | None = None) -> Shard:
    """Read the episodes of `path`; oracle labels and PNG frames only when requested.

    Every chunk's CRC is checked, and the file's metadata must name the file itself (``shard``)
    and, when `dataset_id` is given, that dataset: a shard copied or renamed from another place
    is refused even where its checksum was recomputed into a manifest.

    Raises:
        DatasetError: naming the file, when it is truncated, corrupted, of an unknown schema
            version, of another dataset or shard name, or internally inconsistent.
    """
    path = Path(path)
    metadata = check_identity(path, read_metadata(path), dataset_id)
    topics = [fmt.TOPIC_EPISODE]
    if oracle:
        topics.append(fmt.TOPIC_ORACLE)
    if images:
        topics.append(fmt.TOPIC_IMAGE)
    episodes: list[ShardEpisode] = []
    rewards: list[np.ndarray] = []
    successes: list[np.ndarray] = []
    frames: list[bytes] = []
    with _open(path) as stream:
        try:
            reader = make_reader(stream, validate_crcs=True)
            classes = {t: fmt.message_class(n) for t, n in fmt.SCHEMA_OF_TOPIC.items()}
            for schema, channel, message in reader.iter_messages(
                topics=topics, log_time_order=False
            ):
                expected = fmt.SCHEMA_OF_TOPIC[channel.topic]
                if schema is None or schema.name != expected or schema.encoding != "protobuf":
                    raise ValueError(f"topic {channel.topic} does not carry {expected} (protobuf)")
                body = classes[channel.topic].FromString(message.data)
                if channel.topic == fmt.TOPIC_EPISODE:
                    episodes.append(_episode(body))
                elif channel.topic == fmt.TOPIC_ORACLE:
                    rewards.append(fmt.decode_array(body.rewards))
                    successes.append(fmt.decode_array(body.successes))
                else:
                    frames.append(body.data)
        except (McapError, ValueError, KeyError, EOFError, OSError, DecodeError) as exc:
            raise DatasetError(f"{path}: corrupted or truncated MCAP data ({exc})") from exc
    shard = Shard(
        path,
        metadata,
        episodes,
        rewards if oracle else None,
        successes if oracle else None,
        frames if images else None,
    )
    _check_consistent(shard)
    return shard


def decode_png(payload: bytes) -> np.ndarray:
    """Decode one PNG payload to an RGB uint8 array."""
    bgr = cv2.imdecode(np.frombuffer(payload, np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise DatasetError("a PNG frame could not be decoded")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def _open(path: Path):
    try:
        return open(path, "rb")
    except OSError as exc:
        raise DatasetError(f"{path}: cannot open ({exc.strerror})") from exc


def _check_metadata(path: Path, meta: dict[str, str]) -> dict[str, str]:
    version = meta.get("schema_version", "?")
    if not version.isdigit() or int(version) not in fmt.SUPPORTED_SCHEMA_VERSIONS:
        raise DatasetError(
            f"{path}: schema version {version!r} is not supported by this Rewardless "
            f"(supported: {sorted(fmt.SUPPORTED_SCHEMA_VERSIONS)}); upgrade rewardless"
        )
    return meta


def _episode(body) -> ShardEpisode:
    return ShardEpisode(
        task_id=int(body.task_id),
        reset_seed=int(body.reset_seed),
        policy=str(body.policy),
        observations=fmt.decode_array(body.observations),
        actions=fmt.decode_array(body.actions),
        terminated=fmt.decode_array(body.terminated),
        truncated=fmt.decode_array(body.truncated),
    )


def _check_consistent(shard: Shard) -> None:
    for i, ep in enumerate(shard.episodes):
        n = len(ep.actions)
        if len(ep.observations) != n + 1 or len(ep.terminated) != n or len(ep.truncated) != n:
            raise DatasetError(f"{shard.path}: episode {i} has inconsistent column lengths")
    if shard.oracle_rewards is not None and len(shard.oracle_rewards) != len(shard.episodes):
        raise DatasetError(f"{shard.path}: oracle labels missing for some episodes")
    if shard.frames is not None:
        want = sum(len(ep.observations) for ep in shard.episodes)
        if len(shard.frames) not in (0, want):
            raise DatasetError(f"{shard.path}: {len(shard.frames)} image frames, expected {want}")
