"""Measured time of the span methods on a seeded workload, with `bench.spanbatch` (the renderer's own
fill_span + normalize_range, compiled), and the op-cost prediction beside it.

Timing: the batch (≈ 32K pixels, so the buffers stay in L2) is run `inner` times per sample; the methods are
timed in `rounds` interleaved, shuffled rounds, and each method's time is its median over the rounds, in ns
per pixel. `ratio` of two methods is the median of their per-round ratios (VM drift cancels out).
"""
from __future__ import annotations

import random
import statistics
import time

import numpy as np


def time_methods(specs, lengths, nvec: int = 1, shade: bool = False, rounds: int = 7, min_s: float = 0.01,
                 seed: int = 0) -> dict:
    """{spec: {"ns_per_px": median, "rounds": [...]}} for each spec, plus "pixels" and "spans"."""
    from ..bench.spanbatch import SeededSpans
    from ..spans.registry import parse_method

    batch = SeededSpans("ops", np.asarray(lengths, np.int64), nvec, seed=seed)
    parsed = {s: parse_method(s) for s in specs}
    inner = {}
    for s, ms in parsed.items():  # compile + calibrate
        batch.run(ms, shade)
        t = time.perf_counter()
        batch.run(ms, shade)
        dt = max(time.perf_counter() - t, 1e-6)
        inner[s] = max(1, int(min_s / dt))
    per = {s: [] for s in specs}
    rng = random.Random(seed)
    order = list(specs)
    for _ in range(rounds):
        rng.shuffle(order)
        for s in order:
            ms = parsed[s]
            t = time.perf_counter()
            for _ in range(inner[s]):
                batch.run(ms, shade)
            per[s].append((time.perf_counter() - t) / inner[s] / batch.pixels * 1e9)
    out = {s: {"ns_per_px": statistics.median(v), "rounds": v} for s, v in per.items()}
    out["pixels"] = batch.pixels
    out["spans"] = batch.spans
    return out


def paired_ratio(res: dict, a: str, b: str) -> float:
    """Median over rounds of t(b)/t(a): > 1 means b is slower than a."""
    return statistics.median(y / x for x, y in zip(res[a]["rounds"], res[b]["rounds"]))
