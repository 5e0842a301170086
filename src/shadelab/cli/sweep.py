"""`shadelab sweep` (every method over mesh collections, on Dask) and `shadelab sweep-report`."""
from __future__ import annotations

import signal
from pathlib import Path
from typing import List, Optional

import typer

from ..spans.registry import DEFAULT_METHODS, METHOD_LIST_HELP
from ..sweep.summary import DEFAULT_METRIC, ERROR_METRICS
from .app import command


def _terminate(signum, frame):
    raise KeyboardInterrupt  # SIGTERM (a batch system's stop) writes the finished rows as Ctrl-C does


@command()
def sweep(
    meshes: List[str] = typer.Argument(..., help="Mesh files, folders (searched recursively), glob patterns "
                                       "or built-in primitives (primitive:torus,segments=96)."),
    methods: Optional[str] = typer.Option(
        None, "--methods", "-m",
        help="Method list: " + METHOD_LIST_HELP + ". Default: " + ", ".join(DEFAULT_METHODS) + "."),
    sizes: str = typer.Option("256", "--sizes", help="Square image sizes, e.g. 256,512."),
    views: int = typer.Option(12, "--views", help="Views per mesh, spread evenly over a sphere around it."),
    reference: str = typer.Option("phong", "--reference", help="Method every other is compared against."),
    workers: Optional[int] = typer.Option(None, "--workers",
                                          help="Local worker processes (default: one per core)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler",
                                            help="Address of a running Dask scheduler, e.g. tcp://host:8786."),
    output: Path = typer.Option(Path("results.parquet"), "-o", "--output",
                                help="Results folder (Parquet parts) to write."),
    resume: bool = typer.Option(False, "--resume",
                                help="Keep the rows already in the output; run only the missing and failed ones."),
    report: Optional[Path] = typer.Option(None, "--report", help="Also write the report (plots, index.html) here."),
    flush_seconds: float = typer.Option(1.0, "--flush-seconds",
                                        help="Write finished rows at least this often, in seconds (0: after "
                                             "every task); a killed sweep loses at most this much."),
    progress: Optional[bool] = typer.Option(None, "--progress/--no-progress",
                                            help="Progress bar on stderr (default: when it is a terminal)."),
    allow_failures: bool = typer.Option(False, "--allow-failures",
                                        help="Exit 0 even when tasks failed (default: exit 1, naming the "
                                             "failing meshes)."),
):
    """Render every method on every mesh x view x size on a Dask cluster; one Parquet row per method.

    Exits 1 when any task failed (each failing mesh named with its first error line; the rows are written
    and the report made all the same), unless --allow-failures; 130 when interrupted."""
    from ..sweep.report import check_report_dir
    from ..sweep.runner import SweepInterrupted, run_sweep

    if report is not None:
        check_report_dir(report)
    old = signal.signal(signal.SIGTERM, _terminate)
    # Ctrl-C stops the sweep through KeyboardInterrupt, which writes the finished rows (not the command
    # line's immediate exit); the client compiles nothing, the workers do
    old_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        summary = run_sweep(meshes, ",".join(DEFAULT_METHODS) if methods is None else methods, sizes=sizes,
                            views=views, reference=reference, output=output, resume=resume, workers=workers,
                            scheduler=scheduler, progress=progress, flush_seconds=flush_seconds,
                            note=lambda line: typer.echo(f"shadelab: {line}", err=True))
    except SweepInterrupted as e:
        typer.echo(f"shadelab: {e}", err=True)
        raise typer.Exit(130)
    finally:
        signal.signal(signal.SIGTERM, old)
        signal.signal(signal.SIGINT, old_int)
    typer.echo(summary.line())
    for line in summary.failure_lines():
        typer.echo(f"shadelab: {line}", err=True)
    if report is not None:
        from ..sweep.report import write_report

        page = write_report(output, report)
        typer.echo(f"report -> {page}")
    if summary.failed and not allow_failures:
        raise typer.Exit(1)


@command("sweep-report")
def sweep_report(
    results: Path = typer.Argument(..., help="A sweep's results folder (or one Parquet file)."),
    output: Path = typer.Option(Path("sweep-report"), "-o", "--output", help="Directory to write."),
    metric: str = typer.Option(DEFAULT_METRIC, "--metric", help="Error figure of the plots: " +
                               ", ".join(ERROR_METRICS) + " (Gouraud and flat have no angles)."),
):
    """Plots (error against k, speed against error with the Pareto front, worst meshes) and index.html."""
    from ..sweep.report import check_report_dir, write_report

    check_report_dir(output)
    page = write_report(results, output, metric=metric)
    typer.echo(f"report -> {page}")
