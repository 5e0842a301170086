"""What is compiled, what is not yet, and compiling ahead of time (`shadelab compile`).

numba compiles each kernel on first use and caches it (under `shadelab._jit`'s cache folder, one per
version of the sources; `_jit.CACHE` says whether it is writable, read-only or unusable); the renderer's
passes are compiled once, and each span method's batch loop once (`spans.dispatch`). A method counts as compiled
once a frame of it has been rendered with this version of the sources: `mark_compiled` leaves a marker
file beside numba's cache, written only after the render returned (so an interrupted compile is not
taken for a finished one). `compiled(name)` reads it; the CLI uses it to say, before it starts, that a
method's kernels are about to be compiled and to show a spinner meanwhile.

`compile_methods` renders a small scene that takes every path of the pipeline (clipping at the near
plane, spans short and long, partly hidden spans, point and directional lights) with each method, and
the benchmark's span-batch driver and the colour methods' lighting too, so that later runs start warm.
"""
from __future__ import annotations

import os
import sys
import time
from contextlib import contextmanager
from pathlib import Path


_HERE: set[tuple[str, str]] = set()  # (backend, method) compiled in this process, whatever the cache


def _marker_dir() -> Path | None:
    from ._jit import CACHE

    return None if CACHE.dir is None else Path(CACHE.dir) / "compiled"


def _marker(name: str, backend: str = "software") -> Path | None:
    from .spans.registry import METHODS

    mid = METHODS[name].id if name in METHODS else name
    d = _marker_dir()
    return None if d is None else d / f"{backend}-{name}-{mid}"


def compiled(name: str, backend: str = "software") -> bool:
    """Whether method `name`'s kernels have been compiled (and cached) for this version of shadelab."""
    if backend != "software":
        return True  # the OpenGL backend compiles shaders in the driver, in milliseconds
    if (backend, name) in _HERE:
        return True
    p = _marker(name, backend)
    return p is not None and p.is_file()


def mark_compiled(name: str, backend: str = "software") -> None:
    _HERE.add((backend, name))
    p = _marker(name, backend)
    if p is None or p.is_file():
        return
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.touch()
    except OSError:  # the cache folder went away or read-only underneath us: this process knows anyway
        pass


def cache_remark() -> str:
    """What becomes of kernels compiled now, for the notice before a compile (`_jit.CACHE`)."""
    from ._jit import CACHE

    if CACHE.mode == "write":
        return "cached afterwards"
    if CACHE.mode == "read-only":
        return f"not in the read-only cache {CACHE.root}: kept for this run only"
    return "the kernel cache is unusable: compiled in memory for this run only"


@contextmanager
def compile_notice(names, backend: str = "software", enabled: bool | None = None):
    """Around a render: when a method in `names` is not compiled yet, say so on stderr first (one line),
    and while it runs show a spinner with the elapsed time (only on a terminal). Yields whether anything
    was to be compiled; marks the methods compiled when the block finishes without an error."""
    todo = [n for n in dict.fromkeys(names) if not compiled(n, backend)]
    if not todo:
        yield False
        return
    what = ", ".join(todo)
    remark = cache_remark()
    line = (f"compiling the kernels for {what} (first use with this version of shadelab: the renderer's "
            f"passes once, about 30 s on 2 cores, then 1-10 s per method; {remark}"
            + ("; `shadelab compile` does it ahead of time)" if remark == "cached afterwards" else ")"))
    tty = sys.stderr.isatty() if enabled is None else enabled
    if not tty:
        print(f"shadelab: {line}", file=sys.stderr, flush=True)
        yield True
    else:
        from rich.console import Console

        console = Console(stderr=True)
        t0 = time.perf_counter()
        with console.status(f"[bold]{line}") as status:
            status.update(f"compiling the kernels for {what}: started")

            def tick():
                return f"compiling the kernels for {what}: {time.perf_counter() - t0:.0f} s ({remark})"

            import threading

            stop = threading.Event()

            def refresh():
                while not stop.wait(0.5):
                    status.update(tick())

            th = threading.Thread(target=refresh, daemon=True)
            th.start()
            try:
                yield True
            finally:
                stop.set()
                th.join(1.0)
        console.print(f"compiled {what} in {time.perf_counter() - t0:.1f} s", style="dim")
    for n in todo:
        mark_compiled(n, backend)


def _passes_marker() -> Path | None:
    d = _marker_dir()
    return None if d is None else d / "software-passes"


def warm_passes() -> float:
    """Compile (or load from the cache) the software backend's two passes, the kernels every method shares
    (`backends.software.band.run_bands`), for the types of every frame; seconds taken."""
    import numba

    from .backends.software.band import example_arguments, run_bands

    t0 = time.perf_counter()
    from .spans.dispatch import FillFunction

    run_bands.compile(tuple(numba.types.FunctionType(a.signature()) if isinstance(a, FillFunction) else
                            numba.typeof(a) for a in example_arguments()))
    p = _passes_marker()
    if p is not None:
        try:
            p.parent.mkdir(parents=True, exist_ok=True)
            p.touch()
        except OSError:
            pass
    return time.perf_counter() - t0


def start_warming_passes():
    """When this version's shared passes are not compiled yet and the cache can keep them, start compiling
    them in a second process (`python -m shadelab.compiling passes`) and return it (else None).

    Why: numba compiles on one thread, and the first frame's compile is two nearly equal halves that do not
    depend on each other: the shared passes, and everything else the frame needs (the setup kernels, the
    method's loop). On two cores the second process compiles the passes while this one compiles the rest,
    then this one loads them from the cache (`await_passes`)."""
    import subprocess

    from ._jit import CACHE

    p = _passes_marker()
    if CACHE.mode != "write" or p is None or p.is_file() or os.environ.get("SHADELAB_WARM_CHILD") == "1":
        return None
    if len(os.sched_getaffinity(0)) < 2 if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1) < 2:
        return None
    env = dict(os.environ, SHADELAB_WARM_CHILD="1", SHADELAB_CACHE_DIR=CACHE.root)
    try:
        return subprocess.Popen([sys.executable, "-m", "shadelab.compiling", "passes"], env=env,
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except OSError:
        return None


def await_passes(child, timeout: float = 600.0) -> bool:
    """Wait for the process `start_warming_passes` started (its kernels then load from the cache); False
    when it failed or ran out of time, in which case this process compiles them itself."""
    if child is None:
        return False
    try:
        return child.wait(timeout) == 0
    except Exception:  # noqa: BLE001  (a timeout or an interrupted wait: compile here instead)
        child.kill()
        return False


def warm_scene():
    """A small scene that exercises every path of the software pipeline: the near plane cuts the mesh
    (clipping), its triangles give short, long and partly hidden spans, it has a point and a directional
    light and a local viewer."""
    from .scene import Scene, default_scene_dict

    d = default_scene_dict()
    d["image"] = {"width": 160, "height": 120, "background": [0.1, 0.1, 0.1]}
    d["camera"].update(eye=[0.15, 0.25, 1.25], near=0.9)
    d["lights"] = [{"type": "point", "position": [-3, 4, 5]},
                   {"type": "directional", "direction": [0.3, -0.5, -1.0], "color": [0.3, 0.3, 0.4]}]
    return Scene.from_dict(d)


def compile_method(name: str) -> float:
    """Compile (or load from the cache) everything a frame of method `name` needs; seconds taken."""
    from .bench.spanbatch import SeededSpans
    from .renderer import Renderer
    from .spans.registry import METHODS, Inputs, parse_method

    t0 = time.perf_counter()
    sc = warm_scene()
    if METHODS[name].scene_params is not None:  # truth draws only an analytic primitive
        sc = sc.with_changes(mesh={"primitive": "torus"})
    with Renderer(sc) as r:
        f = r.render(name)
        r.render(name, out=f)
        r.render(name, scene=sc.with_changes(interpolation="affine", viewer="infinite"), out=f)
    if METHODS[name].inputs == Inputs.VECTORS:  # the normalization benchmark's driver (not truth's)
        import numpy as np

        b = SeededSpans("warm", np.array([1, 5, 40, 200], np.int64), 1)
        b.run(parse_method(name), True)
        b.run(parse_method(name), False)
    mark_compiled(name)
    return time.perf_counter() - t0


def _compile_in_child(names: list[str]) -> list[tuple[str, float]]:
    return [(n, compile_method(n)) for n in names]


def compile_methods(names=None, jobs: int = 1, progress: bool | None = None) -> dict[str, float]:
    """Compile every method in `names` (default: all registered) ahead of time; {name: seconds}.

    With jobs > 1 the first method is compiled here (it also compiles the kernels every method shares)
    and the others in `jobs` processes at once."""
    from .progress import Progress
    from .spans.registry import METHODS

    names = list(METHODS) if names is None else list(dict.fromkeys(names))
    out: dict[str, float] = {}
    with Progress(len(names), "compiling", progress) as bar:
        if not names:
            return out
        first, rest = names[0], names[1:]
        bar.step(first)
        out[first] = compile_method(first)
        bar.advance()
        if jobs <= 1 or len(rest) <= 1:
            for n in rest:
                bar.step(n)
                out[n] = compile_method(n)
                bar.advance()
            return out
        import concurrent.futures as cf
        import multiprocessing as mp

        groups = [rest[i::jobs] for i in range(jobs) if rest[i::jobs]]
        bar.step(", ".join(rest))
        ctx = mp.get_context("spawn")  # a fresh interpreter each: numba and its threads start clean
        with cf.ProcessPoolExecutor(len(groups), mp_context=ctx) as pool:
            for fut in cf.as_completed([pool.submit(_compile_in_child, g) for g in groups]):
                for n, s in fut.result():
                    out[n] = s
                    bar.advance()
    return out


def default_jobs() -> int:
    return max(1, min(len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1, 4))


if __name__ == "__main__":
    if sys.argv[1:] == ["passes"]:
        warm_passes()
    else:
        print("usage: python -m shadelab.compiling passes", file=sys.stderr)
        raise SystemExit(2)
