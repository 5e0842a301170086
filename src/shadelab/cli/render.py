"""`shadelab render`, `shadelab methods`, `shadelab scene`."""
from __future__ import annotations

import json
import statistics
import time
from pathlib import Path
from typing import Optional

import typer

from .. import _jit
from . import app, fail


def _load(scene_path: Optional[Path], width: Optional[int], height: Optional[int]):
    from ..scene import default_scene, load_scene

    scene = default_scene() if scene_path is None else load_scene(scene_path)
    if width is not None or height is not None:
        scene = scene.with_image_size(width, height)
    return scene


@app.command()
def render(
    scene: Optional[Path] = typer.Argument(None, help="Scene JSON file (default: the built-in teapot)."),
    method: str = typer.Option("phong", "--method", "-m", help="Span method spec, e.g. binary:k=2,tail=exact."),
    output: Path = typer.Option(Path("shadelab.png"), "-o", "--output", help="PNG to write."),
    width: Optional[int] = typer.Option(None, "--width", help="Override image.width."),
    height: Optional[int] = typer.Option(None, "--height", help="Override image.height."),
    threads: Optional[int] = typer.Option(None, "--threads", help="Threads (default: all cores)."),
    repeat: int = typer.Option(0, "--repeat", help="Render N more frames (warm) and report the median time."),
    stats_json: Optional[Path] = typer.Option(None, "--stats-json", help="Write the frame's stats as JSON."),
    backend: str = typer.Option("software", "--backend", help="software | opengl (needs shadelab[gl])."),
):
    """Render a scene to a PNG and print one summary line."""
    from ..mesh import load_mesh
    from ..renderer import render as render_frame
    from ..spans.registry import parse_method

    if repeat < 0:
        fail(f"--repeat: must be >= 0, got {repeat}")
    if backend not in ("software", "opengl"):
        fail(f"--backend: must be software or opengl, got {backend!r}")
    spec = parse_method(method)
    sc = _load(scene, width, height)
    t0 = time.perf_counter()
    mesh = load_mesh(sc.mesh, sc.normals)
    t_load = time.perf_counter() - t0
    cold = backend == "software" and not _jit.kernels_cached()
    if cold:
        typer.echo("first run of this shadelab version: compiling the kernels (1-2 minutes on 2 cores; "
                   "cached afterwards)", err=True)
    if backend == "opengl":
        from ..gl import GLRenderer

        gl = GLRenderer(sc, mesh=mesh, threads=threads)
        frame = gl.render(str(spec))
        times = gl.time_frames(str(spec), repeat) if repeat else []
    else:
        frame = render_frame(sc, spec, threads=threads, mesh=mesh)
        times = [render_frame(sc, spec, threads=threads, mesh=mesh).stats["seconds"]["total"]
                 for _ in range(repeat)]
    frame.stats["seconds"]["load"] = t_load
    if times:
        med = statistics.median(times)
        frame.stats["repeat"] = repeat
        frame.stats["frame_seconds_median"] = med
        frame.stats["frames_per_second"] = 1.0 / med if med > 0 else float("inf")
    frame.save(output)
    s = frame.stats
    line = (f"{s['method']} [{backend}]: {frame.width}x{frame.height}, {s.get('triangles', '?')} triangles, "
            f"{s.get('pixels_shaded', int(frame.mask.sum()))} pixels shaded, "
            f"{s['seconds']['total'] * 1e3:.1f} ms")
    if cold:
        line += " (including the kernels' compilation)"
    if times:
        line += f"; median of {repeat}: {s['frame_seconds_median'] * 1e3:.1f} ms ({s['frames_per_second']:.1f} fps)"
    typer.echo(f"{line} -> {output}")
    if stats_json is not None:
        stats_json.parent.mkdir(parents=True, exist_ok=True)
        stats_json.write_text(json.dumps(s, indent=2) + "\n")


@app.command()
def methods(as_json: bool = typer.Option(False, "--json", help="Print as JSON.")):
    """List every span method with its parameters, defaults, and what it does."""
    from ..spans.registry import METHODS

    rows = [{"name": m.name, "summary": m.summary,
             "params": [{"name": p.name, "default": p.default,
                         "values": list(p.choices) if p.choices else f"{p.lo}..{p.hi}", "help": p.help}
                        for p in m.params]} for m in METHODS.values()]
    if as_json:
        typer.echo(json.dumps(rows, indent=2))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title="shadelab span methods")
    table.add_column("method", style="bold")
    table.add_column("parameters (default)")
    table.add_column("what it does")
    for r in rows:
        params = ", ".join(f"{p['name']}={p['default']} ({p['values']})" for p in r["params"]) or "-"
        table.add_row(r["name"], params, r["summary"])
    Console().print(table)


@app.command("scene")
def scene_cmd(
    default: bool = typer.Option(False, "--default", help="Print the built-in default scene as JSON."),
    check: Optional[Path] = typer.Argument(None, help="Validate a scene file and print it normalised."),
):
    """Print the default scene (a starting point for your own), or validate a scene file."""
    from ..scene import default_scene_dict, load_scene

    if default:
        typer.echo(json.dumps(default_scene_dict(), indent=2))
    elif check is not None:
        typer.echo(json.dumps(load_scene(check).to_dict(), indent=2))
    else:
        fail("scene: give --default or a scene file to check")
