"""`run_sweep`: a sweep's tasks onto a Dask cluster, their rows into the results folder as they finish.

A bounded window of tasks is in flight (a few per worker thread), so a sweep of millions of renders
neither floods the scheduler nor keeps results waiting in workers' memory, and stops promptly when
interrupted. A task whose worker dies is run again by Dask on another worker (its rows then come once);
a task that keeps killing workers becomes error rows like any failed task.
"""
from __future__ import annotations

import itertools
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

from ..errors import ShadelabError
from ..progress import Progress
from . import plan, store
from .cluster import Cluster, connect, local_cluster
from .task import error_rows, error_text, run_task

#: Tasks in flight per worker thread.
WINDOW_PER_THREAD = 3


@dataclass
class SweepSummary:
    """What a sweep did; `line()` is the summary line the CLI prints."""

    output: str
    meshes: int
    tasks: int            # mesh x view x size combinations in all
    skipped: int          # already in the output (--resume)
    run: int              # finished in this run
    failed: int           # of those, error rows
    rows_written: int
    rows_total: int       # rows in the output afterwards
    workers: int
    seconds: float        # from the first task submitted to the last row written (cluster start excluded)
    start_seconds: float  # starting or reaching the cluster
    task_seconds: float   # the workers' own time in this run's tasks, summed
    failures: dict[str, str] = field(default_factory=dict)  # failed mesh -> its first error line

    @property
    def tasks_per_second(self) -> float:
        return self.run / self.seconds if self.seconds > 0 else 0.0

    def line(self) -> str:
        skipped = f", {self.skipped} already done" if self.skipped else ""
        return (f"sweep: {self.run} of {self.tasks} tasks run{skipped}, {self.failed} failed; "
                f"{self.rows_written} rows written, {self.rows_total} in {self.output}; "
                f"{self.seconds:.1f} s on {self.workers} worker(s), {self.tasks_per_second:.2f} tasks/s")

    def failure_lines(self) -> list[str]:
        """One line per mesh with a failed task: the mesh and the first error it gave."""
        return [f"failed: {mesh}: {err}" for mesh, err in sorted(self.failures.items())]

    def to_dict(self) -> dict:
        return {**asdict(self), "tasks_per_second": self.tasks_per_second}


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM, in the CLI) during a sweep, after every finished row was written."""

    def __init__(self, rows_written: int, output):
        super().__init__(f"interrupted: {rows_written} rows written to {output}; run again with --resume "
                         "to add the rest")
        self.rows_written = rows_written


def run_sweep(meshes, methods, *, sizes="256", views: int = 12, reference: str = "phong",
              output="results.parquet", resume: bool = False, workers: int | None = None,
              scheduler: str | None = None, cluster: Cluster | None = None, progress: bool | None = None,
              flush_seconds: float = 1.0, note: Callable[[str], None] | None = None) -> SweepSummary:
    """Render and compare every method on every mesh x view x size, on Dask; rows go to `output`.

    meshes:  mesh files, folders, glob patterns; methods: a method list (`split_methods`) or specs;
    sizes:   '256,512' or ints (square images); views: directions spread over the sphere;
    resume:  keep the rows `output` already holds and run only the missing (and failed) ones;
    workers: local worker processes (default one per core); scheduler: an existing cluster's address;
    cluster: an open `Cluster`, or a `distributed.Client` of any cluster (dask-jobqueue, Kubernetes, ...),
             to use instead of either (not closed here);
    progress: the bar on stderr (default: when stderr is a terminal); flush_seconds: see ResultsWriter;
    note:    told one-line notes before the cluster starts (that the kernels will be compiled first).
    Bad arguments raise ShadelabError before anything starts.
    """
    if workers is not None and scheduler is not None:
        raise ShadelabError("--workers and --scheduler: give one of them (workers are the cluster's)")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ShadelabError(f"--workers: must be a positive integer, got {workers!r}")
    if not (isinstance(flush_seconds, (int, float)) and 0 <= flush_seconds < math.inf):
        raise ShadelabError(f"--flush-seconds: must be a number >= 0 (seconds), got {flush_seconds!r}")
    specs, ref = plan.parse_specs(methods, reference)
    size_list = plan.parse_sizes(sizes)
    views = plan.check_views(views)
    paths = plan.find_meshes(meshes)
    store.check_output(Path(output).expanduser(), resume)
    out = Path(output).expanduser().absolute()

    done: set = set()
    if resume and out.is_dir() and store.part_files(out):
        existing = store.read_results(out)
        check_directions(existing, out)
        done = store.row_keys(existing, failed=False)
        tasks, skipped = plan.make_tasks(paths, size_list, views, specs, ref, done)
        retry = store.row_keys(existing, failed=True) & {t.key(m) for t in tasks for m in t.methods}
        if retry:
            store.compact(out, drop=retry)  # failed rows about to run again leave the table first
    else:
        tasks, skipped = plan.make_tasks(paths, size_list, views, specs, ref)
    total = len(tasks) + skipped

    t_start = time.perf_counter()
    counts = {"finished": 0, "failed": 0, "task_seconds": 0.0, "seconds": 0.0, "failures": {}}
    start_seconds, n_workers, written = 0.0, 0, 0
    if tasks:
        from ..compiling import compiled
        from ..spans.registry import parse_method

        cold = [n for n in dict.fromkeys(parse_method(s).name for s in [*specs, ref]) if not compiled(n)]
        if note is not None and cold:  # the workers share this process's cache
            note(f"the workers compile the kernels for {', '.join(cold)} first (first use with this version of "
                 f"shadelab; 1-2 minutes per method on one core; cached afterwards; `shadelab compile` does it "
                 f"ahead of time)")
        own = cluster is None
        if own:
            cluster = connect(scheduler) if scheduler else local_cluster(workers)
        elif not isinstance(cluster, Cluster):
            cluster = Cluster(cluster, None, cluster.scheduler.address)
        try:
            cluster.info()  # every worker can import shadelab (else one line, before any task)
            # the kernels first, with a line as each is done (a cold cluster was silent for minutes)
            cluster.warm([parse_method(s).name for s in [*specs, ref]], note)
            start_seconds = time.perf_counter() - t_start
            n_workers = cluster.workers
            writer = store.ResultsWriter(out, flush_seconds)
            interrupted = False
            t0 = time.perf_counter()
            try:
                _run(cluster, tasks, writer, progress, skipped, counts)
            except KeyboardInterrupt:
                interrupted = True
            finally:
                writer.close()  # every finished row, whatever stopped the loop
                counts["seconds"] = time.perf_counter() - t0
            if interrupted:
                raise SweepInterrupted(writer.written, output)
            written = writer.written
        except KeyboardInterrupt:
            if own:
                cluster.close(quiet=True)  # the cancelled tasks' warnings are no news after Ctrl-C
                own = False
            raise
        finally:
            if own:
                cluster.close()
    merged = store.compact(out) if out.is_dir() else None
    return SweepSummary(output=str(output), meshes=len(paths), tasks=total, skipped=skipped,
                        run=counts["finished"], failed=counts["failed"], rows_written=written,
                        rows_total=0 if merged is None else merged.num_rows, workers=n_workers,
                        seconds=counts["seconds"], start_seconds=start_seconds,
                        task_seconds=counts["task_seconds"], failures=counts["failures"])


def check_directions(existing, out: Path) -> None:
    """ShadelabError when the rows `out` holds were seen from other directions than this version's views
    (the lattice was turned off the coordinate planes): resuming would mix two sets under one view index."""
    import numpy as np

    from ..scene.framing import sphere_directions

    cols = [existing.column(c).to_numpy(zero_copy_only=False).astype(np.float64)
            for c in ("views", "view", "view_x", "view_y", "view_z")]
    views, view, xyz = cols[0], cols[1], np.stack(cols[2:], axis=1)
    ok = np.isfinite(views) & np.isfinite(view) & np.isfinite(xyz).all(axis=1)
    for n in np.unique(views[ok]).astype(int):
        rows = ok & (views == n)
        want = sphere_directions(n)[view[rows].astype(int)]
        if not np.allclose(xyz[rows], want, rtol=0, atol=1e-9):
            raise ShadelabError(f"--resume: {out} holds views from other directions (an older shadelab's, "
                                "before its views were turned off the coordinate planes); write a new folder")


def _run(cluster: Cluster, tasks: list, writer: store.ResultsWriter, progress, skipped: int, counts: dict) -> None:
    """Submit `tasks` through a window and hand each one's rows to `writer` as it finishes; count them."""
    from distributed import as_completed

    client = cluster.client
    window = max(2, WINDOW_PER_THREAD * max(1, cluster.threads))
    pending = iter(tasks)
    of_future: dict = {}

    def submit(n: int) -> list:
        futs = []
        for task in itertools.islice(pending, n):
            f = client.submit(run_task, task, pure=False)
            of_future[f] = task
            futs.append(f)
        return futs

    t0 = time.perf_counter()
    done = f", {skipped} done before" if skipped else ""
    with Progress(len(tasks), "sweep", progress, rate_unit="tasks/s") as bar:
        bar.step(f"0 failed{done}", rate="")
        queue = as_completed(submit(window))
        for fut in queue:
            task = of_future.pop(fut)
            try:
                rows = fut.result()
            except Exception as e:  # noqa: BLE001  (a worker that died too often, a lost task)
                rows = error_rows(task, f"worker: {error_text(e)}")
            fut.release()
            writer.add(rows)
            counts["finished"] += 1
            if rows[0]["error"] is not None:
                counts["failed"] += 1
                counts["failures"].setdefault(task.mesh, rows[0]["error"].splitlines()[0])
            counts["task_seconds"] += rows[0].get("task_seconds") or 0.0
            rate = counts["finished"] / (time.perf_counter() - t0)
            bar.step(f"{counts['failed']} failed{done}", advance=1, rate=f"{rate:.2f}")
            for f in submit(max(0, window - queue.count())):
                queue.add(f)
