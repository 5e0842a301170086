"""`shadelab bench`: the benchmark suites (see shadelab.bench and benchmarks/README.md)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from ..spans.registry import METHOD_LIST_HELP
from .app import command, fail


@command()
def bench(
    suite: str = typer.Option("normalization", "--suite", help="normalization | frame | threads | peer | all "
                              "(comma-separated for several)."),
    quick: bool = typer.Option(False, "--quick", help="Seconds-long subset: tiny batches, 3 rounds, teapot 128x128."),
    json_out: Optional[Path] = typer.Option(None, "--json", help="Write every case, its rounds and the machine as JSON."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write a PNG: ns/pixel per method, one panel per suite."),
    rounds: Optional[int] = typer.Option(None, "--rounds", help="Interleaved rounds per group (default 9; quick 3)."),
    methods: Optional[str] = typer.Option(None, "--methods", help="Method list, e.g. "
                                          "'phong,binary:k=2,tail=exact;slerp': " + METHOD_LIST_HELP + "."),
    meshes: Optional[Path] = typer.Option(None, "--meshes", help="Folder with spot/, bunny/, armadillo/, "
                                          "teapot/ (default: $SHADELAB_MESHES, else shared/meshes beside the "
                                          "repository)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the workloads and of the round order."),
    memory: Optional[bool] = typer.Option(None, "--memory/--no-memory", help="Armadillo peak-RSS probe "
                                          "(default: on in full frame runs)."),
):
    """Benchmark the span methods (normalization), whole frames, thread scaling and the OpenGL peer."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from ..bench import SUITES, run_benchmarks
    from ..bench.report import tables, trust_warnings
    from ..frame import check_output_path
    from ..jsonutil import to_jsonable
    from ..spans.registry import split_methods
    from ..tables import console as text_console

    names = [s.strip() for s in suite.split(",") if s.strip()]
    for s in names:
        if s != "all" and s not in SUITES:
            fail(f"--suite: must be one of {', '.join(SUITES)}, all; got {s!r}")
    if rounds is not None and rounds < 1:
        fail(f"--rounds: must be >= 1, got {rounds}")
    if meshes is not None and not meshes.is_dir():
        fail(f"--meshes: not a folder: {meshes}")
    for path, what in ((json_out, "--json"), (plot, "--plot")):
        if path is not None:
            check_output_path(path, what)
    if plot is not None:
        from matplotlib.backend_bases import FigureCanvasBase

        kinds = FigureCanvasBase.get_supported_filetypes()
        if plot.suffix.lower().lstrip(".") not in kinds:
            fail(f"--plot {plot}: give a file name ending in one of "
                 f"{', '.join('.' + k for k in sorted(kinds))} (.png is the usual one)")
    specs = split_methods(methods) if methods else None
    console = Console(stderr=True)
    with Progress(TextColumn("{task.description}", style="dim"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=console, transient=True) as prog:
        task = prog.add_task("bench", total=None)
        report = run_benchmarks(names, quick=quick, rounds=rounds, methods=specs, meshes=meshes, seed=seed,
                                progress=lambda n, d: prog.update(task, advance=n, description=d[:60]),
                                set_total=lambda n: prog.update(task, total=n), memory=memory)
    out = text_console()
    for t in tables(report):
        out.print(t)
    for line in trust_warnings(report):  # after the tables, where they are read
        typer.echo(f"shadelab: warning: {line}", err=True)
    if json_out is not None:
        json_out.write_text(json.dumps(to_jsonable(report), indent=1) + "\n")
        out.print(f"json -> {json_out}")
    if plot is not None:
        from ..bench.plot import plot_report

        plot_report(report, plot)
        out.print(f"plot -> {plot}")
