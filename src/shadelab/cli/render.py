"""`shadelab render`, `shadelab methods`, `shadelab scene`."""
from __future__ import annotations

import json
import statistics
from pathlib import Path
from typing import Optional

import typer

from .app import command, fail


def load_cli_scene(scene_path: Optional[Path], width: Optional[int], height: Optional[int]):
    """The scene a command was given (default: the built-in one; a mesh file framed), --width/--height
    applied. Commands use `load_cli_input`, which also hands back the loaded mesh and the note."""
    return load_cli_input(scene_path, width, height)[0]


def load_cli_input(path: Optional[Path], width: Optional[int], height: Optional[int]):
    """(scene, mesh or None, note) for a command's argument: a scene file (default: the built-in scene) with
    --width/--height applied, or a mesh file (by its extension, `renderer.is_mesh_path`) framed at that
    size, its mesh loaded once (pass it on as `mesh=`) and a note for the command's line saying so."""
    from ..renderer import FRAMED_NOTE, framed_mesh, is_mesh_path
    from ..scene import default_scene, load_scene

    if path is not None and is_mesh_path(path):
        scene, mesh = framed_mesh(path, width, height)
        return scene, mesh, f"{path.name}: {FRAMED_NOTE}"
    scene = default_scene() if path is None else load_scene(path)
    if width is not None or height is not None:
        scene = scene.with_image_size(width, height)
    return scene, None, ""


def mesh_note(stats) -> str:
    """What the mesh reader changed, for the line after "N triangles": faces dropped as degenerate (zero area
    or a repeated vertex) and bad file normals replaced by smooth ones; "" when it changed nothing."""
    notes = []
    if stats.degenerate_skipped:
        n = stats.degenerate_skipped
        notes.append(f"{n} degenerate face{'s' if n != 1 else ''} skipped")
    if stats.normals_recomputed:
        n = stats.normals_recomputed
        notes.append(f"{n} bad file normal{'s' if n != 1 else ''} recomputed")
    return f" ({'; '.join(notes)})" if notes else ""


@command()
def render(
    scene: Optional[Path] = typer.Argument(None, help="Scene JSON file (default: the built-in teapot), or a mesh "
                                           "file (.obj .ply .stl .off .gltf .glb), framed automatically."),
    method: str = typer.Option("phong", "--method", "-m", help="Span method spec, e.g. binary:k=2,tail=exact."),
    output: Path = typer.Option(Path("shadelab.png"), "-o", "--output",
                                help="Image to write: .png, .jpg, .webp, .tif or .bmp (its folder must exist)."),
    width: Optional[int] = typer.Option(None, "--width", help="Override image.width."),
    height: Optional[int] = typer.Option(None, "--height", help="Override image.height."),
    threads: Optional[int] = typer.Option(None, "--threads", help="Threads (default: all cores)."),
    repeat: int = typer.Option(0, "--repeat", help="Render N more frames (warm) and report the median time."),
    stats_json: Optional[Path] = typer.Option(None, "--stats-json", help="Write the frame's stats as JSON."),
    backend: str = typer.Option("software", "--backend",
                                help="software | opengl (the OpenGL backend needs shadelab[gl] and Mesa EGL)."),
):
    """Render a scene to an image and print one summary line."""
    from ..backends import BACKENDS
    from ..compiling import compile_notice
    from ..frame import check_output_path, image_format
    from ..renderer import Renderer
    from ..spans.registry import parse_method

    if repeat < 0:
        fail(f"--repeat: must be >= 0, got {repeat}")
    if backend not in BACKENDS:
        fail(f"--backend: must be one of {', '.join(BACKENDS)}, got {backend!r}")
    # every output path is checked before anything is rendered
    check_output_path(output, "-o")
    image_format(output, "-o")
    if stats_json is not None:
        check_output_path(stats_json, "--stats-json")
        if stats_json.expanduser().resolve() == output.expanduser().resolve():
            fail(f"--stats-json {stats_json}: the same file as -o (the stats would overwrite the image)")
    spec = parse_method(method)
    sc, mesh, note = load_cli_input(scene, width, height)
    # the image and its coverage (the line counts the pixels shaded): no normal buffer is written or read
    outputs = ("color", "depth")
    with Renderer(sc, mesh=mesh, threads=threads, backend=backend) as r:
        with compile_notice([spec.name], backend) as cold:
            frame = r.render(spec, outputs=outputs)
        s = frame.stats  # the first frame's (mesh load and any compilation included)
        times, method_ns = [], []
        for _ in range(repeat):  # warm frames, drawn into the first frame's buffers (the same image)
            warm = r.render(spec, out=frame, outputs=outputs).stats
            times.append(warm.seconds.total)
            if warm.method_ns_per_px is not None:
                method_ns.append(warm.method_ns_per_px)
    frame.save(output)
    data = s.to_dict()
    line = (f"{s.method} [{s.backend}]: {s.width}x{s.height}, {s.triangles} triangles{mesh_note(s)}, "
            f"{s.pixels_shaded} pixels shaded, {s.seconds.total * 1e3:.1f} ms")
    if cold:
        line += " (including the kernels' compilation)"
    if times:
        med = statistics.median(times)
        data["repeat"] = {"frames": repeat, "frame_seconds_median": med,
                          "frames_per_second": 1.0 / med if med > 0 else None, "frame_seconds": times,
                          "method_ns_per_px_median": statistics.median(method_ns) if method_ns else None}
        line += f"; median of {repeat}: {med * 1e3:.1f} ms ({1.0 / med:.1f} fps)"
    mns = statistics.median(method_ns) if method_ns else s.method_ns_per_px
    if mns is not None:  # the method's own thread time inside the frame, beside the frame's wall time
        line += f"; method {mns:.1f} ns/px (fill + normalise + light)"
    typer.echo(f"{line} -> {output}" + (f" ({note})" if note else ""))
    if stats_json is not None:
        from ..atomic import write_atomic

        try:
            write_atomic(stats_json, lambda tmp: tmp.write_text(json.dumps(data, indent=2) + "\n"))
        except OSError as e:
            fail(f"--stats-json {stats_json}: cannot write: {e.strerror or e}")


@command()
def methods(as_json: bool = typer.Option(False, "--json", help="Print as JSON.")):
    """List every span method with its parameters, defaults, and what it does."""
    from ..spans.registry import methods_table

    rows = methods_table()
    if as_json:
        typer.echo(json.dumps(rows, indent=2))
        return
    from ..tables import console, table

    t = table("shadelab span methods")
    t.add_column("method")
    t.add_column("parameters (default)")
    t.add_column("what it does")
    for r in rows:
        params = ", ".join(f"{p['name']}={p['default']} ({p['values_text']})" for p in r["params"]) or "-"
        t.add_row(r["name"], params, r["summary"])
    console().print(t)


@command("scene")
def scene_cmd(
    default: bool = typer.Option(False, "--default", help="Print the built-in default scene as JSON."),
    check: Optional[Path] = typer.Argument(None, help="Validate a scene file and print it normalised."),
):
    """Print the default scene (a starting point for your own), or validate a scene file."""
    from ..scene import default_scene_dict, load_scene

    if default and check is not None:
        fail("scene: give either --default or a scene file, not both")
    if default:
        typer.echo(json.dumps(default_scene_dict(), indent=2))
    elif check is not None:
        typer.echo(json.dumps(load_scene(check).to_dict(), indent=2))
    else:
        fail("scene: give --default or a scene file to check")
