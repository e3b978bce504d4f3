"""Writing files so that a crash never leaves one half-written."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO


def write_atomic(path: Path, data: bytes | str) -> None:
    """Write `data` to a temp file beside `path`, fsync it, then rename it onto `path`.

    Readers see either the old file or the complete new one, never a part; the temp file is
    removed if writing fails. The file is readable by others (0644 less the umask), as a shared
    cache or checkout needs (a temp file would otherwise keep mkstemp's private 0600).
    """
    raw = data.encode() if isinstance(data, str) else data
    with atomic_file(path) as f:
        f.write(raw)


@contextlib.contextmanager
def atomic_file(path: Path) -> Iterator[BinaryIO]:
    """A binary file that appears at `path` complete, or not at all (as `write_atomic`).

    For writers that stream (``np.savez(f, ...)``): the body writes to a temp file beside
    `path`; on a clean exit it is fsynced and renamed onto `path`, on an exception removed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".partial")
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    """The process umask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
