"""How `shadelab sweep` scales: the same sweep of the shared meshes on 1 and on 2 local workers, and what
one task costs at each size (for projecting a large sweep).

    python benchmarks/sweep_scaling.py [--views 4] [--size 256] [--rounds 2] [--cost-sizes 256,512,1024]
                                       [--json FILE]

Each round runs the sweep once per worker count (order alternating between rounds, so drift of the shared
machine hits both alike) through `shadelab.sweep.run_sweep`, the code path of the CLI, on a LocalCluster
started and warmed (every kernel loaded on every worker) before the clock starts. Reported per run:

- throughput: tasks finished / seconds from the first task submitted to the last row written;
- per-task overhead: (workers x those seconds - the workers' own task seconds) / tasks, i.e. the time a
  worker slot spends on anything but running tasks (scheduling, transfer, writing, waiting at the end),
  and its ratio to the mean task time (a task: mesh load, reference + two frames per method, compare);
- the 2-worker / 1-worker throughput ratio, paired by round, median over rounds;
- the same tasks run by 1 and by 2 plain processes (`multiprocessing.Pool`, no Dask, no writing: the
  machine's own ceiling for two processes, which another user's load lowers), and the sweep's efficiency
  against it: (Dask ratio) / (plain ratio).

Then one sweep on 1 worker of every shared mesh, one view, at each of `--cost-sizes` with the ten methods of
`COST_METHODS` (the issue's example: 10 methods), gives the mean task seconds per size, wall and CPU, and
from the CPU seconds (which other users' load on a shared machine does not inflate as much) the projected
time of 10,000 meshes x 12 views x those sizes on N workers (at the measured overhead).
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


#: Ten methods for the cost per task (besides the reference).
COST_METHODS = "flat;gouraud;phong-scalar;slerp;binary:k=1;binary:k=2;binary:k=3;binary:k=2,tail=exact;" \
               "binary:k=3,tail=exact;equal-angle:k=2"


def warm_worker(methods: list[str]) -> float:
    """Load (or compile) every kernel the sweep needs on this worker; seconds taken."""
    import shadelab

    t0 = time.perf_counter()
    scene = shadelab.default_scene().with_image_size(16, 16)
    with shadelab.Renderer(scene, threads=1) as r:
        for m in methods:
            r.render(m)
    return time.perf_counter() - t0


def warmed_pid(methods: list[str]) -> int:
    warm_worker(methods)
    time.sleep(0.2)  # long enough that every process of the pool takes one
    return os.getpid()


def plain_run(meshes: str, methods: list[str], reference: str, workers: int, views: int, size: int) -> dict:
    """The sweep's tasks on a plain process pool (one numba thread each), rows discarded: no Dask."""
    import multiprocessing as mp

    from shadelab.sweep.plan import find_meshes, make_tasks
    from shadelab.sweep.task import run_task

    tasks, _ = make_tasks(find_meshes([meshes]), [size], views, methods, reference)
    os.environ["NUMBA_NUM_THREADS"] = "1"  # for the pool's processes (spawned below)
    try:
        with mp.get_context("spawn").Pool(workers) as pool:
            pids: set = set()
            while len(pids) < workers:
                pids |= set(pool.map(warmed_pid, [[reference] + methods] * workers, chunksize=1))
            t0 = time.perf_counter()
            rows = [r for task_rows in pool.imap_unordered(run_task, tasks, chunksize=1) for r in task_rows[:1]]
            seconds = time.perf_counter() - t0
    finally:
        del os.environ["NUMBA_NUM_THREADS"]
    return {"workers": workers, "tasks": len(rows), "seconds": seconds, "tasks_per_second": len(rows) / seconds,
            "failed": sum(r["error"] is not None for r in rows)}


def sweep_on(workers: int, meshes: str, methods: list[str], reference: str, views: int, sizes: str):
    """(summary, the results table, seconds to start and warm the cluster) of one sweep on a fresh,
    warmed LocalCluster."""
    from shadelab.sweep import read_results, run_sweep
    from shadelab.sweep.cluster import local_cluster

    t0 = time.perf_counter()
    with local_cluster(workers) as cluster:
        cluster.client.run(warm_worker, [reference] + methods)
        start = time.perf_counter() - t0
        with tempfile.TemporaryDirectory() as tmp:
            s = run_sweep([meshes], ";".join(methods), sizes=sizes, views=views, reference=reference,
                          output=Path(tmp) / "r.parquet", cluster=cluster, progress=False)
            table = read_results(Path(tmp) / "r.parquet")
    return s, table, start


def one_run(meshes: str, methods: list[str], reference: str, workers: int, views: int, size: int) -> dict:
    s, _, start = sweep_on(workers, meshes, methods, reference, views, str(size))
    slots = workers * s.seconds
    overhead = (slots - s.task_seconds) / s.run
    return {"workers": workers, "tasks": s.run, "failed": s.failed, "rows": s.rows_written,
            "seconds": s.seconds, "task_seconds": s.task_seconds, "tasks_per_second": s.run / s.seconds,
            "mean_task_ms": s.task_seconds / s.run * 1e3, "overhead_ms_per_task": overhead * 1e3,
            "overhead_ratio": overhead / (s.task_seconds / s.run), "cluster_start_seconds": start}


def task_cost(meshes: str, reference: str, sizes: list[int], overhead: float) -> dict:
    """Mean task seconds per size (1 worker, COST_METHODS, one view of every mesh) and the projection."""
    import pyarrow.compute as pc

    from shadelab.sweep.plan import parse_specs

    methods, _ = parse_specs(COST_METHODS, reference)
    s, table, _ = sweep_on(1, meshes, methods, reference, 1, ",".join(map(str, sizes)))
    ok = table.filter(pc.is_null(table.column("error")))
    per_size, cpu_per_size = {}, {}
    for size in sizes:
        t = ok.filter(pc.equal(ok.column("size"), size))
        cols = [t.column(c).to_pylist() for c in ("mesh", "view", "task_seconds", "task_cpu_seconds")]
        tasks = {(m, v): (sec, cpu) for m, v, sec, cpu in zip(*cols)}  # a task's columns repeat per method
        per_size[size] = statistics.mean(w for w, _ in tasks.values())
        cpu_per_size[size] = statistics.mean(c for _, c in tasks.values())
    # 10,000 meshes x 12 views x the sizes, from the CPU time (the load of other users adds wall time only)
    task_s = sum(cpu_per_size.values()) * 12 * 10_000 * (1 + overhead)
    return {"methods": methods, "mean_task_seconds": per_size, "mean_task_cpu_seconds": cpu_per_size,
            "tasks": s.run, "failed": s.failed,
            "projection_10k_x12_seconds": {n: task_s / n for n in (1, 2, 16, 64, 256)}}


def scaling_summary(runs: list, plain: list, rounds: int, size: int) -> dict:
    """Paired 2/1 ratios (Dask, plain processes), overheads; printed as one line."""
    by = {(x["round"], x["workers"]): x for x in runs}
    ratios = [by[(r, 2)]["tasks_per_second"] / by[(r, 1)]["tasks_per_second"] for r in range(rounds)]
    pby = {(x["round"], x["workers"]): x for x in plain}
    pratios = [pby[(r, 2)]["tasks_per_second"] / pby[(r, 1)]["tasks_per_second"] for r in range(rounds)]
    one = [x for x in runs if x["workers"] == 1]
    summary = {
        "speedup_2_over_1": statistics.median(ratios), "speedup_per_round": ratios,
        "plain_speedup_2_over_1": statistics.median(pratios), "plain_speedup_per_round": pratios,
        "efficiency_against_plain": statistics.median(d / p for d, p in zip(ratios, pratios)),
        "tasks_per_second_1": statistics.median(x["tasks_per_second"] for x in one),
        "mean_task_ms_1": statistics.median(x["mean_task_ms"] for x in one),
        "overhead_ratio_1": statistics.median(x["overhead_ratio"] for x in one),
        "overhead_ms_per_task_1": statistics.median(x["overhead_ms_per_task"] for x in one),
        "overhead_ratio_2": statistics.median(x["overhead_ratio"] for x in runs if x["workers"] == 2),
    }
    print(f"2 workers / 1 worker throughput: {summary['speedup_2_over_1']:.2f}x (per round: "
          f"{', '.join(f'{x:.2f}' for x in ratios)}); plain processes: {summary['plain_speedup_2_over_1']:.2f}x; "
          f"efficiency {summary['efficiency_against_plain']:.2f}; per-task overhead on 1 worker "
          f"{summary['overhead_ms_per_task_1']:.1f} ms = {summary['overhead_ratio_1']:.1%} of a "
          f"{summary['mean_task_ms_1']:.0f} ms task at {size}x{size}")
    return summary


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
    ap.add_argument("--rounds", type=int, default=2, help="scaling rounds (0: only the cost per task)")
    ap.add_argument("--cost-sizes", default="256,512,1024", help="sizes of the cost per task ('' to skip)")
    ap.add_argument("--json", type=Path, help="write every run and the summary here")
    a = ap.parse_args(argv)
    if not Path(a.meshes).is_dir():
        print(f"sweep_scaling: no mesh folder {a.meshes} (set SHADELAB_MESHES)", file=sys.stderr)
        return 2
    from shadelab.sweep.plan import parse_specs

    methods, reference = parse_specs(a.methods, a.reference)
    runs, plain = [], []
    for r in range(a.rounds):
        for n in ((1, 2) if r % 2 == 0 else (2, 1)):
            run = one_run(a.meshes, methods, reference, n, a.views, a.size)
            run["round"] = r
            runs.append(run)
            print(f"round {r}: {n} worker(s): {run['tasks']} tasks in {run['seconds']:.2f} s = "
                  f"{run['tasks_per_second']:.3f} tasks/s; mean task {run['mean_task_ms']:.0f} ms, overhead "
                  f"{run['overhead_ms_per_task']:.1f} ms/task ({run['overhead_ratio']:.1%})", flush=True)
            p = plain_run(a.meshes, methods, reference, n, a.views, a.size)
            p["round"] = r
            plain.append(p)
            print(f"round {r}: {n} plain process(es): {p['tasks']} tasks in {p['seconds']:.2f} s = "
                  f"{p['tasks_per_second']:.3f} tasks/s", flush=True)
    summary: dict = {}
    if runs:
        summary = scaling_summary(runs, plain, a.rounds, a.size)
    if a.cost_sizes:
        cost = task_cost(a.meshes, reference, [int(x) for x in a.cost_sizes.split(",")],
                         summary.get("overhead_ratio_1", 0.0))
        summary["cost"] = cost
        sizes = ", ".join(f"{k}x{k}: {v:.2f} s ({cost['mean_task_cpu_seconds'][k]:.2f} s CPU)"
                          for k, v in cost["mean_task_seconds"].items())
        print(f"mean task on 1 worker, {len(cost['methods'])} methods + reference: {sizes}")
        print("projected 10,000 meshes x 12 views x " + "+".join(map(str, cost["mean_task_seconds"])) + ": " +
              ", ".join(f"{n} workers {sec / 3600:.1f} h" for n, sec in cost["projection_10k_x12_seconds"].items()))
    if a.json:
        args = {k: str(v) for k, v in vars(a).items()}
        args["meshes"] = os.path.relpath(a.meshes, Path(__file__).resolve().parents[1])  # no machine's path
        a.json.write_text(json.dumps({"args": args, "machine": machine_info(), "load_average": os.getloadavg(),
                                      "runs": runs, "plain_runs": plain, "summary": summary},
                                     indent=2, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
