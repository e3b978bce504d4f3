"""Write episodes into one MCAP shard, atomically (temp file, fsync, rename)."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import cv2
import numpy as np
from mcap.writer import CompressionType, Writer

from benchmark.data import format as fmt
from benchmark.data.episode import Episode
from benchmark.provenance import package_versions


def encode_png(frame: np.ndarray) -> bytes:
    """PNG-encode one RGB uint8 frame with OpenCV (which expects BGR)."""
    ok, buf = cv2.imencode(".png", cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError("OpenCV failed to PNG-encode a frame")
    return buf.tobytes()


def write_shard(
    path: Path,
    episodes: Iterable[Episode],
    *,
    dataset_id: str,
    tasks: Sequence[str],
    spec_hash: str,
    shard: str,
    generator: str,
    images: bool = False,
) -> int:
    """Write `episodes` to the MCAP file `path` and return the number of episodes written.

    Set `images` for image datasets: their shards are stored without chunk compression.
    The file appears under its final name only once it is complete: a crash leaves at most a
    ``.partial`` file, which readers never open.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".partial")
    count = 0
    with open(tmp, "wb") as stream:
        # State columns compress (zstd); PNG frames do not (FACTS.md), so image shards are stored
        # uncompressed to save the CPU.
        writer = Writer(
            stream,
            compression=CompressionType.NONE if images else CompressionType.ZSTD,
            chunk_size=4 << 20,
            enable_data_crcs=True,  # the data section's CRC: `reader.check_integrity` reads it
        )
        writer.start(profile="rewardless", library="rewardless")
        writer.add_metadata(
            fmt.METADATA_NAME,
            {
                "dataset_id": dataset_id,
                "schema_version": str(fmt.SCHEMA_VERSION),
                "generator": generator,
                "spec_hash": spec_hash,
                "shard": shard,
                "tasks": json.dumps(list(tasks)),
                "packages": json.dumps(package_versions(), sort_keys=True),
            },
        )
        channels = {}
        for topic, schema_name in fmt.SCHEMA_OF_TOPIC.items():
            sid = writer.register_schema(schema_name, "protobuf", fmt.schema_data(schema_name))
            channels[topic] = writer.register_channel(topic, "protobuf", sid)
        EpisodeMsg = fmt.message_class("rewardless.Episode")
        OracleMsg = fmt.message_class("rewardless.OracleLabels")
        ImageMsg = fmt.message_class("foxglove.CompressedImage")
        frame = 0
        for e, ep in enumerate(episodes):
            t0 = fmt.log_time(e, 0)
            msg = EpisodeMsg(
                episode=e,
                task_id=int(ep.task_id),
                task=tasks[ep.task_id],
                reset_seed=int(ep.reset_seed),
                policy=ep.policy,
                length=ep.length,
            )
            fmt.encode_array(msg.observations, ep.observations.astype(np.float32))
            fmt.encode_array(msg.actions, ep.actions.astype(np.float32))
            fmt.encode_array(msg.terminated, ep.terminated.astype(bool))
            fmt.encode_array(msg.truncated, ep.truncated.astype(bool))
            writer.add_message(channels[fmt.TOPIC_EPISODE], t0, msg.SerializeToString(), t0, e)
            oracle = OracleMsg(episode=e, tasks=list(tasks))
            fmt.encode_array(oracle.rewards, ep.rewards.astype(np.float32))
            fmt.encode_array(oracle.successes, ep.successes.astype(bool))
            writer.add_message(channels[fmt.TOPIC_ORACLE], t0, oracle.SerializeToString(), t0, e)
            if ep.images is not None:
                for t, img in enumerate(ep.images):
                    ts = fmt.log_time(e, t)
                    image = ImageMsg(frame_id="camera", format="png", data=encode_png(img))
                    image.timestamp.FromNanoseconds(ts)
                    writer.add_message(
                        channels[fmt.TOPIC_IMAGE], ts, image.SerializeToString(), ts, frame
                    )
                    frame += 1
            count += 1
        writer.finish()
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(tmp, path)
    return count
