"""This CPU's cost of one scalar add, mul, div and sqrt (float32 and float64): latency and throughput.

Method (numba kernels compiled with fastmath off, so LLVM may neither reassociate nor contract into FMA nor
vectorise the recurrences):

* latency: one loop-carried dependency chain, `x = x OP c` for `n` iterations, so every operation waits
  for the previous one; ns per op = time / n. `c` is a runtime argument close to 1 (no folding, no
  overflow or denormals). sqrt is timed as `x = sqrt(x) + c` (which converges to a normal fixed point)
  and the add latency is subtracted.
* throughput: 8 independent chains interleaved in one loop; ns per op = time / (8 n). A reduction
  cannot be vectorised without reassociation, so they stay scalar; 8 chains cover the latency x
  ports of every operation here on current x86 cores.

Each kernel is timed best-of-`repeats` (after a warm-up call that compiles it); the result is in ns and in
cycles of the clock implied by taking add latency as `ADD_LATENCY_CYCLES` (3 on Zen 2 and most x86 cores).
"""
from __future__ import annotations

import time

import numba
import numpy as np

from ..spans.counts import ARITHMETIC

ADD_LATENCY_CYCLES = 3.0
# cache off: these kernels must be compiled with LLVM's SLP vectoriser off (opcost_kernel), and numba's cache key
# does not record that setting; they are tiny, compiling all 16 takes about a second
_opts = dict(fastmath=False, error_model="numpy", cache=False, nogil=True)


def _lat_kernel(op):
    if op == "add":
        def f(x, c, n):
            for _ in range(n):
                x = x + c
            return x
    elif op == "mul":
        def f(x, c, n):
            for _ in range(n):
                x = x * c
            return x
    elif op == "div":
        def f(x, c, n):
            for _ in range(n):
                x = x / c
            return x
    else:  # sqrt + add (the add's latency is subtracted by the caller)
        def f(x, c, n):
            for _ in range(n):
                x = np.sqrt(x) + c
            return x
    return f


def _tp_kernel(op):
    if op == "add":
        def f(x, c, n):
            a0 = x; a1 = x + c; a2 = x - c; a3 = x + c + c; a4 = x * c; a5 = x + x; a6 = c + c; a7 = x * x
            for _ in range(n):
                a0 = a0 + c; a1 = a1 + c; a2 = a2 + c; a3 = a3 + c
                a4 = a4 + c; a5 = a5 + c; a6 = a6 + c; a7 = a7 + c
            return a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7
    elif op == "mul":
        def f(x, c, n):
            a0 = x; a1 = x + c; a2 = x - c; a3 = x + c + c; a4 = x * c; a5 = x + x; a6 = c + c; a7 = x * x
            for _ in range(n):
                a0 = a0 * c; a1 = a1 * c; a2 = a2 * c; a3 = a3 * c
                a4 = a4 * c; a5 = a5 * c; a6 = a6 * c; a7 = a7 * c
            return a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7
    elif op == "div":
        def f(x, c, n):
            a0 = x; a1 = x + c; a2 = x - c; a3 = x + c + c; a4 = x * c; a5 = x + x; a6 = c + c; a7 = x * x
            for _ in range(n):
                a0 = a0 / c; a1 = a1 / c; a2 = a2 / c; a3 = a3 / c
                a4 = a4 / c; a5 = a5 / c; a6 = a6 / c; a7 = a7 / c
            return a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7
    else:  # independent sqrts: s_i = sqrt(b_i + s_i*0)... keep it simple: b_i = sqrt(b_i) + c
        def f(x, c, n):
            a0 = x; a1 = x + c; a2 = x - c; a3 = x + c + c; a4 = x * c; a5 = x + x; a6 = c + c; a7 = x * x
            for _ in range(n):
                a0 = np.sqrt(a0) + c; a1 = np.sqrt(a1) + c; a2 = np.sqrt(a2) + c; a3 = np.sqrt(a3) + c
                a4 = np.sqrt(a4) + c; a5 = np.sqrt(a5) + c; a6 = np.sqrt(a6) + c; a7 = np.sqrt(a7) + c
            return a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7
    return f


_KERNELS: dict = {}


def opcost_kernel(kind, op, dtype):
    """The compiled latency (`kind` "lat") or throughput ("tp") kernel of `op` in `dtype`, compiled once per
    process; public so the tests can read its assembly."""
    key = (kind, op, dtype)
    if key not in _KERNELS:
        py = (_lat_kernel if kind == "lat" else _tp_kernel)(op)
        nb = numba.float32 if dtype == "float32" else numba.float64
        # Scalar on purpose: the SLP vectoriser, which shadelab turns on for its own kernels (shadelab._jit),
        # packs the 8 independent chains of a throughput kernel into one vector instruction (it measured
        # div at 0.38 instead of 1.05 ns in a process that had imported the renderer).
        old = numba.config.SLP_VECTORIZE
        numba.config.SLP_VECTORIZE = 0
        try:
            _KERNELS[key] = numba.njit(nb(nb, nb, numba.int64), **_opts)(py)
        finally:
            numba.config.SLP_VECTORIZE = old
    return _KERNELS[key]


def _time(fn, x, c, n, repeats):
    fn(x, c, 1000)
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn(x, c, n)
        best = min(best, time.perf_counter() - t)
    return best


def measure_opcosts(n: int = 4_000_000, repeats: int = 5) -> dict:
    """{dtype: {"latency_ns": {op: ns}, "throughput_ns": {op: ns}, "latency_cycles": ..., "throughput_cycles":
    ..., "ghz_implied": f}} for dtype float32 and float64, where sqrt throughput also has the add's
    throughput subtracted."""
    res = {}
    for dtype in ("float32", "float64"):
        T = np.float32 if dtype == "float32" else np.float64
        x = T(1.5)
        consts = {"add": T(1e-7) if dtype == "float32" else T(1e-9), "mul": T(1.0000001), "div": T(1.0000001),
                  "sqrt": T(1.0)}
        if dtype == "float64":
            consts["mul"] = consts["div"] = T(1.000000001)
        lat, tp = {}, {}
        for op in ARITHMETIC:
            lat[op] = _time(opcost_kernel("lat", op, dtype), x, consts[op], n, repeats) / n * 1e9
            tp[op] = _time(opcost_kernel("tp", op, dtype), x, consts[op], n // 2, repeats) / (8 * (n // 2)) * 1e9
        lat["sqrt"] = max(lat["sqrt"] - lat["add"], 0.0)
        tp["sqrt"] = max(tp["sqrt"] - tp["add"], 0.0)
        ghz = ADD_LATENCY_CYCLES / lat["add"]
        res[dtype] = {"latency_ns": lat, "throughput_ns": tp,
                      "latency_cycles": {k: v * ghz for k, v in lat.items()},
                      "throughput_cycles": {k: v * ghz for k, v in tp.items()},
                      "ghz_implied": ghz}
    return res
