"""How every benchmark case is measured: warm-up, interleaved shuffled rounds, medians and paired ratios.

A *group* is a set of cases that are compared with each other (for example every method on one span
batch). For each group:

1. warm-up: each case runs once; that first call's time is kept as `first_call_s` (numba compile or cache
   load, first touch of buffers) and excluded from the samples. A case with `min_sample_s` then gets a
   repeat count so one sample lasts at least that long (short kernels are run `reps` times per sample);
2. `rounds` rounds; in each round every case of the group runs once, in an order shuffled by a seeded
   RNG (A C B, B A C, ...), so slow drift of the machine hits every case alike;
3. per case: median, min and max over the rounds;
4. ratios: for a baseline case B and a case C, ratio_r = value_B[r] / value_C[r] in each round r
   (> 1: C is faster), and the reported ratio is the median of those paired per-round ratios.
   The per-round samples are kept in the results, so every ratio can be recomputed from them.
"""
from __future__ import annotations

import math
import random
import statistics
import time
from dataclasses import dataclass, field
from typing import Callable


@dataclass
class Case:
    """One thing to time. `fn(reps)` does the work `reps` times and returns its seconds, or
    (seconds, extras) where extras is a dict of numbers recorded per round (e.g. stage times).
    The reported value per round is seconds / reps * scale (for example ns per pixel)."""

    key: str
    label: str
    fn: Callable[[int], "float | tuple[float, dict]"]
    unit: str
    scale: float = 1.0
    min_sample_s: float = 0.0
    meta: dict = field(default_factory=dict)


@dataclass
class Group:
    suite: str
    name: str
    cases: list[Case]
    baselines: tuple[str, ...] = ()  # labels of the cases the others are compared with
    meta: dict = field(default_factory=dict)


def _call(case: Case, reps: int) -> tuple[float, dict]:
    r = case.fn(reps)
    if isinstance(r, tuple):
        return float(r[0]), dict(r[1])
    return float(r), {}


def summary(values: list[float]) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def paired_ratios(base: list[float], other: list[float]) -> list[float]:
    """Per-round ratio base[r] / other[r] (> 1: `other` takes less time)."""
    return [b / o if o > 0 else math.inf for b, o in zip(base, other)]


def measure_group(group: Group, rounds: int, rng: random.Random, tick: Callable[[str], None] | None = None
                  ) -> list[dict]:
    """Measure one group; returns one result dict per case (see module doc)."""
    tick = tick or (lambda _desc: None)
    reps: dict[str, int] = {}
    first: dict[str, float] = {}
    for case in group.cases:
        tick(f"{group.name}: warm-up {case.label}")
        t, _ = _call(case, 1)
        first[case.key] = t
        n = 1
        if case.min_sample_s > 0:
            t2, _ = _call(case, 1)  # the warm time of one run
            n = max(1, math.ceil(case.min_sample_s / max(t2, 1e-9)))
        reps[case.key] = n
    samples: dict[str, list[float]] = {c.key: [] for c in group.cases}
    extras: dict[str, list[dict]] = {c.key: [] for c in group.cases}
    order = list(group.cases)
    for r in range(rounds):
        rng.shuffle(order)
        for case in order:
            tick(f"{group.name}: round {r + 1}/{rounds} {case.label}")
            t, ex = _call(case, reps[case.key])
            samples[case.key].append(t / reps[case.key] * case.scale)
            extras[case.key].append(ex)
    by_label = {c.label: c.key for c in group.cases}
    results = []
    for case in group.cases:
        vals = samples[case.key]
        res = {"suite": group.suite, "group": group.name, "key": case.key, "label": case.label,
               "unit": case.unit, **summary(vals), "samples": vals, "reps": reps[case.key],
               "first_call_s": first[case.key], **case.meta, "ratios": {}}
        for b in group.baselines:
            if b in by_label:
                pr = paired_ratios(samples[by_label[b]], vals)
                res["ratios"][b] = {**summary(pr), "samples": pr}
        primary = next((b for b in group.baselines if b in res["ratios"]), None)
        res["ratio_to"] = primary
        res["ratio"] = res["ratios"][primary]["median"] if primary else None
        keys = sorted({k for ex in extras[case.key] for k in ex})
        if keys:
            res["extras"] = {k: summary([ex[k] for ex in extras[case.key] if k in ex]) for k in keys}
            res["extras_samples"] = {k: [ex.get(k) for ex in extras[case.key]] for k in keys}
        results.append(res)
    return results


def timed(fn: Callable[[], object]) -> Callable[[int], float]:
    """A Case.fn from a no-argument callable: runs it reps times under perf_counter."""

    def run(reps: int) -> float:
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        return time.perf_counter() - t0

    return run
