"""Worker processes for trials and gaits (search chains, gait sweeps, the benchmark).

``process_pool(n)`` is a ``ProcessPoolExecutor`` of ``n`` processes started by a fork server (no
thread or lock of the parent is inherited). A chain can be killed at any moment (``kill -9``
included) and resumed; so that it leaves nothing behind, each worker watches the process that
made the pool and, when that one is gone, ends the fork server that started it and then itself
(the fork server does not notice by itself: it outlives a killed parent).
"""
from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor

__all__ = ["process_pool"]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _watch(owner: int, period: float) -> None:
    while True:
        time.sleep(period)
        if not _alive(owner):
            server = os.getppid()
            if server not in (owner, 1):
                try:
                    os.kill(server, signal.SIGTERM)
                except OSError:
                    pass
            os._exit(1)


def _init_worker(owner: int, period: float) -> None:
    # Ctrl-C reaches the whole process group: the owner stops the pool and says so in one line;
    # a worker says nothing (it ends with the pool, or by the watch below).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch, args=(owner, period), daemon=True, name="owner-watch").start()


def process_pool(workers: int, period: float = 1.0) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes that end within ``period`` s of their owner's death."""
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("forkserver"),
                               initializer=_init_worker, initargs=(os.getpid(), period))
