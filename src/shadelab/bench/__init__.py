"""`shadelab bench`: how fast each shading method is, measured the same way every time.

    from shadelab.bench import run_benchmarks
    report = run_benchmarks(["normalization", "frame"], quick=True)   # a JSON-able dict

Modules: `runner` (warm-up, interleaved shuffled rounds, medians, paired ratios), `spanbatch` (the span
batch kernel of the normalization suite), `suites` (the cases of each suite, scenes, memory probe),
`machine` (CPU and versions), `report` (rich tables), `plot` (matplotlib figure).
"""
from __future__ import annotations

import random
from pathlib import Path
from typing import Callable

from .machine import machine_info, peak_rss_bytes, threading_layer
from .runner import Case, Group, measure_group, paired_ratios
from .suites import SUITES

SCHEMA = "shadelab-bench/1"

__all__ = ["SCHEMA", "SUITES", "Case", "Group", "run_benchmarks", "machine_info", "measure_group",
           "paired_ratios"]


def run_benchmarks(suites=("normalization",), quick: bool = False, rounds: int | None = None,
                   methods: list[str] | None = None, meshes: Path | None = None, seed: int = 0,
                   progress: "Callable[[int, str], None] | None" = None,
                   set_total: "Callable[[int], None] | None" = None, memory: bool | None = None) -> dict:
    """Run the named suites; returns the report dict that `--json` writes (schema `SCHEMA`).

    `methods`: spec strings for the normalization, frame and threads suites (default: each suite's own
    list). `progress(n, description)` is called per measured call; `set_total(n)` when the count is known.
    `memory`: run the armadillo memory probe (default: in full runs with the frame suite)."""
    import numba

    from . import suites as S

    suites = list(dict.fromkeys("normalization frame threads peer".split() if "all" in suites else suites))
    for s in suites:
        if s not in SUITES:
            raise ValueError(f"suite: unknown {s!r}; known: {', '.join(SUITES)}, all")
    rounds = rounds if rounds is not None else (3 if quick else 9)
    if rounds < 1:
        raise ValueError("rounds: must be >= 1")
    rng = random.Random(seed)
    tick_fn = (lambda d: progress(1, d)) if progress else None
    report: dict = {"schema": SCHEMA, "machine": machine_info(), "config": {
        "suites": suites, "quick": quick, "rounds": rounds, "seed": seed,
        "methods": methods, "meshes": str(meshes) if meshes else None}, "suites": {}}

    norm_methods = frame_methods = None
    if "normalization" in suites:
        norm_methods = S.parse_methods(methods, S.default_normalization_methods(quick), need_vectors=True)
        for b in S.BASELINES:
            if b not in norm_methods:
                norm_methods.insert(0, b) if b == "phong-scalar" else norm_methods.insert(1, b)
    if {"frame", "threads"} & set(suites):
        from ..spans.registry import DEFAULT_METHODS

        # and the paper's method vectorised across segments, beside its scalar form
        default = ["phong", "phong-scalar", "binary:k=2"] if quick else [*DEFAULT_METHODS, "binary:k=2,layout=soa"]
        frame_methods = S.parse_methods(methods, default)
    scenes, skipped = [], []
    if {"frame", "threads", "peer"} & set(suites):
        scenes, skipped = S.load_scenes(quick, meshes)
    nthreads = numba.config.NUMBA_NUM_THREADS
    counts = S.thread_counts()

    gl_ok, gl_why = (False, "not run")
    if "peer" in suites:
        gl_ok, gl_why = S.gl_status(nthreads)

    # total progress ticks
    total = 0
    if norm_methods:
        total += len(S.batch_specs(quick)) * 4 * len(norm_methods) * (rounds + 1)
    if "frame" in suites:
        total += len(scenes) * (len(frame_methods) + len(S.STAGE_METHODS)) * (rounds + 1)
    if "threads" in suites:
        total += len(scenes) * len(frame_methods) * len(counts) * (rounds + 1)
    if "peer" in suites and gl_ok:
        total += len(scenes) * (len(S.PEER_CONFIGS) + 2) * (rounds + 1)
    if set_total:
        set_total(total)

    if "normalization" in suites:
        res, groups = [], []
        for g in S.normalization_groups(norm_methods, quick, seed):
            res += measure_group(g, rounds, rng, tick_fn)
            groups.append({"name": g.name, **g.meta})
        report["suites"]["normalization"] = {
            "unit": "ns/px", "methods": norm_methods, "groups": groups, "cases": res,
            "note": "single thread; one span batch per group, run through shading.stage.shade_row (the "
                    "method's fill, normalize_range for Kind.RAW methods and, with shade, shade_range), in "
                    "blocks of ~2048 px"}
    if "frame" in suites:
        res = []
        for g in S.frame_groups(scenes, frame_methods, None):
            res += measure_group(g, rounds, rng, tick_fn)
        stages = []
        for g in S.stage_groups(scenes, None):
            stages += measure_group(g, rounds, rng, tick_fn)
        S.finish_frame_results(stages)
        S.finish_frame_results(res)
        entry = {"unit": "ms/frame", "methods": frame_methods, "threads": nthreads, "stages": stages,
                 "scenes": [{"name": b.name, "size": b.size, "triangles": b.mesh.faces.shape[0],
                             "mesh_array_bytes": S.mesh_bytes(b.mesh)} for b in scenes],
                 "skipped": skipped, "cases": res, "peak_rss_bytes": peak_rss_bytes()}
        if memory is None:
            memory = not quick
        if memory:
            arm = [s for s in scenes if s.name == "armadillo"]
            if arm:
                sc = arm[0].scene
                entry["memory_armadillo"] = S.memory_probe(sc.mesh.path, sc.image.width, sc.image.height,
                                                           "phong", None)
            else:
                entry["memory_armadillo"] = {"error": "armadillo mesh not found"}
        report["suites"]["frame"] = entry
    if "threads" in suites:
        res = []
        for g in S.threads_groups(scenes, frame_methods, counts):
            res += measure_group(g, rounds, rng, tick_fn)
        S.finish_frame_results(res)
        report["suites"]["threads"] = {"unit": "ms/frame", "counts": counts, "methods": frame_methods,
                                       "cases": res, "skipped": skipped,
                                       "note": "ratio = speed-up against 1 thread (paired per round)"}
    if "peer" in suites:
        if not gl_ok:
            report["suites"]["peer"] = {"skipped": gl_why, "cases": []}
        else:
            res, agree = [], []
            for g in S.peer_groups(scenes, nthreads, agree):
                try:
                    res += measure_group(g, rounds, rng, tick_fn)
                finally:
                    g.meta["release"]()
            S.finish_frame_results(res)
            report["suites"]["peer"] = {"unit": "ms/frame", "gl_renderer": gl_why, "threads": nthreads,
                                        "agreement": agree, "cases": res, "skipped": skipped,
                                        "note": "ratio = OpenGL frame time / shadelab frame time, paired per "
                                                "round (> 1: shadelab is faster)"}
    report["machine"]["threading_layer"] = threading_layer()
    import os

    report["machine"]["loadavg_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    report["machine"]["peak_rss_bytes"] = peak_rss_bytes()
    return report
