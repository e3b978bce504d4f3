"""The exceptions Rewardless raises for problems a user can act on.

Everything the library raises on purpose derives from `RewardlessError`, so a caller (the CLI, a
notebook) can catch one type and show the message, which always names the file or dataset at fault.
Programming errors (a wrong argument type, an impossible value) stay `TypeError`/`ValueError`.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = ["CacheDirError", "DatasetError", "DownloadError", "ExportError", "RewardlessError",
           "unknown"]


class RewardlessError(Exception):
    """Base class of every error Rewardless raises on purpose."""


class DatasetError(RewardlessError):
    """A dataset cannot be used: bad file, checksum mismatch, unknown schema or unknown id."""


class DownloadError(RewardlessError):
    """A file could not be fetched from any of its mirrors (or the mirror list is unusable)."""


class CacheDirError(RewardlessError):
    """The data cache directory cannot be created, read or written."""


class ExportError(RewardlessError):
    """A dataset cannot be exported: unknown format, unwritable output, an export in the way."""


def unknown(kind: str, name: str, known: Iterable[str]) -> str:
    """One line for a name that is not one of `known`: the closest, else the whole list.

    The same form for suites, profiles, methods and dataset ids: ``unknown suite 'tyo'; did you
    mean 'toy'?`` or ``unknown suite 'x'; known: a, b, c``.
    """
    known = sorted(known)
    close = difflib.get_close_matches(name, known, n=3, cutoff=0.6)
    if close:
        return f"unknown {kind} {name!r}; did you mean {' or '.join(map(repr, close))}?"
    return f"unknown {kind} {name!r}; known: {', '.join(known)}"
