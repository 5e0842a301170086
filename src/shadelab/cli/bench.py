"""`shadelab bench`: the benchmark suites (see shadelab.bench and benchmarks/README.md)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from . import app, fail


@app.command()
def bench(
    suite: str = typer.Option("normalization", "--suite", help="normalization | frame | threads | peer | all "
                              "(comma-separated for several)."),
    quick: bool = typer.Option(False, "--quick", help="Seconds-long subset: tiny batches, 3 rounds, teapot 128x128."),
    json_out: Optional[Path] = typer.Option(None, "--json", help="Write every case, its rounds and the machine as JSON."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write a PNG: ns/pixel per method, one panel per suite."),
    rounds: Optional[int] = typer.Option(None, "--rounds", help="Interleaved rounds per group (default 9; quick 3)."),
    methods: Optional[str] = typer.Option(None, "--methods", help="Method specs, comma-separated: "
                                          "'phong,binary:k=2,tail=exact,slerp' (key=value after a comma continues a spec; "
                                          "';' always separates)."),
    meshes: Optional[Path] = typer.Option(None, "--meshes", help="Folder with spot/, bunny/, armadillo/ "
                                          "(default: shared/meshes beside the repository)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the workloads and of the round order."),
    memory: Optional[bool] = typer.Option(None, "--memory/--no-memory", help="Armadillo peak-RSS probe "
                                          "(default: on in full frame runs)."),
):
    """Benchmark the span methods (normalization), whole frames, thread scaling and the OpenGL peer."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from ..bench import SUITES, run_benchmarks
    from ..bench.report import tables

    names = [s.strip() for s in suite.split(",") if s.strip()]
    for s in names:
        if s != "all" and s not in SUITES:
            fail(f"--suite: must be one of {', '.join(SUITES)}, all; got {s!r}")
    if rounds is not None and rounds < 1:
        fail(f"--rounds: must be >= 1, got {rounds}")
    if meshes is not None and not meshes.is_dir():
        fail(f"--meshes: not a folder: {meshes}")
    specs = split_methods(methods) if methods else None
    console = Console(stderr=True)
    with Progress(TextColumn("{task.description}", style="dim"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=console, transient=True) as prog:
        task = prog.add_task("bench", total=None)
        report = run_benchmarks(names, quick=quick, rounds=rounds, methods=specs, meshes=meshes, seed=seed,
                                progress=lambda n, d: prog.update(task, advance=n, description=d[:60]),
                                set_total=lambda n: prog.update(task, total=n), memory=memory)
    out = Console()
    for t in tables(report):
        out.print(t)
    if json_out is not None:
        json_out.parent.mkdir(parents=True, exist_ok=True)
        json_out.write_text(json.dumps(report, indent=1, default=_jsonable) + "\n")
        out.print(f"json -> {json_out}")
    if plot is not None:
        from ..bench.plot import plot_report

        plot.parent.mkdir(parents=True, exist_ok=True)
        plot_report(report, plot)
        out.print(f"plot -> {plot}")


def split_methods(text: str) -> list[str]:
    """'phong,binary:k=2,tail=exact,slerp' -> ['phong', 'binary:k=2,tail=exact', 'slerp']: a comma
    followed by key=value continues the previous spec; ';' always separates."""
    out: list[str] = []
    for chunk in text.split(";"):
        for item in chunk.split(","):
            item = item.strip()
            if not item:
                continue
            if out and "=" in item and ":" not in item and not item.startswith("+"):
                out[-1] += "," + item
            else:
                out.append(item)
    return out


def _jsonable(o):
    import numpy as np

    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, Path):
        return str(o)
    return str(o)
