"""`shadelab compile`: compile the kernels ahead of time (they are otherwise compiled on first use)."""
from __future__ import annotations

from typing import Optional

import typer

from ..spans.registry import METHOD_LIST_HELP
from .app import command, fail


@command("compile")
def compile_cmd(
    methods: Optional[str] = typer.Option(None, "--methods", "-m",
                                          help="Method list (default: every method): " + METHOD_LIST_HELP + "."),
    jobs: Optional[int] = typer.Option(None, "--jobs", "-j", help="Processes compiling at once (default: the "
                                       "cores, at most 4)."),
):
    """Compile every method's kernels now, with progress, so later renders start at once."""
    from .._jit import CACHE
    from ..compiling import compile_methods, default_jobs
    from ..spans.registry import parse_method, split_methods

    if CACHE.mode != "write":  # compiled now, the kernels would be gone when this command exits
        fail(f"compile: the kernel cache folder {CACHE.root} {CACHE.why}: nothing compiled now could be kept "
             f"(point SHADELAB_CACHE_DIR at a writable folder)")

    names = None
    if methods is not None:
        names = [parse_method(s).name for s in split_methods(methods)]
        if not names:
            fail("--methods: no method given")
    if jobs is not None and jobs < 1:
        fail(f"--jobs: must be >= 1, got {jobs}")
    import time

    t0 = time.perf_counter()
    res = compile_methods(names, jobs=jobs or default_jobs())
    for n, s in res.items():
        typer.echo(f"{n}: {s:.1f} s")
    typer.echo(f"compiled {len(res)} methods in {time.perf_counter() - t0:.1f} s")
