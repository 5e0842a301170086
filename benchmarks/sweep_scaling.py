"""How `shadelab sweep` scales: the same sweep of the shared meshes on 1 and on 2 local workers.

    python benchmarks/sweep_scaling.py [--views 4] [--size 256] [--rounds 2] [--json FILE]

Each round runs the sweep once per worker count (order alternating between rounds, so drift of the shared
machine hits both alike) through `shadelab.sweep.run_sweep`, the code path of the CLI, on a LocalCluster
started and warmed (every kernel loaded on every worker) before the clock starts. Reported per run:

- throughput: tasks finished / seconds from the first task submitted to the last row written;
- per-task overhead: (workers x those seconds - the workers' own task seconds) / tasks, i.e. the time a
  worker slot spends on anything but running tasks (scheduling, transfer, writing, waiting at the end),
  and its ratio to the mean task time (a task: mesh load, reference + two frames per method, compare);
- the 2-worker / 1-worker throughput ratio, paired by round, median over rounds.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path


def warm_worker(methods: list[str]) -> float:
    """Load (or compile) every kernel the sweep needs on this worker; seconds taken."""
    import shadelab

    t0 = time.perf_counter()
    scene = shadelab.default_scene().with_image_size(16, 16)
    with shadelab.Renderer(scene, threads=1) as r:
        for m in methods:
            r.render(m)
    return time.perf_counter() - t0


def one_run(meshes: str, methods: list[str], reference: str, workers: int, views: int, size: int) -> dict:
    from shadelab.sweep import run_sweep
    from shadelab.sweep.cluster import local_cluster

    t0 = time.perf_counter()
    with local_cluster(workers) as cluster:
        warm = cluster.client.run(warm_worker, [reference] + methods)
        start = time.perf_counter() - t0
        with tempfile.TemporaryDirectory() as tmp:
            s = run_sweep([meshes], ",".join(methods), sizes=str(size), views=views, reference=reference,
                          output=Path(tmp) / "r.parquet", cluster=cluster, progress=False)
    slots = workers * s.seconds
    overhead = (slots - s.task_seconds) / s.run
    return {"workers": workers, "tasks": s.run, "failed": s.failed, "rows": s.rows_written,
            "seconds": s.seconds, "task_seconds": s.task_seconds, "tasks_per_second": s.run / s.seconds,
            "mean_task_ms": s.task_seconds / s.run * 1e3, "overhead_ms_per_task": overhead * 1e3,
            "overhead_ratio": overhead / (s.task_seconds / s.run), "cluster_start_seconds": start,
            "warm_seconds": warm}


def main(argv=None) -> int:
    from shadelab.bench.machine import machine_info
    from shadelab.paths import meshes_dir
    from shadelab.spans.registry import DEFAULT_METHODS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--meshes", default=str(meshes_dir()), help="mesh folder (default: the shared meshes)")
    ap.add_argument("--methods", default=",".join(m for m in DEFAULT_METHODS if m != "phong"))
    ap.add_argument("--reference", default="phong")
    ap.add_argument("--views", type=int, default=4)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--json", type=Path, help="write every run and the summary here")
    a = ap.parse_args(argv)
    if not Path(a.meshes).is_dir():
        print(f"sweep_scaling: no mesh folder {a.meshes} (set SHADELAB_MESHES)", file=sys.stderr)
        return 2
    from shadelab.sweep.plan import parse_specs

    methods, reference = parse_specs(a.methods, a.reference)
    runs = []
    for r in range(a.rounds):
        for n in ((1, 2) if r % 2 == 0 else (2, 1)):
            run = one_run(a.meshes, methods, reference, n, a.views, a.size)
            run["round"] = r
            runs.append(run)
            print(f"round {r}: {n} worker(s): {run['tasks']} tasks in {run['seconds']:.2f} s = "
                  f"{run['tasks_per_second']:.3f} tasks/s; mean task {run['mean_task_ms']:.0f} ms, overhead "
                  f"{run['overhead_ms_per_task']:.1f} ms/task ({run['overhead_ratio']:.1%})", flush=True)
    by = {(x["round"], x["workers"]): x for x in runs}
    ratios = [by[(r, 2)]["tasks_per_second"] / by[(r, 1)]["tasks_per_second"] for r in range(a.rounds)]
    one = [x for x in runs if x["workers"] == 1]
    summary = {
        "speedup_2_over_1": statistics.median(ratios), "speedup_per_round": ratios,
        "tasks_per_second_1": statistics.median(x["tasks_per_second"] for x in one),
        "mean_task_ms_1": statistics.median(x["mean_task_ms"] for x in one),
        "overhead_ratio_1": statistics.median(x["overhead_ratio"] for x in one),
        "overhead_ms_per_task_1": statistics.median(x["overhead_ms_per_task"] for x in one),
        "overhead_ratio_2": statistics.median(x["overhead_ratio"] for x in runs if x["workers"] == 2),
    }
    print(f"2 workers / 1 worker throughput: {summary['speedup_2_over_1']:.2f}x (per round: "
          f"{', '.join(f'{x:.2f}' for x in ratios)}); per-task overhead on 1 worker "
          f"{summary['overhead_ms_per_task_1']:.1f} ms = {summary['overhead_ratio_1']:.1%} of a "
          f"{summary['mean_task_ms_1']:.0f} ms task at {a.size}x{a.size}")
    if a.json:
        a.json.write_text(json.dumps({"args": {k: str(v) for k, v in vars(a).items()},
                                      "machine": machine_info(), "load_average": os.getloadavg(),
                                      "runs": runs, "summary": summary}, indent=2, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
