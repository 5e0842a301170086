"""The parent side of operation counting: jobs sent to counting subprocesses, results cached per process.

Counting runs `shadelab.ops.counting` in a subprocess with NUMBA_DISABLE_JIT=1 and SHADELAB_COUNTING=1, so
the counted code is the code the renderer compiles, run uncompiled on a counting number type.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

from ..errors import MethodSpecError
from ..spans.counts import OPS
from ..spans.registry import parse_method

STAGES = ("interpolate", "normalize", "shade")
MAX_SPAN = 1_000_000
VECTORS = ("N", "NLV")

_CACHE: dict = {}


def _key(spec, X, vectors, stages):
    return (str(parse_method(spec)), int(X), vectors, tuple(stages))


def _check(spec, X, vectors):
    parse_method(spec)  # raises MethodSpecError
    if vectors not in VECTORS:
        raise MethodSpecError(f"vectors must be N or NLV, got {vectors!r}")
    if not isinstance(X, (int,)) or isinstance(X, bool):
        try:
            X = int(X)
        except (TypeError, ValueError):
            raise MethodSpecError(f"span must be an integer, got {X!r}") from None
    if X < 1 or X > MAX_SPAN:
        raise MethodSpecError(f"span must be in 1..{MAX_SPAN} pixels, got {X}")
    return X


def _start(request):
    """Start a counting child and hand it the whole request (it reads all of stdin before working)."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", SHADELAB_COUNTING="1")
    p = subprocess.Popen([sys.executable, "-m", "shadelab.ops.counting"], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    p.stdin.write(json.dumps(request))
    p.stdin.close()
    return p, None


def _finish(p, data, timeout):
    p.stdin = None  # already written and closed
    out, err = p.communicate(timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(f"counting subprocess failed ({p.returncode}): {err.strip()[-2000:]}")
    return json.loads(out)


def run_child(request: dict, timeout: float = 600.0) -> dict:
    """Run the counting child on `request` ({"jobs": [...], "compare": [...]}) and return its JSON."""
    return _finish(*_start(request), timeout)


def _run_jobs(jobs: list, timeout: float = 600.0) -> list:
    """Jobs split over up to `os.cpu_count()` counting children (≥ 200 jobs each), results in order."""
    nproc = max(1, min(os.cpu_count() or 1, len(jobs) // 200))
    if nproc == 1:
        return run_child({"jobs": jobs}, timeout)["jobs"]
    # interleave so that long and short spans spread evenly
    parts = [jobs[i::nproc] for i in range(nproc)]
    procs = [_start({"jobs": part}) for part in parts]
    # communicate() one by one is fine: the children only write at the end, after reading all input
    results = [_finish(p, d, timeout)["jobs"] for p, d in procs]
    out = [None] * len(jobs)
    for i, res in enumerate(results):
        out[i::nproc] = res
    return out


def _with_total(counts: dict) -> dict:
    out = {s: {op: int(counts.get(s, {}).get(op, 0)) for op in OPS} for s in STAGES}
    for s in STAGES:  # extra ops (abs, escape, ...) kept where they occur
        for op, v in counts.get(s, {}).items():
            if op not in OPS:
                out[s][op] = int(v)
    for s, ops in counts.items():
        if s not in STAGES:
            out[s] = dict(ops)
    tot: dict = {}
    for s in STAGES:
        for op, v in out[s].items():
            tot[op] = tot.get(op, 0) + v
    out["total"] = tot
    return out


def count_many(jobs, stages=STAGES) -> list[dict]:
    """Counts for many (spec, X, vectors) jobs, one subprocess for all uncached ones."""
    stages = tuple(stages)
    keys = []
    todo = []
    for spec, X, vectors in jobs:
        X = _check(spec, X, vectors)
        k = _key(spec, X, vectors, stages)
        keys.append(k)
        if k not in _CACHE and k not in {t[0] for t in todo}:
            todo.append((k, {"spec": k[0], "span": X, "vectors": vectors, "stages": list(stages)}))
    if todo:
        res = _run_jobs([j for _, j in todo])
        for (k, _), r in zip(todo, res):
            if not r["ok"]:
                raise RuntimeError(f"counting {k[0]} at X={k[1]}: {r['error']}")
            _CACHE[k] = _with_total(r["counts"])
    return [_CACHE[k] for k in keys]


def count_ops(method_spec, span_pixels: int, vectors: str = "N") -> dict:
    """{stage: {op: count}} (stages interpolate, normalize, shade, total) for one span of `span_pixels`."""
    return count_many([(method_spec, span_pixels, vectors)])[0]
