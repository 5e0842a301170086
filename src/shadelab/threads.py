"""How many threads numba's parallel kernels use: one setting, shared by every layer that runs frames (the
backends, the viewer, the benchmarks), so none reaches into another for it."""
from __future__ import annotations

from contextlib import contextmanager

import numba
import numpy as np

from .errors import ShadelabError


@contextmanager
def thread_count(n: int | None):
    """numba's thread count set to `n` (None: all cores) for the duration; ShadelabError when out of range."""
    old = numba.get_num_threads()
    top = numba.config.NUMBA_NUM_THREADS
    if n is not None and (isinstance(n, bool) or not isinstance(n, (int, np.integer))):
        raise ShadelabError(f"threads: must be an integer in 1..{top}, got {n!r}")
    want = top if n is None else int(n)
    if want < 1 or want > top:
        raise ShadelabError(f"threads: must be in 1..{top}, got {n}")
    numba.set_num_threads(want)
    try:
        yield want
    finally:
        numba.set_num_threads(old)
