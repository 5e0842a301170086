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

    from ..compiling import compiled
    from ..spans.registry import METHODS

    # which were compiled before (a marker beside the cache): those are loaded from it, not compiled
    cached = {n for n in (list(METHODS) if names is None else names) if compiled(n)}
    t0 = time.perf_counter()
    res = compile_methods(names, jobs=jobs or default_jobs())
    for n, s in res.items():
        typer.echo(f"{n}: {s:.1f} s" + (" (loaded from the cache)" if n in cached else ""))
    typer.echo(f"{done_line(len(res) - len(cached & set(res)), len(cached & set(res)))} "
               f"in {time.perf_counter() - t0:.1f} s")


def done_line(compiled_now: int, loaded: int) -> str:
    """"compiled 3 methods", "loaded 8 methods from the kernel cache", or both."""
    def n(k: int) -> str:
        return f"{k} method{'s' if k != 1 else ''}"

    if not loaded:
        return f"compiled {n(compiled_now)}"
    if not compiled_now:
        return f"loaded {n(loaded)} from the kernel cache"
    return f"compiled {n(compiled_now)} and loaded {loaded} from the kernel cache"
