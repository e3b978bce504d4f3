"""Run state on disk: one file per checkpoint, with a checksum of its payload (issue 47).

A checkpoint is ``rewardless-checkpoint/1 sha256=<hex>`` and a newline, then what ``torch.save``
wrote; it is written to a temporary file and renamed into place. `read` checks the sha256 before
anything is unpickled: a flipped or lost byte (a bad disk, a copy cut short) is caught there,
the file is set aside as ``<name>.unusable`` and the run starts over, saying so, instead of
resuming from weights that silently differ (measured before this: a flipped byte loaded and
changed the final result). Files written before the header existed have none and load as
they are. Loading is ``torch.load(weights_only=True)``: tensors, numbers, strings and
containers only, so a checkpoint can never run code.
"""

from __future__ import annotations

import hashlib
import io
import os
import sys
from pathlib import Path
from typing import Any

import torch

#: The first bytes of a checkpoint with a checksum; the payload's sha256 follows, then a newline.
MAGIC = b"rewardless-checkpoint/1 sha256="


class CheckpointError(Exception):
    """A checkpoint that cannot be used (unreadable, damaged, not a checkpoint); says why."""


def save(path: Path, state: dict[str, Any]) -> None:
    """Write `state` to `path` atomically, with the sha256 of its payload in front."""
    buffer = io.BytesIO()
    torch.save(state, buffer)
    payload = buffer.getvalue()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with tmp.open("wb") as f:
        f.write(MAGIC + hashlib.sha256(payload).hexdigest().encode() + b"\n")
        f.write(payload)
    os.replace(tmp, path)


def load(path: Path) -> dict[str, Any]:
    """The state saved at `path`, its checksum verified first.

    Raises:
        CheckpointError: unreadable, damaged (checksum mismatch), or not a checkpoint's dict.
    """
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise CheckpointError(f"cannot be read ({err.strerror})") from None
    if raw.startswith(MAGIC):
        head, _, payload = raw.partition(b"\n")
        want = head[len(MAGIC):].decode("ascii", "replace")
        got = hashlib.sha256(payload).hexdigest()
        if got != want:
            raise CheckpointError(f"is damaged: its payload's sha256 is {got[:12]}, it was saved "
                                  f"as {want[:12]} (a changed or lost byte)")
        stream: Any = io.BytesIO(payload)
    else:  # written before checkpoints carried a checksum
        stream = io.BytesIO(raw)
    try:  # weights_only: tensors, numbers, strings and containers; loading never runs code
        state = torch.load(stream, weights_only=True)
    except Exception as err:  # truncated, corrupt, or holding objects that would run code
        raise CheckpointError(f"cannot be read ({type(err).__name__}: {err})") from None
    if not isinstance(state, dict):
        raise CheckpointError(f"holds a {type(state).__name__}, not a checkpoint")
    return state


def read(path: Path) -> dict[str, Any] | None:
    """The checkpoint at `path`, or None when there is none or it cannot be used (set aside)."""
    if not path.exists():
        return None
    try:
        return load(path)
    except CheckpointError as err:
        set_aside(path, str(err))
        return None


def set_aside(path: Path, why: str) -> None:
    """Rename a checkpoint the run cannot use to ``<name>.unusable``, saying so on stderr."""
    aside = path.with_name(path.name + ".unusable")
    os.replace(path, aside)
    print(f"{path}: {why}; moved to {aside.name}, the run starts over", file=sys.stderr)
