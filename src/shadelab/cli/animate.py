"""`shadelab animate`: a turntable of several methods side by side, encoded as MP4, WebP or GIF, with
each method's temporal error against phong (or `--reference truth`)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from ..animation.driver import ANIMATE_METHODS
from ..spans.registry import METHOD_LIST_HELP
from .app import command, fail


@command()
def animate(
    scene: Optional[Path] = typer.Argument(None, help="Scene JSON file (default: the built-in teapot), or a mesh "
                                           "file (.obj .ply .stl .off .gltf .glb), framed automatically."),
    methods: str = typer.Option(",".join(ANIMATE_METHODS), "--methods", "-m",
                                help="Method list: " + METHOD_LIST_HELP + "."),
    frames: int = typer.Option(72, "--frames", help="Number of frames (2..10000)."),
    motion: str = typer.Option("light", "--motion", help="camera (turns about the mesh's bounding-box centre) | object (turns about its "
                               "up axis) | light (circles the line of sight; camera and object still)."),
    degrees: float = typer.Option(360.0, "--degrees", help="Angle of the whole motion (non-zero; negative "
                                  "turns the other way)."),
    fps: float = typer.Option(24.0, "--fps", help="Frames per second of the file."),
    width: Optional[int] = typer.Option(None, "--width", help="Override image.width (of each tile)."),
    height: Optional[int] = typer.Option(None, "--height", help="Override image.height (of each tile)."),
    error: bool = typer.Option(False, "--error", help="Add a row of error heat maps against the reference."),
    reference: str = typer.Option("phong", "--reference", help="Method every other is measured against: phong, "
                                  "or truth (the analytic surface of a sphere or torus scene)."),
    output: Path = typer.Option(Path("shadelab.mp4"), "-o", "--output",
                                help="Animation to write: .mp4, .webp or .gif (its folder must exist)."),
    metrics_json: Optional[Path] = typer.Option(None, "--metrics-json",
                                                help="Write the settings and every method's metrics as JSON."),
    threads: Optional[int] = typer.Option(None, "--threads", help="Threads (default: all cores)."),
):
    """Render a turntable of several methods side by side and measure their temporal error."""
    from ..animation import animate as run
    from ..animation.encode import animation_format
    from ..animation.motion import check_params
    from ..frame import check_output_path
    from ..spans.registry import parse_method, split_methods
    from .render import load_cli_input

    # every argument and output path is checked before anything is rendered
    check_params(frames, degrees, fps, motion, keys=("--frames", "--degrees", "--fps", "--motion"))
    animation_format(output)
    check_output_path(output, "-o")
    if metrics_json is not None:
        check_output_path(metrics_json, "--metrics-json")
    specs = split_methods(methods)
    if not specs:
        fail("--methods: no method given")
    for s in specs:
        parse_method(s)
    parse_method(reference)
    sc, mesh, note = load_cli_input(scene, width, height)
    anim = run(sc, specs, frames=frames, motion=motion, degrees=degrees, fps=fps, error=error, threads=threads,
               mesh=mesh, keep_frames=False, output=output, reference=reference)

    for line in anim.notes:  # not `note`: that is the mesh file's note, for the last line
        typer.echo(f"note: {line}", err=True)
    for spec, m in anim.metrics.items():
        if spec == anim.reference:
            continue
        peak = max(m["max_levels_per_frame"])
        line = f"{spec}: max {peak} levels in a frame"
        if m["temporal_mean"] is not None:
            line += (f"; temporal error vs {anim.reference}: mean {m['temporal_mean']:.3f}, "
                     f"p99 {m['temporal_p99']:g}, max {m['temporal_max']} levels, {m['pops']} pops")
        typer.echo(line)
    sec = anim.seconds
    typer.echo(f"{anim.n_frames} frames x {len(anim.methods)} methods, {anim.size[0]}x{anim.size[1]}, "
               f"{anim.motion} motion over {anim.degrees:g}°, {sec['total']:.1f} s "
               f"({sec['frames_per_second']:.1f} frames/s) -> {anim.path}" + (f" ({note})" if note else ""))
    if metrics_json is not None:
        try:
            metrics_json.write_text(json.dumps(anim.to_json(), indent=1) + "\n")
        except OSError as e:
            fail(f"--metrics-json {metrics_json}: cannot write: {e.strerror or e}")
