"""benchmark.data.download against real HTTP servers on 127.0.0.1 that misbehave on purpose."""

from __future__ import annotations

import hashlib
import random
import shutil
import socket
import ssl
import struct
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from benchmark.data import download
from benchmark.data.download import fetch_file, mirror_urls, sha256_file
from benchmark.errors import DownloadError, RewardlessError

pytestmark = pytest.mark.timeout(60)

# A little over 3 MiB: several 1 MiB chunks, and not a multiple of the chunk size.
PAYLOAD = random.Random(0).randbytes(3 * 2**20 + 12345)
SHA = hashlib.sha256(PAYLOAD).hexdigest()
HALF = len(PAYLOAD) // 2
CORRUPT = PAYLOAD[:HALF] + bytes([PAYLOAD[HALF] ^ 0xFF]) + PAYLOAD[HALF + 1 :]
FILE_PATH = "/data/shard-00000.mcap"


# ---------------------------------------------------------------------------- servers


@dataclass
class Mirror:
    """One local HTTP server, what it serves and every request it saw."""

    behaviour: Callable[[BaseHTTPRequestHandler, Mirror, int], None]
    payload: bytes = PAYLOAD
    requests: list[dict[str, str | None]] = field(default_factory=list)
    release: threading.Event = field(default_factory=threading.Event)
    port: int = 0
    scheme: str = "http"

    @property
    def url(self) -> str:
        return f"{self.scheme}://127.0.0.1:{self.port}{FILE_PATH}"

    @property
    def ranges(self) -> list[str | None]:
        return [r["range"] for r in self.requests]


class _Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"
    server: _Server

    def do_GET(self) -> None:  # noqa: N802 - http.server's naming
        mirror = self.server.mirror
        mirror.requests.append({"path": self.path, "range": self.headers.get("Range")})
        self.close_connection = True
        if self.path != FILE_PATH:
            self.send_error(404)
            return
        mirror.behaviour(self, mirror, len(mirror.requests))

    def log_message(self, format: str, *args: object) -> None:  # noqa: A002
        pass  # keep test output quiet


class _Server(ThreadingHTTPServer):
    mirror: Mirror

    def handle_error(self, request: object, client_address: object) -> None:
        pass  # a client that hangs up on a hostile handler is the point, not a test failure


@pytest.fixture
def serve() -> Iterator[Callable[..., Mirror]]:
    """Start local servers on demand; all are shut down after the test."""
    started: list[tuple[_Server, threading.Thread]] = []

    def start(
        behaviour: Callable[..., None],
        payload: bytes = PAYLOAD,
        tls: ssl.SSLContext | None = None,
    ) -> Mirror:
        server = _Server(("127.0.0.1", 0), _Handler)
        if tls is not None:
            server.socket = tls.wrap_socket(server.socket, server_side=True)
        server.mirror = Mirror(
            behaviour, payload, port=server.server_address[1], scheme="https" if tls else "http"
        )
        thread = threading.Thread(
            target=server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True
        )
        thread.start()
        started.append((server, thread))
        return server.mirror

    yield start
    for server, thread in started:
        server.mirror.release.set()  # unblock a stalled handler
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)


@pytest.fixture(scope="module")
def tls_cert(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A self-signed certificate for 127.0.0.1 (skips the test when openssl is missing)."""
    openssl = shutil.which("openssl")
    if openssl is None:
        pytest.skip("openssl is needed to make a test certificate")
    folder = tmp_path_factory.mktemp("tls")
    cert, key = folder / "cert.pem", folder / "key.pem"
    made = subprocess.run(
        [openssl, "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
         "-subj", "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1",
         "-keyout", str(key), "-out", str(cert)],
        capture_output=True,
        timeout=30,
        check=False,
    )  # fmt: skip
    if made.returncode != 0:
        pytest.skip(f"openssl could not make a test certificate: {made.stderr[-300:]!r}")
    return cert, key


@pytest.fixture(autouse=True)
def _isolated(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(download, "_RETRY_BACKOFF_S", 0.0)
    monkeypatch.delenv(download.MIRRORS_ENV, raising=False)
    for var in ("http_proxy", "https_proxy", "all_proxy", "HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY"):
        monkeypatch.delenv(var, raising=False)  # traffic must go straight to 127.0.0.1


def _body_range(handler: BaseHTTPRequestHandler, payload: bytes) -> tuple[int, int | None]:
    """(status, start) the Range header asks for; start None means 416."""
    header = handler.headers.get("Range")
    if not header:
        return 200, 0
    start = int(header.removeprefix("bytes=").split("-")[0])
    return (206, start) if start < len(payload) else (416, None)


def _respond(
    handler: BaseHTTPRequestHandler,
    payload: bytes,
    *,
    honour_range: bool = True,
    drop: str | None = None,
    stall: threading.Event | None = None,
) -> None:
    """Answer like a static file server; optionally cut the body off halfway.

    ``drop="fin"`` closes the socket cleanly (a short read), ``drop="rst"`` resets it; ``stall``
    stops sending halfway until the event is set (a client read timeout).
    """
    status, start = _body_range(handler, payload) if honour_range else (200, 0)
    if start is None:
        handler.send_response(416)
        handler.send_header("Content-Range", f"bytes */{len(payload)}")
        handler.send_header("Content-Length", "0")
        handler.end_headers()
        return
    body = payload[start:]
    handler.send_response(status)
    if status == 206:
        handler.send_header("Content-Range", f"bytes {start}-{len(payload) - 1}/{len(payload)}")
    handler.send_header("Content-Length", str(len(body)))  # the full length, even when dropping
    handler.send_header("Accept-Ranges", "bytes")
    handler.end_headers()
    if drop is None and stall is None:
        handler.wfile.write(body)
        return
    handler.wfile.write(body[: len(body) // 2])
    handler.wfile.flush()
    if stall is not None:
        stall.wait(timeout=3)
    if drop == "rst":  # SO_LINGER 0: close() sends RST instead of FIN
        handler.connection.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    else:
        handler.connection.shutdown(socket.SHUT_RDWR)


def good(handler: BaseHTTPRequestHandler, mirror: Mirror, n: int) -> None:
    _respond(handler, mirror.payload)


def drops_first(kind: str) -> Callable[[BaseHTTPRequestHandler, Mirror, int], None]:
    def behaviour(handler: BaseHTTPRequestHandler, mirror: Mirror, n: int) -> None:
        _respond(handler, mirror.payload, drop=kind if n == 1 else None)

    return behaviour


def always_drops(handler: BaseHTTPRequestHandler, mirror: Mirror, n: int) -> None:
    _respond(handler, mirror.payload, drop="fin")


def stalls_first(handler: BaseHTTPRequestHandler, mirror: Mirror, n: int) -> None:
    _respond(handler, mirror.payload, stall=mirror.release if n == 1 else None)


def ignores_range(handler: BaseHTTPRequestHandler, mirror: Mirror, n: int) -> None:
    _respond(handler, mirror.payload, honour_range=False)


def not_found(handler: BaseHTTPRequestHandler, mirror: Mirror, n: int) -> None:
    handler.send_error(404)


def busy_first(handler: BaseHTTPRequestHandler, mirror: Mirror, n: int) -> None:
    if n == 1:
        handler.send_error(503)
    else:
        _respond(handler, mirror.payload)


def refused_url() -> str:
    """A URL on a local port nobody listens on."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    return f"http://127.0.0.1:{port}{FILE_PATH}"


class Progress:
    def __init__(self) -> None:
        self.increments: list[int] = []

    def __call__(self, n: int) -> None:
        self.increments.append(n)

    @property
    def total(self) -> int:
        return sum(self.increments)


def _partial(dest: Path) -> Path:
    return dest.with_name(dest.name + ".partial")


def _fetch(urls: list[str], dest: Path, **kwargs: object) -> Path:
    kwargs.setdefault("sha256", SHA)
    kwargs.setdefault("size", len(PAYLOAD))
    kwargs.setdefault("timeout", 5.0)
    return fetch_file(urls, dest, **kwargs)  # type: ignore[arg-type]


# ---------------------------------------------------------------------------- happy paths


def test_downloads_verifies_and_renames(serve: Callable[..., Mirror], tmp_path: Path) -> None:
    mirror = serve(good)
    dest = tmp_path / "cache" / "shard.mcap"  # parent does not exist yet
    progress = Progress()
    assert _fetch([mirror.url], dest, progress=progress) == dest
    assert dest.read_bytes() == PAYLOAD
    assert not _partial(dest).exists()
    assert progress.total == len(PAYLOAD) and all(n > 0 for n in progress.increments)
    assert mirror.ranges == [None]


def test_size_is_optional_and_sha_case_insensitive(
    serve: Callable[..., Mirror], tmp_path: Path
) -> None:
    mirror = serve(good)
    dest = _fetch([mirror.url], tmp_path / "f", size=None, sha256=SHA.upper())
    assert dest.read_bytes() == PAYLOAD


@pytest.mark.parametrize("size", [0, None])
def test_empty_file(serve: Callable[..., Mirror], tmp_path: Path, size: int | None) -> None:
    mirror = serve(good, payload=b"")
    dest = _fetch([mirror.url], tmp_path / "f", size=size, sha256=hashlib.sha256(b"").hexdigest())
    assert dest.read_bytes() == b"" and not _partial(dest).exists()


@pytest.mark.parametrize("kind", ["fin", "rst"])
def test_dropped_connection_is_resumed_on_same_mirror(
    serve: Callable[..., Mirror], tmp_path: Path, kind: str
) -> None:
    mirror = serve(drops_first(kind))
    dest = tmp_path / "f"
    progress = Progress()
    _fetch([mirror.url], dest, progress=progress)
    assert dest.read_bytes() == PAYLOAD
    assert len(mirror.requests) == 2
    assert mirror.ranges[0] is None
    if kind == "fin":  # every byte sent before the FIN arrives; with RST the kernel may drop some
        assert mirror.ranges[1] == f"bytes={HALF}-"
    assert progress.total == len(PAYLOAD)


def test_short_read_is_detected_from_content_length_alone(
    serve: Callable[..., Mirror], tmp_path: Path
) -> None:
    mirror = serve(drops_first("fin"))
    _fetch([mirror.url], tmp_path / "f", size=None)  # no manifest size to compare against
    assert (tmp_path / "f").read_bytes() == PAYLOAD
    assert mirror.ranges == [None, f"bytes={HALF}-"]


def test_read_timeout_is_retried(serve: Callable[..., Mirror], tmp_path: Path) -> None:
    mirror = serve(stalls_first)
    dest = _fetch([mirror.url], tmp_path / "f", timeout=0.3)
    assert dest.read_bytes() == PAYLOAD
    assert len(mirror.requests) == 2 and mirror.ranges[0] is None
    # A timed-out read discards the bytes of its unfinished chunk, so it resumes at or before HALF.
    resumed_at = int(str(mirror.ranges[1]).removeprefix("bytes=").removesuffix("-"))
    assert 0 < resumed_at <= HALF


def test_transient_http_error_is_retried(serve: Callable[..., Mirror], tmp_path: Path) -> None:
    mirror = serve(busy_first)
    assert _fetch([mirror.url], tmp_path / "f").read_bytes() == PAYLOAD
    assert len(mirror.requests) == 2


def test_partial_from_previous_run_is_resumed_with_range(
    serve: Callable[..., Mirror], tmp_path: Path
) -> None:
    mirror = serve(good)
    dest = tmp_path / "f"
    third = len(PAYLOAD) // 3
    _partial(dest).write_bytes(PAYLOAD[:third])
    progress = Progress()
    _fetch([mirror.url], dest, progress=progress)
    assert dest.read_bytes() == PAYLOAD
    assert mirror.ranges == [f"bytes={third}-"]  # one request, for the missing part only
    assert progress.increments[0] == third and progress.total == len(PAYLOAD)


def test_server_ignoring_range_restarts_from_zero(
    serve: Callable[..., Mirror], tmp_path: Path
) -> None:
    mirror = serve(ignores_range)
    dest = tmp_path / "f"
    _partial(dest).write_bytes(PAYLOAD[:HALF])
    progress = Progress()
    _fetch([mirror.url], dest, progress=progress)
    assert dest.read_bytes() == PAYLOAD  # not the first half twice
    assert mirror.ranges == [f"bytes={HALF}-"]
    assert -HALF in progress.increments and progress.total == len(PAYLOAD)


def test_complete_partial_answered_416_is_verified(
    serve: Callable[..., Mirror], tmp_path: Path
) -> None:
    mirror = serve(good)
    dest = tmp_path / "f"
    _partial(dest).write_bytes(PAYLOAD)
    _fetch([mirror.url], dest, size=None)  # without a size we must ask the server
    assert dest.read_bytes() == PAYLOAD
    assert mirror.ranges == [f"bytes={len(PAYLOAD)}-"]


def test_complete_partial_with_known_size_needs_no_request(
    serve: Callable[..., Mirror], tmp_path: Path
) -> None:
    mirror = serve(good)
    dest = tmp_path / "f"
    _partial(dest).write_bytes(PAYLOAD)
    _fetch([mirror.url], dest)
    assert dest.read_bytes() == PAYLOAD
    assert mirror.requests == []


def test_stale_partial_gets_one_fresh_try(serve: Callable[..., Mirror], tmp_path: Path) -> None:
    mirror = serve(good)
    dest = tmp_path / "f"
    _partial(dest).write_bytes(b"\0" * HALF)  # e.g. left by an older version of the file
    progress = Progress()
    _fetch([mirror.url], dest, progress=progress)
    assert dest.read_bytes() == PAYLOAD
    assert mirror.ranges == [f"bytes={HALF}-", None]
    assert progress.total == len(PAYLOAD)


def test_https_mirror_with_resume(
    serve: Callable[..., Mirror],
    tmp_path: Path,
    tls_cert: tuple[Path, Path],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    cert, key = tls_cert
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    context.load_cert_chain(cert, key)
    mirror = serve(drops_first("fin"), tls=context)
    monkeypatch.setenv("SSL_CERT_FILE", str(cert))  # the client trusts our test CA
    assert _fetch([mirror.url], tmp_path / "f").read_bytes() == PAYLOAD
    assert mirror.url.startswith("https://") and len(mirror.requests) == 2


def test_https_mirror_with_untrusted_certificate_fails_over(
    serve: Callable[..., Mirror], tmp_path: Path, tls_cert: tuple[Path, Path]
) -> None:
    cert, key = tls_cert
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
    context.load_cert_chain(cert, key)
    untrusted, ok = serve(good, tls=context), serve(good)
    assert _fetch([untrusted.url, ok.url], tmp_path / "f").read_bytes() == PAYLOAD
    assert untrusted.requests == []  # the handshake failed before any request


# ---------------------------------------------------------------------------- fallback


def test_corrupted_mirror_falls_back_to_next(serve: Callable[..., Mirror], tmp_path: Path) -> None:
    bad, ok = serve(good, payload=CORRUPT), serve(good)
    dest = tmp_path / "f"
    progress = Progress()
    _fetch([bad.url, ok.url], dest, progress=progress)
    assert dest.read_bytes() == PAYLOAD
    assert bad.ranges == [None] and ok.ranges == [None]  # corrupt bytes were not resumed from
    assert progress.total == len(PAYLOAD)


def test_missing_and_unreachable_mirrors_fall_back(
    serve: Callable[..., Mirror], tmp_path: Path
) -> None:
    missing, ok = serve(not_found), serve(good)
    urls = [f"ftp://127.0.0.1{FILE_PATH}", refused_url(), missing.url, ok.url]
    assert _fetch(urls, tmp_path / "f").read_bytes() == PAYLOAD
    assert len(missing.requests) == 1  # a 404 is not retried


def test_dropping_mirror_hands_its_partial_to_the_next(
    serve: Callable[..., Mirror], tmp_path: Path
) -> None:
    flaky, ok = serve(always_drops), serve(good)
    _fetch([flaky.url, ok.url], tmp_path / "f", retries_per_mirror=0)
    assert (tmp_path / "f").read_bytes() == PAYLOAD
    assert ok.ranges == [f"bytes={HALF}-"]


def test_announced_size_mismatch_fails_mirror_without_retry(
    serve: Callable[..., Mirror], tmp_path: Path
) -> None:
    mirror = serve(good)
    with pytest.raises(DownloadError, match=r"expected 7 bytes"):
        _fetch([mirror.url], tmp_path / "f", size=7)
    assert len(mirror.requests) == 1


def test_all_mirrors_bad_raises_naming_file_and_each_mirror(
    serve: Callable[..., Mirror], tmp_path: Path
) -> None:
    corrupt, missing, flaky = serve(good, payload=CORRUPT), serve(not_found), serve(always_drops)
    refused = refused_url()
    dest = tmp_path / "shard-00042.mcap"
    urls = [corrupt.url, missing.url, refused, f"ftp://127.0.0.1{FILE_PATH}", flaky.url]
    with pytest.raises(DownloadError) as info:
        _fetch(urls, dest, retries_per_mirror=2)
    message = str(info.value)
    assert "shard-00042.mcap" in message and str(dest) in message
    lines = message.splitlines()
    for url, reason in [
        (corrupt.url, "sha256 mismatch"),
        (missing.url, "HTTP 404"),
        (refused, "cannot connect"),
        (f"ftp://127.0.0.1{FILE_PATH}", "unsupported URL scheme"),
        (flaky.url, "gave up after 3 attempt(s)"),
    ]:
        assert any(url in line and reason in line for line in lines), (url, reason, message)
    assert isinstance(info.value, RewardlessError)
    # Retries are bounded and each resumes; the last one got half of what was left.
    assert len(flaky.requests) == 3 and flaky.ranges[1] == f"bytes={HALF}-"
    # Never a half-written dest: only the resumable partial is left.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shard-00042.mcap.partial"]
    assert 0 < _partial(dest).stat().st_size < len(PAYLOAD)


def test_failed_download_leaves_existing_dest_untouched(
    serve: Callable[..., Mirror], tmp_path: Path
) -> None:
    corrupt = serve(good, payload=CORRUPT)
    dest = tmp_path / "f"
    dest.write_bytes(b"previous version")
    with pytest.raises(DownloadError, match="sha256 mismatch"):
        _fetch([corrupt.url], dest)
    assert dest.read_bytes() == b"previous version"
    assert not _partial(dest).exists()  # the corrupt bytes are not kept for resuming


# ---------------------------------------------------------------------------- file://


def test_file_mirror(tmp_path: Path) -> None:
    source = tmp_path / "mirror" / "shard.mcap"
    source.parent.mkdir()
    source.write_bytes(PAYLOAD)
    dest = tmp_path / "cache" / "shard.mcap"
    progress = Progress()
    _fetch([source.as_uri()], dest, progress=progress)
    assert dest.read_bytes() == PAYLOAD and progress.total == len(PAYLOAD)


def test_file_mirror_resumes_partial(tmp_path: Path) -> None:
    source = tmp_path / "shard.mcap"
    source.write_bytes(PAYLOAD)
    dest = tmp_path / "cache" / "shard.mcap"
    dest.parent.mkdir()
    _partial(dest).write_bytes(PAYLOAD[:HALF])
    _fetch([source.as_uri()], dest)
    assert dest.read_bytes() == PAYLOAD


def test_missing_file_mirror_falls_back_to_http(
    serve: Callable[..., Mirror], tmp_path: Path
) -> None:
    ok = serve(good)
    missing = (tmp_path / "nowhere.mcap").as_uri()
    assert _fetch([missing, ok.url], tmp_path / "f").read_bytes() == PAYLOAD


# ---------------------------------------------------------------------------- arguments


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sha256": "abc"}, "sha256 must be 64 hex digits"),
        ({"sha256": "g" * 64}, "sha256 must be 64 hex digits"),
        ({"size": -1}, "size must be"),
        ({"timeout": 0}, "timeout must be positive"),
        ({"retries_per_mirror": -1}, "retries_per_mirror"),
    ],
)
def test_bad_arguments_name_the_file(tmp_path: Path, kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match) as info:
        _fetch(["http://127.0.0.1:9/x"], tmp_path / "shard.mcap", **kwargs)
    assert "shard.mcap" in str(info.value)


def test_urls_must_be_a_nonempty_sequence(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no mirror URLs"):
        _fetch([], tmp_path / "f")
    with pytest.raises(ValueError, match="not one string"):
        _fetch("http://127.0.0.1:9/x", tmp_path / "f")  # type: ignore[arg-type]


def test_sha256_file_matches_hashlib(tmp_path: Path) -> None:
    path = tmp_path / "f"
    path.write_bytes(PAYLOAD)
    assert sha256_file(path) == SHA
    (tmp_path / "empty").write_bytes(b"")
    assert sha256_file(tmp_path / "empty") == hashlib.sha256(b"").hexdigest()


# ---------------------------------------------------------------------------- mirror_urls


def test_mirror_urls_joins_bases() -> None:
    rel = "doordrawer/multitask-v1/shard 0.mcap"
    assert mirror_urls(
        ["https://host/prefix/", "http://host:8080/prefix", "file:///srv/data/", "/mnt/d"], rel
    ) == [
        "https://host/prefix/doordrawer/multitask-v1/shard%200.mcap",
        "http://host:8080/prefix/doordrawer/multitask-v1/shard%200.mcap",
        "file:///srv/data/doordrawer/multitask-v1/shard%200.mcap",
        "file:///mnt/d/doordrawer/multitask-v1/shard%200.mcap",
    ]


def test_mirror_urls_empty_relpath_gives_the_bases(monkeypatch: pytest.MonkeyPatch) -> None:
    assert mirror_urls([], "") == []
    monkeypatch.setenv(download.MIRRORS_ENV, "file:///srv/d")
    assert mirror_urls(["https://host/p"], "") == ["file:///srv/d/", "https://host/p/"]


def test_mirror_urls_env_mirrors_come_first(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(download.MIRRORS_ENV, " http://near/a/ , ,https://far/b/")
    assert mirror_urls(["https://far/b/", "https://origin/"], "x.mcap") == [
        "http://near/a/x.mcap",
        "https://far/b/x.mcap",  # listed twice, kept once at its first position
        "https://origin/x.mcap",
    ]


def test_mirror_urls_file_base_round_trips_through_fetch(tmp_path: Path) -> None:
    (tmp_path / "ns" / "name-v1").mkdir(parents=True)
    (tmp_path / "ns" / "name-v1" / "shard.mcap").write_bytes(PAYLOAD)
    urls = mirror_urls([tmp_path.as_uri() + "/"], "ns/name-v1/shard.mcap")
    assert _fetch(urls, tmp_path / "out").read_bytes() == PAYLOAD


@pytest.mark.parametrize(
    ("mirrors", "relpath", "match"),
    [
        (["ftp://host/"], "a.mcap", r"mirror 'ftp://host/' from the mirror list .*a\.mcap"),
        (["http:///nohost/"], "a.mcap", "has no host"),
        (["file://server/share/"], "a.mcap", "with a host"),
        (["https://host/?q=1"], "a.mcap", "query or fragment"),
        (["https://host/"], "/etc/passwd", "is absolute"),
        (["https://host/"], "a/../../b", r"'\.\.'"),
        (["https://host/"], "a//b", "empty"),
        (["https://host/"], "a\\b", "backslashes"),
    ],
)
def test_mirror_urls_rejects_bad_input(mirrors: list[str], relpath: str, match: str) -> None:
    with pytest.raises(DownloadError, match=match):
        mirror_urls(mirrors, relpath)


def test_mirror_urls_names_env_var_for_bad_env_mirror(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(download.MIRRORS_ENV, "s3://bucket/")
    with pytest.raises(DownloadError, match=r"\$REWARDLESS_MIRRORS"):
        mirror_urls(["https://host/"], "a.mcap")


# ---------------------------------------------------------------------------- slow and flooding


def trickles(handler: BaseHTTPRequestHandler, mirror: Mirror, n: int) -> None:
    """Sends the file 2 KiB at a time, 0.05 s apart (~40 KB/s), until released or done."""
    status, start = _body_range(handler, mirror.payload)
    body = mirror.payload[start or 0:]
    handler.send_response(206 if start else 200)
    if start:
        handler.send_header("Content-Range",
                            f"bytes {start}-{len(mirror.payload) - 1}/{len(mirror.payload)}")
    handler.send_header("Content-Length", str(len(body)))
    handler.end_headers()
    for i in range(0, len(body), 2048):
        if mirror.release.wait(0.05):
            return
        try:
            handler.wfile.write(body[i:i + 2048])
            handler.wfile.flush()
        except OSError:
            return


def floods(handler: BaseHTTPRequestHandler, mirror: Mirror, n: int) -> None:
    """The file, then garbage without end, with no Content-Length (close-delimited)."""
    handler.send_response(200)
    handler.end_headers()
    try:
        handler.wfile.write(mirror.payload)
        for _ in range(200):  # bounded: ~200 MiB at most
            if mirror.release.is_set():
                return
            handler.wfile.write(b"\0" * 2**20)
    except OSError:
        return


def test_a_mirror_slower_than_the_limit_is_given_up_for_the_next(serve, tmp_path, monkeypatch):
    monkeypatch.setattr(download, "LOW_SPEED_BYTES_PER_S", 200_000)
    monkeypatch.setattr(download, "LOW_SPEED_WINDOW_S", 0.5)
    slow, fast = serve(trickles), serve(good)
    dest = fetch_file([slow.url, fast.url], tmp_path / "f.bin", sha256=SHA, size=len(PAYLOAD))
    assert dest.read_bytes() == PAYLOAD
    assert len(slow.requests) == 1 and len(fast.requests) == 1  # not retried: given up
    assert fast.ranges[0] is not None  # the next mirror resumed what the slow one sent


def test_the_overall_deadline_gives_a_mirror_up(serve, tmp_path, monkeypatch):
    monkeypatch.setattr(download, "MIRROR_DEADLINE_S", 0.3)
    slow = serve(trickles)
    with pytest.raises(DownloadError, match="no whole file within 0.3 s"):
        fetch_file([slow.url], tmp_path / "f.bin", sha256=SHA, size=len(PAYLOAD))


def test_a_flooding_mirror_is_read_only_up_to_the_manifest_size(serve, tmp_path):
    flood = serve(floods)
    dest = fetch_file([flood.url], tmp_path / "f.bin", sha256=SHA, size=len(PAYLOAD))
    assert dest.stat().st_size == len(PAYLOAD) and dest.read_bytes() == PAYLOAD


PORTAL = b"<!doctype html><html><body>Please log in to the hotel Wi-Fi</body></html>\n"


def captive_portal(handler: BaseHTTPRequestHandler, mirror: Mirror, n: int) -> None:
    """200 OK with an HTML login page in place of the file, whatever was asked (a Wi-Fi portal)."""
    handler.send_response(200)
    handler.send_header("Content-Type", "text/html")
    handler.send_header("Content-Length", str(len(PORTAL)))
    handler.end_headers()
    handler.wfile.write(PORTAL)


def test_an_html_page_served_as_200_is_not_the_file_and_the_next_mirror_serves(serve, tmp_path):
    portal, ok = serve(captive_portal), serve(good)
    dest = fetch_file([portal.url, ok.url], tmp_path / "f.bin", sha256=SHA, size=len(PAYLOAD))
    assert dest.read_bytes() == PAYLOAD
    assert len(portal.requests) == 1  # not retried: a wrong size is not a transient fault
    assert ok.ranges == [None]  # the page's bytes were never resumed from


def test_an_html_page_alone_fails_naming_the_file_and_keeps_nothing(serve, tmp_path):
    portal = serve(captive_portal)
    with pytest.raises(DownloadError, match="f.bin") as err:
        fetch_file([portal.url], tmp_path / "f.bin", sha256=SHA, size=len(PAYLOAD))
    assert portal.url in str(err.value)
    assert not (tmp_path / "f.bin").exists()
    partial = tmp_path / "f.bin.partial"
    assert not partial.exists() or PORTAL not in partial.read_bytes()


def trickles_headers(handler: BaseHTTPRequestHandler, mirror: Mirror, n: int) -> None:
    """A status line, then one header byte every 0.1 s, each well within the socket timeout."""
    try:
        handler.wfile.write(b"HTTP/1.1 200 OK\r\n")
        for _ in range(300):  # bounded: 30 s at most, far past the deadline the test sets
            if mirror.release.is_set():
                return
            handler.wfile.write(b"X")
            handler.wfile.flush()
            time.sleep(0.1)
    except OSError:
        return


def test_a_mirror_trickling_its_headers_is_given_up_by_one_deadline(serve, tmp_path, monkeypatch):
    monkeypatch.setattr(download, "HEADERS_DEADLINE_S", 0.5)
    slow, fast = serve(trickles_headers), serve(good)
    t0 = time.monotonic()
    dest = fetch_file([slow.url, fast.url], tmp_path / "f.bin", sha256=SHA, size=len(PAYLOAD),
                      timeout=5.0)
    assert dest.read_bytes() == PAYLOAD
    assert time.monotonic() - t0 < 4.0  # not the 5 s socket timeout, nor the trickle's 30 s
    assert len(slow.requests) == 1  # a stall is not retried


def test_a_stalled_mirror_is_not_asked_again_for_the_same_datasets_files(
        serve, tmp_path, monkeypatch):
    monkeypatch.setattr(download, "HEADERS_DEADLINE_S", 0.5)
    slow, fast = serve(trickles_headers), serve(good)
    given_up: dict[str, str] = {}
    for name in ("a.bin", "b.bin", "c.bin"):
        fetch_file([slow.url, fast.url], tmp_path / name, sha256=SHA, size=len(PAYLOAD),
                   timeout=5.0, given_up=given_up)
    assert len(slow.requests) == 1 and len(fast.requests) == 3
    assert list(given_up) == [f"http://127.0.0.1:{slow.port}"]
    assert "no response headers within 0.5 s" in given_up[f"http://127.0.0.1:{slow.port}"]
    with pytest.raises(DownloadError, match="skipped: it stalled on an earlier file"):
        fetch_file([slow.url], tmp_path / "d.bin", sha256=SHA, size=len(PAYLOAD),
                   given_up=given_up)
