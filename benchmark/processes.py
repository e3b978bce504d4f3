"""Worker process pools that stop with their parent: Ctrl-C, SIGTERM or an error.

`concurrent.futures.ProcessPoolExecutor` waits for running tasks when its ``with`` block is left
by an exception, and a parent killed by SIGTERM leaves its workers running on. `worker_pool`
turns SIGTERM into `KeyboardInterrupt` while the pool is open and, when the block is left by any
exception, cancels what has not started and terminates the workers, so cancelling a generation
or a sweep really stops it (its finished shards / checkpoints are kept: both resume).
"""

from __future__ import annotations

import ctypes
import functools
import signal
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from multiprocessing import get_context
from typing import Any


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signal.Signals(signum).name}")


@contextmanager
def worker_pool(workers: int, initializer: Callable[..., None] | None = None,
                initargs: tuple = ()) -> Iterator[ProcessPoolExecutor]:
    """A ``spawn`` process pool (no MuJoCo/EGL or torch state inherited through fork)."""
    pool = ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=initializer,
                               initargs=initargs)
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _interrupt) if main else None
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
    finally:
        if main:
            signal.signal(signal.SIGTERM, previous)


#: glibc ``mallopt`` parameters (malloc.h).
_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_MAX = -1, -2, -4


@functools.cache
def keep_freed_memory() -> bool:
    """Tell glibc's malloc to keep freed memory for reuse instead of returning it to the OS.

    A training update allocates and frees the same few large activation buffers (6.8 MB for the
    cpu CQL critic's (2, 3328, 256) float32 activations) every step. By default glibc serves
    blocks that large with ``mmap`` and unmaps them on free, so every step faults each page in
    again: measured on the 2-core Skylake-SP machine (1 thread, cpu CQL shape,
    bench/profile_cql.py), ReLU's backward took 15-37 ms per update, 2-3x more page faults than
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
