"""Worker processes that stop with their parent: Ctrl-C, SIGTERM or an error.

`concurrent.futures.ProcessPoolExecutor` waits for running tasks when its ``with`` block is left
by an exception, and a parent killed by SIGTERM leaves its workers running on. `worker_pool`
turns SIGTERM into `KeyboardInterrupt` while the pool is open and, when the block is left by any
exception, cancels what has not started and terminates the workers, so cancelling a generation
or a sweep really stops it (its finished shards / checkpoints are kept: both resume).

`FreshProcesses` runs each task in a process of its own, started for it and ended with it (the
runner's runs, issue 47): nothing one task does to its process (a patched library, a changed
global default, leaked threads) reaches another, and a task whose process dies (``os._exit``, a
segfault, the OOM killer) is reported as that task's failure, with its exit code or signal,
while the others go on. A pool's worker that dies breaks the whole pool instead
(`BrokenProcessPool` for every queued task), which is why runs do not use one.
"""

from __future__ import annotations

import ctypes
import functools
import signal
import threading
import traceback
from collections.abc import Callable, Hashable, Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing import get_context
from multiprocessing.connection import Connection
from multiprocessing.connection import wait as wait_for
from typing import Any


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signal.Signals(signum).name}")


@contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """SIGTERM raises `KeyboardInterrupt` inside the block (main thread only)."""
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _interrupt) if main else None
    try:
        yield
    finally:
        if main:
            signal.signal(signal.SIGTERM, previous)


@contextmanager
def worker_pool(workers: int, initializer: Callable[..., None] | None = None,
                initargs: tuple = ()) -> Iterator[ProcessPoolExecutor]:
    """A ``spawn`` process pool (no MuJoCo/EGL or torch state inherited through fork)."""
    pool = ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=initializer,
                               initargs=initargs)
    with _sigterm_interrupts():
        try:
            yield pool
        except BaseException:
            procs = list(getattr(pool, "_processes", {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:
                p.terminate()
            for p in procs:
                p.join(timeout=10)
            raise
        else:
            pool.shutdown(wait=True)


@dataclass(frozen=True)
class Outcome:
    """How one task of `FreshProcesses` ended: its return value, or why it failed."""

    key: Hashable
    value: Any = None
    error: str | None = None
    """``"TypeName: message"`` of what the task raised, or how its process died."""
    detail: str = ""
    """The task's traceback (empty when the process died without one)."""

    @property
    def ok(self) -> bool:
        """The task returned."""
        return self.error is None


def _task_main(conn: Connection, initializer: Callable[..., None] | None, initargs: tuple,
               fn: Callable[..., Any], args: tuple) -> None:
    """A fresh process's body: run `fn(*args)`, send ("ok", value) or ("error", text, tb)."""
    try:
        if initializer is not None:
            initializer(*initargs)
        message: tuple = ("ok", fn(*args))
    except BaseException as err:  # noqa: BLE001 - everything is the task's failure, reported
        message = ("error", f"{type(err).__name__}: {err}", traceback.format_exc())
    try:
        conn.send(message)
    except Exception as err:  # an unpicklable value: say so rather than die silently
        conn.send(("error", f"the task's return value could not be sent back: {err}", ""))
    conn.close()


def _death(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"its process was killed by {name}"
    return f"its process exited with code {exitcode} without a result"


class FreshProcesses:
    """Up to `slots` tasks at once, each in a new ``spawn`` process that ends with it.

    ``start(key, fn, *args)`` starts a task (there must be a free slot); ``wait(timeout)``
    returns the `Outcome` of every task that ended meanwhile. Use it as a context manager: a
    block left by any exception (Ctrl-C, SIGTERM, an error) terminates the running processes,
    as `worker_pool` does. ``initializer(*initargs)`` runs in each process before its task.
    """

    def __init__(self, slots: int, initializer: Callable[..., None] | None = None,
                 initargs: tuple = ()) -> None:
        self.slots, self.initializer, self.initargs = max(1, slots), initializer, initargs
        self._ctx = get_context("spawn")
        self._running: dict[Hashable, tuple[Any, Connection]] = {}
        self._stack: Any = None

    @property
    def running(self) -> int:
        """Tasks whose processes run now."""
        return len(self._running)

    @property
    def free(self) -> int:
        """Tasks that could start now."""
        return self.slots - len(self._running)

    def start(self, key: Hashable, fn: Callable[..., Any], *args: Any) -> None:
        """Run ``fn(*args)`` in a new process; `key` names it in its `Outcome`."""
        if not self.free:
            raise RuntimeError(f"no free slot for {key!r}: {self.slots} task(s) running")
        if key in self._running:
            raise ValueError(f"task {key!r} is already running")
        receive, send = self._ctx.Pipe(duplex=False)
        # Not a daemon: a task may start processes of its own (a dataset's generation pool).
        proc = self._ctx.Process(target=_task_main,
                                 args=(send, self.initializer, self.initargs, fn, args))
        proc.start()
        send.close()  # the child holds its end; EOF here once it exits
        self._running[key] = (proc, receive)

    def wait(self, timeout: float | None = None) -> list[Outcome]:
        """Outcomes of the tasks that ended within `timeout` seconds (maybe none)."""
        if not self._running:
            return []
        by_conn = {conn: key for key, (_, conn) in self._running.items()}
        ready = wait_for(list(by_conn), timeout)
        done = []
        for conn in ready:
            key = by_conn[conn]
            proc, _ = self._running.pop(key)
            try:
                message = conn.recv()
            except (EOFError, OSError):  # the process died before it could answer
                message = None
            conn.close()
            proc.join(timeout=30)
            if proc.is_alive():  # answered but hangs on exit (a leaked non-daemon thread)
                proc.kill()
                proc.join(timeout=10)
            if message is None:
                done.append(Outcome(key, error=_death(proc.exitcode)))
            elif message[0] == "ok":
                done.append(Outcome(key, value=message[1]))
            else:
                done.append(Outcome(key, error=message[1], detail=message[2]))
        return done

    def terminate(self) -> None:
        """Stop every running task's process now (their checkpoints stay and resume)."""
        procs = [proc for proc, _ in self._running.values()]
        for proc in procs:
            proc.terminate()
        for proc in procs:
            proc.join(timeout=10)
            if proc.is_alive():
                proc.kill()
                proc.join(timeout=5)
        for _, conn in self._running.values():
            conn.close()
        self._running.clear()

    def __enter__(self) -> FreshProcesses:
        self._stack = _sigterm_interrupts()
        self._stack.__enter__()
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        try:
            self.terminate()
        finally:
            self._stack.__exit__(exc_type, exc, tb)


#: glibc ``mallopt`` parameters (malloc.h).
_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_MAX = -1, -2, -4


@functools.cache
def keep_freed_memory() -> bool:
    """Tell glibc's malloc to keep freed memory for reuse instead of returning it to the OS.

    A training update allocates and frees the same few large activation buffers (6.8 MB for the
    cpu CQL critic's (2, 3328, 256) float32 activations) every step. By default glibc serves
    blocks that large with ``mmap`` and unmaps them on free, so every step faults each page in
    again: measured on the 2-core Skylake-SP machine (1 thread, cpu CQL shape,
    perf/profile_cql.py), ReLU's backward took 15-37 ms per update, 2-3x more page faults than
    with this setting, which made the update 8-20% faster there (tcmalloc via ``LD_PRELOAD`` did
    the same). Disabling ``mmap`` for large blocks and never trimming the heap keeps the pages.
    Process-wide, idempotent; a no-op (False) where the C library is not glibc.
    """
    try:
        libc = ctypes.CDLL("libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    return bool(mallopt(_M_MMAP_MAX, 0) and mallopt(_M_TRIM_THRESHOLD, 2**30)
                and mallopt(_M_TOP_PAD, 64 << 20))
