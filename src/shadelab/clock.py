"""Thread time inside the kernels: the CPU's time-stamp counter, read from numba code, calibrated once.

Why: a frame's wall time mostly measures the rasterizer, not the span method. The band kernel reads this
counter at its stage boundaries (a few reads per row), so every frame says how much thread time each stage
took — the method's own fill, normalisation and lighting apart from visibility and the writes.

`ticks()` is `llvm.readcyclecounter` (RDTSC on x86-64: a constant-rate counter on every CPU of the last
decade, `constant_tsc` in /proc/cpuinfo) inside compiled code, and `time.perf_counter_ns` when the kernels
run as Python (the operation counter, `NUMBA_DISABLE_JIT`). `seconds_per_tick()` calibrates the counter
against `time.perf_counter` once per process (a 5 ms spin) and refines the rate on later calls. On other
processors the counter is not read (`AVAILABLE` is False) and the stage times are reported as missing.

The band kernel sums each stage's ticks in local variables and adds them once, at the band's end, to its
own row of an (bands, STAGES) int64 array, so parallel bands never share a slot.
"""
from __future__ import annotations

import os
import platform
import time
import numba
import numpy as np

from ._jit import COUNTING, kernel

#: the stages a frame's band kernel times, in the order of its (bands, STAGES) array's columns
STAGES = ("visibility", "span_setup", "fill", "normalize", "light", "write")

AVAILABLE = platform.machine().lower() in ("x86_64", "amd64") and os.environ.get("SHADELAB_TIMERS", "1") != "0"
_PYTHON = COUNTING or bool(numba.config.DISABLE_JIT)


if _PYTHON:
    def ticks():
        return time.perf_counter_ns()
else:
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def _readcyclecounter(typingctx):
        def codegen(context, builder, signature, args):
            fn = builder.module.declare_intrinsic("llvm.readcyclecounter", fnty=ir.FunctionType(ir.IntType(64), []))
            return builder.call(fn, [])

        return types.int64(), codegen

    @kernel(inline="always")
    def ticks():
        return _readcyclecounter()


_CAL: dict = {}


@kernel
def _now():
    return ticks()


def seconds_per_tick() -> float:
    """The counter's period in seconds, calibrated against time.perf_counter (5 ms the first time, and
    re-estimated over the whole time since then on every later call, so it only gets more exact)."""
    if _PYTHON:
        return 1e-9
    if not _CAL:
        _now()  # compiled (or loaded from the cache) before the interval starts
        t0, c0 = time.perf_counter(), _now()
        while time.perf_counter() - t0 < 0.005:
            pass
        _CAL.update(t0=t0, c0=c0)
    t, c = time.perf_counter(), _now()
    if c <= _CAL["c0"]:
        return _CAL.get("rate", 0.0)
    if t - _CAL["t0"] > 0.004:
        _CAL["rate"] = (t - _CAL["t0"]) / (c - _CAL["c0"])
    return _CAL["rate"]


def stage_seconds(acc: np.ndarray) -> dict[str, float]:
    """{stage: thread seconds} from accumulated ticks (rows: bands, columns: STAGES)."""
    per = np.asarray(acc, np.int64).reshape(-1, len(STAGES)).sum(axis=0)
    s = seconds_per_tick()
    return {name: float(per[i]) * s for i, name in enumerate(STAGES)}
