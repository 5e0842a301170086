"""The band loop on several threads: a small pool of Python threads, each calling the compiled, nogil band
loop (`band.run_bands`), which takes bands from one shared atomic counter.

Why not numba's `prange`: a parallel loop's body is linked into the parfor's gufunc and its wrappers and
optimised there again (five copies of the band kernel's code, ~10 s of LLVM per compile, every method), and
a static split of the bands waits for its slowest thread when another process holds a core. Here the band
loop is one compiled function, compiled once, and a thread that is slowed simply takes fewer bands.
"""
from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

from ..._jit import COUNTING

_PYTHON = COUNTING or bool(numba.config.DISABLE_JIT)
_LOCK = threading.Lock()
_POOL: list = []  # [ThreadPoolExecutor] once made: the worker threads, kept for the process


def _pool(workers: int) -> ThreadPoolExecutor:
    with _LOCK:
        if not _POOL or _POOL[0]._max_workers < workers:
            if _POOL:
                _POOL.pop().shutdown(wait=False)
            _POOL.append(ThreadPoolExecutor(workers, thread_name_prefix="shadelab-bands"))
        return _POOL[0]


def run_on_threads(fn, nthreads: int, *args) -> None:
    """fn(counter, *args) on `nthreads` threads at once, this one among them, all sharing `counter` (an
    int64 array of one element, from 0), through which `fn` hands out its work. As Python (the kernels
    uncompiled) on this thread alone: the counter is then a plain variable."""
    counter = np.zeros(1, np.int64)
    if nthreads <= 1 or _PYTHON:
        fn(counter, *args)
        return
    futures = [_pool(nthreads - 1).submit(fn, counter, *args) for _ in range(nthreads - 1)]
    try:
        fn(counter, *args)
    finally:
        for f in futures:
            f.result()
