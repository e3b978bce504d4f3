"""Writing files so that a crash never leaves one half-written."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from benchmark.errors import RewardlessError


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


#: The largest JSON file the suite reads, by kind (`read_json`): far above any real one (a
#: cpu result is ~0.1 MB, the largest dataset manifest 0.06 MB), far below what hurts a build.
JSON_LIMITS = {"result": 32 << 20, "manifest": 8 << 20, "verification": 4 << 20}
#: The largest small text file read whole (a submission's metadata).
TEXT_LIMIT = 64 << 10


class UnreadableFile(ValueError):
    """A file the suite will not read: too large, not UTF-8, not JSON, or nested too deep."""


def read_text(path: Path, limit: int = TEXT_LIMIT) -> str:
    """The UTF-8 text of `path`, refusing a file over `limit` bytes before reading it.

    Raises:
        UnreadableFile: Over the limit or not UTF-8, naming the file.
        OSError: It cannot be opened.
    """
    path = Path(path)
    size = path.stat().st_size
    if size > limit:
        raise UnreadableFile(f"{path}: {size:,} bytes, over the {limit:,} this file may hold")
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as err:
        raise UnreadableFile(f"{path}: not UTF-8 text (byte {err.start}: "
                             f"{err.object[err.start:err.start + 1]!r})") from None


def read_json(path: Path, kind: str) -> object:
    """The JSON value of `path`, a file of `kind` (`JSON_LIMITS`), read with bounded cost.

    Raises:
        UnreadableFile: Over its kind's size, not UTF-8, not JSON, or nested deeper than the
            parser's recursion allows (a hostile file), naming the file.
        OSError: It cannot be opened.
    """
    text = read_text(path, JSON_LIMITS[kind])
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise UnreadableFile(f"{path}: not JSON ({err})") from None
    except RecursionError:
        raise UnreadableFile(f"{path}: nested too deeply to be a {kind} file") from None


#: Free space a command asks of a folder before it starts writing there (results, checkpoints,
#: tables, the site): a run's checkpoints are a few MB, a table or page a few hundred KB.
MIN_FREE_BYTES = 256 << 20


class OutputError(RewardlessError):
    """A folder the suite must write into cannot take it: read-only, not a folder, or full."""


def check_output_dir(path: Path, what: str, need: int = MIN_FREE_BYTES) -> None:
    """Before any work: `path` exists (made if need be), takes a file, and has `need` bytes free.

    Raises:
        OutputError: Naming the folder, what was to go there and what is wrong.
    """
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=path, prefix=".rewardless-probe.")
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise OutputError(f"{path}: cannot write {what} there ({err.strerror or err})") from None
    free = shutil.disk_usage(path).free
    if free < need:
        raise OutputError(f"{path}: {free / 1e6:.0f} MB free for {what}, at least "
                          f"{need / 1e6:.0f} MB needed; free some space or point the output "
                          "elsewhere")
