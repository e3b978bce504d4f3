"""Fetch dataset files from the mirrors a manifest lists, resumably and verified.

A file is downloaded into ``<dest>.partial`` next to its destination, checked against the
manifest's size and sha256, flushed to disk and only then renamed onto ``dest`` with
`os.replace`, so ``dest`` is either absent, the previous complete file, or the new complete file -
never half-written. A partial left by an interrupted run (or by a mirror that kept dropping the
connection) is resumed with an HTTP ``Range`` request.

Mirrors are tried in order; the ``REWARDLESS_MIRRORS`` environment variable (comma-separated
bases) puts extra mirrors in front of the manifest's, see `mirror_urls`. Supported schemes are
``http://``, ``https://`` (stdlib `urllib.request`, honouring the usual ``*_proxy`` variables)
and ``file://``.

Failure handling, per mirror:

* connection dropped mid-body (short read, reset, ``IncompleteRead``, read timeout), no response,
  or HTTP 408/425/429/5xx: retry the same mirror, resuming from the partial's length, up to
  ``retries_per_mirror`` times with a short exponential back-off, then move on;
* cannot connect, other HTTP errors (404, 403, ...), a size the server announces that differs
  from the manifest's, a missing local file, an unsupported scheme: move on at once;
* complete but wrong size or sha256: delete the partial and move on. If the attempt had resumed
  from bytes already on disk (which may be stale), the mirror first gets one fresh try from 0;
* a stall - no response headers within `HEADERS_DEADLINE_S` of connecting (one deadline for
  connect and headers: a socket timeout bounds each read only), a body slower than the
  low-speed limit or past `MIRROR_DEADLINE_S`, read timeouts on every attempt: move on at once,
  and (with ``given_up``, as `benchmark.data.catalog` passes it) skip that mirror for the
  dataset's other files, so a stalled mirror costs at most ~2 minutes per dataset.

Range replies: ``206`` whose ``Content-Range`` starts at our offset is appended; ``200`` (server
ignores ``Range``) restarts from 0; ``416`` means we may already hold the whole file, so it is
verified.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import http.client
import os
import re
import socket
import threading
import time
import urllib.error
import urllib.parse
import urllib.request
from collections.abc import Callable, MutableMapping, Sequence
from pathlib import Path
from typing import BinaryIO

from benchmark import __version__
from benchmark.errors import DownloadError

__all__ = ["CHUNK_SIZE", "MIRRORS_ENV", "fetch_file", "mirror_urls", "sha256_file"]

MIRRORS_ENV = "REWARDLESS_MIRRORS"
"""Environment variable with extra, comma-separated mirror bases, tried before the manifest's."""

CHUNK_SIZE = 1 << 20
"""Bytes read per chunk when hashing and copying (1 MiB)."""

_SCHEMES = frozenset({"http", "https", "file"})
# Worth a second attempt at the same mirror: timeouts, rate limits, overloaded or restarting hosts.
_TRANSIENT_HTTP = frozenset({408, 425, 429, 500, 502, 503, 504})
_RETRY_BACKOFF_S = 0.5  # first retry waits this long, doubling per retry; tests set it to 0
_RETRY_BACKOFF_MAX_S = 8.0
#: A mirror that delivers less than LOW_SPEED_BYTES_PER_S on average over LOW_SPEED_WINDOW_S (curl's
#: --speed-limit / --speed-time), or no whole file within MIRROR_DEADLINE_S, is given up and the
#: next one tried; the partial file is kept for it to resume.
LOW_SPEED_BYTES_PER_S = 10_000
LOW_SPEED_WINDOW_S = 30.0
MIRROR_DEADLINE_S = 3600.0
#: From opening the connection to the end of the response's headers. A socket timeout bounds
#: each read only, so a server that trickles its status line and headers a byte at a time would
#: hold a download for ever; past this the connection is shut down and the mirror given up.
HEADERS_DEADLINE_S = 60.0
_USER_AGENT = f"rewardless/{__version__}"
_SHA256_RE = re.compile(r"[0-9a-fA-F]{64}")
_CONTENT_RANGE_RE = re.compile(r"bytes\s+(\d+)-(\d+)/(\d+|\*)")
_UNSATISFIED_RANGE_RE = re.compile(r"bytes\s+\*/(\d+)")


class _RetryMirror(Exception):
    """This attempt failed in a way that another attempt at the same mirror may fix."""


class _MirrorFailed(Exception):
    """This mirror cannot deliver the file; the message says why.

    ``stalled``: it stopped delivering (headers or body past their deadline, slower than the
    low-speed limit, read timeouts on every attempt), so it is given up for the other files of
    the same dataset too (`fetch_file`'s ``given_up``).
    """

    def __init__(self, message: str, stalled: bool = False) -> None:
        super().__init__(message)
        self.stalled = stalled


def sha256_file(path: Path | str) -> str:
    """Return the hex sha256 of a file, read in 1 MiB chunks.

    Args:
        path: The file to hash.

    Returns:
        The lowercase hexadecimal digest (64 characters).
    """
    digest = hashlib.sha256()
    buffer = bytearray(CHUNK_SIZE)
    view = memoryview(buffer)
    with open(path, "rb", buffering=0) as f:
        while n := f.readinto(buffer):
            digest.update(view[:n])
    return digest.hexdigest()


def mirror_urls(mirrors: Sequence[str], relpath: str) -> list[str]:
    """Join each mirror base with a file's path relative to the dataset's root.

    Bases from the ``REWARDLESS_MIRRORS`` environment variable (comma-separated; blanks ignored)
    come first, then ``mirrors``; a URL that appears twice is kept at its first position. A base is
    ``http(s)://host/prefix/`` or ``file:///dir/`` (the trailing slash is optional); a bare absolute
    path ``/dir`` is taken as ``file:///dir/``.

    Args:
        mirrors: Mirror bases, usually the manifest's list.
        relpath: The file's ``/``-separated path below a mirror base, e.g.
            ``"doordrawer/multitask-v1/shard-00000.mcap"``. It is percent-encoded when joined.
            ``""`` returns the (validated, de-duplicated) bases themselves, which tells a caller
            whether any mirror is configured at all.

    Returns:
        The URLs to try, in order.

    Raises:
        DownloadError: ``relpath`` is absolute, climbs out of the base (``..``) or has empty
            components, or a mirror base is not a usable http(s)/file URL. The message names the
            file and the mirror (and whether it came from ``$REWARDLESS_MIRRORS``).
    """
    rel = _check_relpath(relpath)
    from_env = [m.strip() for m in os.environ.get(MIRRORS_ENV, "").split(",") if m.strip()]
    sources = [(m, f"${MIRRORS_ENV}") for m in from_env]
    sources += [(m, "the mirror list") for m in mirrors]
    urls: list[str] = []
    for base, source in sources:
        url = _mirror_base(base, source, relpath) + urllib.parse.quote(rel, safe="/")
        if url not in urls:
            urls.append(url)
    return urls


def fetch_file(
    urls: Sequence[str],
    dest: Path,
    *,
    sha256: str,
    size: int | None = None,
    progress: Callable[[int], None] | None = None,
    timeout: float = 30.0,
    retries_per_mirror: int = 3,
    given_up: MutableMapping[str, str] | None = None,
) -> Path:
    """Download one file from the first mirror that delivers it intact.

    The caller decides whether ``dest`` needs fetching; an existing ``dest`` is replaced only by a
    verified new copy. An existing ``<dest>.partial`` is resumed. Not safe for two processes
    fetching the same ``dest`` at once.

    Args:
        urls: Mirror URLs of this file, tried in order (see `mirror_urls`).
        dest: Where the verified file ends up. Missing parent directories are created.
        sha256: Expected hex sha256 of the whole file.
        size: Expected size in bytes, if known; checked before hashing and against what servers
            announce, and lets a complete partial skip the network.
        progress: Called with byte increments; the running sum always equals the partial file's
            length, so bytes already on disk are reported at the start, and a restart (server
            ignoring ``Range``, bad checksum) reports a negative increment. Wire it to
            ``rich.progress.Progress.advance``.
        timeout: Socket timeout in seconds for connecting and for each read.
        retries_per_mirror: Further attempts at the same mirror after a dropped connection or a
            transient HTTP error, each resuming where the last stopped (0 = one attempt).
        given_up: Shared by the files of one dataset: mirror host (``scheme://host:port``) ->
            why it stalled. A mirror that stalls on one file is recorded here and not asked for
            the others, so a stalled mirror costs one file's worth of waiting per dataset: at
            most ``max(HEADERS_DEADLINE_S, LOW_SPEED_WINDOW_S, (retries_per_mirror + 1) *
            timeout)``, 2 minutes at the defaults.

    Returns:
        ``dest``.

    Raises:
        DownloadError: Every mirror failed (the message names ``dest`` and each mirror with its
            reason; a resumable ``.partial`` may be left behind), or the partial cannot be written.
        ValueError: ``urls`` is empty or a single string, ``sha256`` is not 64 hex digits, or
            ``size``, ``timeout`` or ``retries_per_mirror`` is out of range.
    """
    dest = Path(dest)
    _check_arguments(urls, dest, sha256, size, timeout, retries_per_mirror)
    sha256 = sha256.lower()
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        msg = f"cannot create directory {dest.parent} for {dest.name}: {exc}"
        raise DownloadError(msg) from exc
    partial = _Partial(dest.with_name(dest.name + ".partial"), progress)
    partial.report(partial.length())  # bytes kept from an earlier run count as done
    failures: list[tuple[str, str]] = []
    for url in urls:
        host = _host(url)
        if given_up is not None and host in given_up:
            failures.append((url, f"skipped: it stalled on an earlier file ({given_up[host]})"))
            continue
        try:
            problem = _try_mirror(url, partial, sha256, size, timeout, retries_per_mirror)
        except _MirrorFailed as exc:  # stalled: given up for this dataset's other files too
            problem = str(exc)
            if given_up is not None and host:
                given_up[host] = problem
        if problem is None:
            _commit(partial.path, dest)
            return dest
        failures.append((url, problem))
    lines = [f"could not download {dest.name} to {dest}: all {len(failures)} mirror(s) failed:"]
    lines += [f"  - {url}: {problem}" for url, problem in failures]
    if kept := partial.length():
        lines.append(f"{kept} bytes are kept in {partial.path} and will be resumed next time")
    raise DownloadError("\n".join(lines))


class _Partial:
    """The ``.partial`` file being filled, and the progress callback that mirrors its length."""

    def __init__(self, path: Path, progress: Callable[[int], None] | None) -> None:
        self.path = path
        self._progress = progress

    def length(self) -> int:
        try:
            return self.path.stat().st_size
        except FileNotFoundError:
            return 0

    def report(self, n: int) -> None:
        if n and self._progress is not None:
            self._progress(n)

    def touch(self) -> None:
        try:
            self.path.touch()
        except OSError as exc:
            raise DownloadError(f"cannot write {self.path}: {exc}") from exc

    def discard(self) -> None:
        n = self.length()
        self.path.unlink(missing_ok=True)
        self.report(-n)

    def append_from(self, source: BinaryIO, expected: int | None, size: int | None = None,
                    deadline: float | None = None) -> None:
        """Append ``source`` to EOF; raise `_RetryMirror` if it ends short of ``expected`` bytes.

        Never writes past ``size`` (the manifest's size: a server that sends more is cut off
        there, verification then judges the bytes), and gives the mirror up (`_MirrorFailed`)
        when it is slower than the low-speed limit or past ``deadline`` (``time.monotonic``).
        """
        received = 0
        window_start, window_bytes = time.monotonic(), 0
        read = getattr(source, "read1", source.read)  # what has arrived, not a full chunk
        try:
            out = open(self.path, "ab")  # closed by the with below
        except OSError as exc:
            raise DownloadError(f"cannot write {self.path}: {exc}") from exc
        with out:
            while True:
                room = CHUNK_SIZE if size is None else min(CHUNK_SIZE, size - self.length())
                if room <= 0:
                    break  # the manifest size is reached: the rest the server sends is not ours
                try:
                    chunk = read(room)
                except (http.client.HTTPException, OSError) as exc:  # IncompleteRead, RST, timeout
                    raise _RetryMirror(
                        f"connection dropped after {received} bytes of the body "
                        f"({type(exc).__name__}: {exc})"
                    ) from exc
                if not chunk:
                    break
                try:
                    out.write(chunk)
                except OSError as exc:  # disk full etc.: no mirror can fix that
                    raise DownloadError(f"cannot write {self.path}: {exc}") from exc
                received += len(chunk)
                self.report(len(chunk))
                now = time.monotonic()
                if deadline is not None and now > deadline:
                    raise _MirrorFailed(f"no whole file within {MIRROR_DEADLINE_S:g} s "
                                        f"({received} bytes in this request)", stalled=True)
                window_bytes += len(chunk)
                if now - window_start >= LOW_SPEED_WINDOW_S:
                    rate = window_bytes / (now - window_start)
                    if rate < LOW_SPEED_BYTES_PER_S:
                        raise _MirrorFailed(
                            f"too slow: {rate:.0f} bytes/s over {now - window_start:.0f} s "
                            f"(limit {LOW_SPEED_BYTES_PER_S} bytes/s)", stalled=True)
                    window_start, window_bytes = now, 0
        if expected is not None and received < expected:
            raise _RetryMirror(f"connection closed after {received} of {expected} bytes")


def _check_arguments(
    urls: Sequence[str],
    dest: Path,
    sha256: str,
    size: int | None,
    timeout: float,
    retries_per_mirror: int,
) -> None:
    if isinstance(urls, str):
        raise ValueError(f"{dest.name}: urls must be a sequence of URLs, not one string {urls!r}")
    if not urls:
        raise ValueError(f"{dest.name}: no mirror URLs given")
    if not isinstance(sha256, str) or not _SHA256_RE.fullmatch(sha256):
        raise ValueError(f"{dest.name}: sha256 must be 64 hex digits, got {sha256!r}")
    if size is not None and (isinstance(size, bool) or not isinstance(size, int) or size < 0):
        raise ValueError(f"{dest.name}: size must be a non-negative int or None, got {size!r}")
    if not timeout > 0:
        raise ValueError(f"{dest.name}: timeout must be positive, got {timeout!r}")
    if retries_per_mirror < 0:
        raise ValueError(f"{dest.name}: retries_per_mirror must be >= 0, got {retries_per_mirror}")


def _host(url: str) -> str:
    """``scheme://netloc`` of an http(s) URL ("" for other schemes)."""
    parts = urllib.parse.urlsplit(url)
    return f"{parts.scheme.lower()}://{parts.netloc}" if parts.scheme.lower() in (
        "http", "https") else ""


def _try_mirror(
    url: str,
    partial: _Partial,
    sha256: str,
    size: int | None,
    timeout: float,
    retries: int,
) -> str | None:
    """Fetch and verify from one mirror; return None on success, else the reason it failed.

    Raises:
        _MirrorFailed: Only when the mirror stalled (``stalled``), so the caller can give it up.
    """
    scheme = urllib.parse.urlsplit(url).scheme.lower()
    if scheme not in _SCHEMES:
        return f"unsupported URL scheme {scheme + '://' if scheme else url!r}"
    while True:
        resumed = partial.length() > 0
        try:
            if scheme == "file":
                _fetch_local(url, partial, size)
            else:
                _fetch_http(url, partial, size, timeout, retries)
        except _MirrorFailed as exc:
            if exc.stalled:
                raise
            return str(exc)
        problem = _verify(partial.path, size, sha256)
        if problem is None:
            return None
        partial.discard()
        if not resumed:
            return problem
        # The bytes we resumed from may be stale (an older run, another mirror): start afresh once.
        # The partial is gone now, so the next pass has resumed == False and ends the loop.


def _fetch_http(
    url: str,
    partial: _Partial,
    size: int | None,
    timeout: float,
    retries: int,
) -> None:
    """Bring the partial up to the whole file from an http(s) mirror, retrying dropped transfers."""
    deadline = time.monotonic() + MIRROR_DEADLINE_S  # for this mirror, retries included
    last: _RetryMirror | None = None
    for attempt in range(retries + 1):
        if attempt:
            time.sleep(min(_RETRY_BACKOFF_S * 2 ** (attempt - 1), _RETRY_BACKOFF_MAX_S))
        if size is not None:
            have = partial.length()
            if have == size:
                partial.touch()  # (a 0-byte file has no partial yet)
                return  # nothing left to fetch; verification decides whether it is right
            if have > size:
                partial.discard()
        try:
            _http_attempt(url, partial, size, timeout, deadline)
            return
        except _RetryMirror as exc:
            last = exc
    # Read timeouts on every attempt: the mirror stalls (silence, not a refusal).
    raise _MirrorFailed(f"{last} (gave up after {retries + 1} attempt(s))",
                        stalled=last is not None and "timed out" in str(last))


def _http_attempt(
    url: str,
    partial: _Partial,
    size: int | None,
    timeout: float,
    deadline: float | None = None,
) -> None:
    """One request: append the rest of the file to the partial, or raise why not."""
    offset = partial.length()
    headers = {"User-Agent": _USER_AGENT, "Accept-Encoding": "identity"}
    if offset:
        headers["Range"] = f"bytes={offset}-"
    watch = _HeadersWatch(HEADERS_DEADLINE_S)
    # Built per request (it sees the current proxy settings), its connections watched.
    opener = urllib.request.build_opener(_WatchedHTTPHandler(watch), _WatchedHTTPSHandler(watch))
    try:
        with watch:
            response = opener.open(urllib.request.Request(url, headers=headers), timeout=timeout)
    except urllib.error.HTTPError as exc:
        with exc:
            _http_error(exc, offset, partial)
        return
    except (urllib.error.URLError, http.client.HTTPException, OSError) as exc:
        if watch.fired:
            raise _MirrorFailed(f"no response headers within {HEADERS_DEADLINE_S:g} s",
                                stalled=True) from exc
        if isinstance(exc, urllib.error.URLError):  # refused, unknown host, TLS, connect timeout
            raise _MirrorFailed(f"cannot connect: {exc.reason}") from exc
        # connected, but no (complete) response
        raise _RetryMirror(f"no response ({type(exc).__name__}: {exc})") from exc
    if watch.fired:  # the cut connection ended the headers early: what was parsed is not them
        response.close()
        raise _MirrorFailed(f"no response headers within {HEADERS_DEADLINE_S:g} s", stalled=True)
    with response:
        status = response.status
        if status == 206:
            content_range = response.headers.get("Content-Range", "")
            match = _CONTENT_RANGE_RE.fullmatch(content_range.strip())
            if match is None:
                raise _MirrorFailed(f"HTTP 206 with unusable Content-Range {content_range!r}")
            start, end, total = int(match[1]), int(match[2]), match[3]
            if total != "*" and size is not None and int(total) != size:
                raise _MirrorFailed(f"server has a {total}-byte file, expected {size} bytes")
            if start != offset:
                partial.discard()
                raise _RetryMirror(f"asked for bytes={offset}-, got Content-Range {content_range}")
            expected: int | None = end - start + 1
        elif 200 <= status < 300 and status != 204:
            expected = _content_length(response)
            if size is not None and expected is not None and expected != size:
                raise _MirrorFailed(f"server sends {expected} bytes, expected {size} bytes")
            if offset:
                partial.discard()  # the server ignored Range and sends everything
        else:
            raise _MirrorFailed(f"unexpected HTTP {status} {response.reason}")
        partial.append_from(response, expected, size, deadline)
    if size is not None and (have := partial.length()) < size:
        raise _RetryMirror(f"connection closed at {have} of {size} bytes")


class _HeadersWatch:
    """Shuts a request's connection down if its response headers are not in by a deadline.

    Armed around ``opener.open`` (a ``with`` block, which ends when the headers are parsed);
    the connection classes below hand it their socket as soon as it is connected.
    """

    def __init__(self, seconds: float) -> None:
        self.seconds, self.fired = seconds, False
        self._sock: socket.socket | None = None
        self._lock = threading.Lock()
        self._timer = threading.Timer(seconds, self._fire)
        self._timer.daemon = True

    def watch(self, sock: socket.socket) -> None:
        with self._lock:
            self._sock = sock
            if self.fired:  # the deadline passed while connecting
                _shut(sock)

    def _fire(self) -> None:
        with self._lock:
            self.fired = True
            if self._sock is not None:
                _shut(self._sock)

    def __enter__(self) -> _HeadersWatch:
        self._timer.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._timer.cancel()


def _shut(sock: socket.socket) -> None:
    with contextlib.suppress(OSError):
        sock.shutdown(socket.SHUT_RDWR)


class _Watched:
    """A connection that hands its socket to the request's `_HeadersWatch` once connected."""

    sock: socket.socket

    def __init__(self, *args: object, watch: _HeadersWatch, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[call-arg]
        self._watch = watch

    def connect(self) -> None:
        super().connect()  # type: ignore[misc]
        self._watch.watch(self.sock)


class _WatchedHTTPConnection(_Watched, http.client.HTTPConnection):
    pass


class _WatchedHTTPSConnection(_Watched, http.client.HTTPSConnection):
    pass


class _WatchedHTTPHandler(urllib.request.HTTPHandler):
    def __init__(self, watch: _HeadersWatch) -> None:
        super().__init__()
        self._watch = watch

    def http_open(self, req: urllib.request.Request) -> http.client.HTTPResponse:
        return self.do_open(functools.partial(_WatchedHTTPConnection, watch=self._watch), req)


class _WatchedHTTPSHandler(urllib.request.HTTPSHandler):
    def __init__(self, watch: _HeadersWatch) -> None:
        super().__init__()
        self._watch = watch

    def https_open(self, req: urllib.request.Request) -> http.client.HTTPResponse:
        kwargs = {"context": self._context}  # as HTTPSHandler.https_open passes them
        if getattr(self, "_check_hostname", None) is not None:
            kwargs["check_hostname"] = self._check_hostname
        return self.do_open(functools.partial(_WatchedHTTPSConnection, watch=self._watch), req,
                            **kwargs)


def _http_error(exc: urllib.error.HTTPError, offset: int, partial: _Partial) -> None:
    """Turn an HTTP error status into a retry, a mirror failure, or (416) "you have it all"."""
    if exc.code == 416 and offset:
        content_range = exc.headers.get("Content-Range") or ""
        match = _UNSATISFIED_RANGE_RE.fullmatch(content_range.strip())
        if match is None or int(match[1]) == offset:
            return  # we already hold the whole file (as far as the server says); verify it
        partial.discard()
        raise _RetryMirror(f"HTTP 416: partial has {offset} bytes, server file {match[1]}")
    reason = f"HTTP {exc.code} {exc.reason}"
    if exc.code in _TRANSIENT_HTTP:
        raise _RetryMirror(reason)
    raise _MirrorFailed(reason)


def _content_length(response: http.client.HTTPResponse) -> int | None:
    value = response.headers.get("Content-Length")
    try:
        return int(value) if value is not None else None
    except ValueError:
        return None


def _fetch_local(url: str, partial: _Partial, size: int | None) -> None:
    """Bring the partial up to the whole file from a ``file://`` mirror."""
    parts = urllib.parse.urlsplit(url)
    if parts.netloc not in ("", "localhost"):
        raise _MirrorFailed(f"file:// URL with a host ({parts.netloc}) is not supported")
    source = Path(urllib.request.url2pathname(parts.path))
    try:
        with open(source, "rb") as src:
            total = os.fstat(src.fileno()).st_size
            if size is not None and total != size:
                raise _MirrorFailed(f"{source} has {total} bytes, expected {size} bytes")
            offset = partial.length()
            if offset > total:
                partial.discard()
                offset = 0
            src.seek(offset)
            partial.append_from(src, total - offset)
    except FileNotFoundError as exc:
        raise _MirrorFailed(f"no such file {source}") from exc
    except _RetryMirror as exc:
        raise _MirrorFailed(f"cannot read {source}: {exc}") from exc
    except OSError as exc:
        raise _MirrorFailed(f"cannot read {source}: {exc}") from exc


def _verify(path: Path, size: int | None, sha256: str) -> str | None:
    """Return why the downloaded file is not the expected one, or None if it is."""
    try:
        have = path.stat().st_size
    except FileNotFoundError:
        return "nothing was downloaded"
    if size is not None and have != size:
        return f"size mismatch: got {have} bytes, expected {size}"
    digest = sha256_file(path)
    if digest != sha256:
        return f"sha256 mismatch: got {digest}, expected {sha256}"
    return None


def _commit(partial: Path, dest: Path) -> None:
    """Make the verified partial durable, then atomically rename it onto ``dest``."""
    try:
        with open(partial, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(partial, dest)
    except OSError as exc:
        raise DownloadError(f"cannot move {partial} onto {dest}: {exc}") from exc
    if os.name == "posix":  # persist the rename itself; not every filesystem allows this
        with contextlib.suppress(OSError):
            fd = os.open(dest.parent, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)


def _check_relpath(relpath: str) -> str:
    if not isinstance(relpath, str):
        raise DownloadError(f"file path {relpath!r} is not a string")
    if not relpath:
        return relpath  # the bases themselves
    problem = None
    if "\\" in relpath:
        problem = "uses backslashes (use '/')"
    elif relpath.startswith("/"):
        problem = "is absolute (it must be relative to the mirror base)"
    elif any(part in ("", ".", "..") for part in relpath.split("/")):
        problem = "has an empty, '.' or '..' component"
    elif any(ord(c) < 32 or ord(c) == 127 for c in relpath):
        problem = "contains control characters"
    if problem:
        raise DownloadError(f"file path {relpath!r} {problem}")
    return relpath


def _mirror_base(base: str, source: str, relpath: str) -> str:
    """Validate one mirror base and return it with a trailing slash."""
    if os.path.isabs(base) and "://" not in base:
        base = Path(base).as_uri()
    parts = urllib.parse.urlsplit(base)
    scheme = parts.scheme.lower()
    problem = None
    if scheme not in _SCHEMES:
        problem = "is not an http://, https:// or file:// URL"
    elif scheme in ("http", "https") and not parts.hostname:
        problem = "has no host"
    elif scheme == "file" and parts.netloc not in ("", "localhost"):
        problem = "is a file:// URL with a host (use file:///dir/)"
    elif parts.query or parts.fragment:
        problem = "has a query or fragment"
    if problem:
        raise DownloadError(f"mirror {base!r} from {source} {problem} (while locating {relpath})")
    return base if base.endswith("/") else base + "/"
