"""Worker process pools that stop with their parent: Ctrl-C, SIGTERM or an error.

`concurrent.futures.ProcessPoolExecutor` waits for running tasks when its ``with`` block is left
by an exception, and a parent killed by SIGTERM leaves its workers running on. `worker_pool`
turns SIGTERM into `KeyboardInterrupt` while the pool is open and, when the block is left by any
exception, cancels what has not started and terminates the workers, so cancelling a generation
or a sweep really stops it (its finished shards / checkpoints are kept: both resume).
"""

from __future__ import annotations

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
