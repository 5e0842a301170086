"""`shadelab compare`: render a scene with several span methods and write a self-contained HTML report."""
from __future__ import annotations

import webbrowser
from pathlib import Path
from typing import Optional

import typer

from ..spans.registry import DEFAULT_METHODS, METHOD_LIST_HELP
from .app import command, fail


def check_png(path: Path, what: str) -> None:
    """`path` is a PNG file (the page embeds it as one); fail naming it otherwise."""
    try:
        with open(path, "rb") as f:
            head = f.read(8)
    except FileNotFoundError:
        fail(f"{what} {path}: file not found")
    except OSError as e:
        fail(f"{what} {path}: cannot read: {e.strerror or e}")
    if head != b"\x89PNG\r\n\x1a\n":
        fail(f"{what} {path}: not a PNG file (give the PNG of `shadelab bench --plot`)")


@command()
def compare(
    scene: Optional[Path] = typer.Argument(None, help="Scene JSON file (default: the built-in teapot)."),
    methods: Optional[str] = typer.Option(
        None, "--methods", "-m",
        help="Method list, e.g. 'gouraud,binary:k=2,tail=exact;phong': " + METHOD_LIST_HELP +
             ". Default: " + ", ".join(DEFAULT_METHODS) + "."),
    reference: str = typer.Option("phong", "--reference", help="Method every other is measured against."),
    output: Path = typer.Option(Path("shadelab-compare"), "-o", "--output", help="Directory to write."),
    open_page: bool = typer.Option(False, "--open", help="Open index.html in the default browser."),
    bench: Optional[Path] = typer.Option(None, "--bench", help="A bench JSON file to show as a table."),
    bench_plot: Optional[Path] = typer.Option(None, "--bench-plot", help="A bench plot PNG to embed."),
    width: Optional[int] = typer.Option(None, "--width", help="Override image.width."),
    height: Optional[int] = typer.Option(None, "--height", help="Override image.height."),
    threads: Optional[int] = typer.Option(None, "--threads", help="Threads (default: all cores)."),
    backend_check: bool = typer.Option(False, "--backend-check",
                                       help="Also render phong and gouraud with OpenGL and compare backends."),
    no_ops: bool = typer.Option(False, "--no-ops", help="Skip the operation counts."),
    animate: bool = typer.Option(False, "--animate", help="Add an animation of the methods (the light circling "
                                 "the line of sight), a plot of error over its frames and temporal columns."),
    frames: Optional[int] = typer.Option(None, "--frames", help="With --animate: number of frames (2..10000; "
                                         "default 72)."),
):
    """Compare shading methods on one scene: PNGs, error heat maps, a grid, metrics.json and index.html."""
    from ..compiling import compile_notice
    from ..errors import ShadelabError
    from ..frame import check_output_dir
    from ..mesh import load_mesh
    from ..report import compare_methods
    from ..report.html import read_bench
    from ..spans.registry import parse_method, split_methods
    from .render import load_cli_scene

    try:
        specs = list(DEFAULT_METHODS) if methods is None else split_methods(methods)
        if not specs:
            fail("--methods: no method given")
        for s in specs:
            parse_method(s)
        parse_method(reference)
        check_output_dir(output, "-o")
        if bench is not None:
            read_bench(bench)
        if bench_plot is not None:
            check_png(bench_plot, "--bench-plot")
        if frames is not None and not animate:
            fail("--frames goes with --animate")
        if animate:
            from ..animation.motion import check_params

            frames = 72 if frames is None else frames
            check_params(frames, 360.0, keys=("--frames", "--degrees", "--fps", "--motion"))
        if backend_check:
            from ..backends.opengl import available

            ok, why = available()
            if not ok:
                fail(f"--backend-check: {why}")
        sc = load_cli_scene(scene, width, height)
        mesh = load_mesh(sc.mesh, sc.normals)
        with compile_notice([parse_method(s).name for s in specs + [reference]]):
            cmp = compare_methods(sc, specs, reference=reference, threads=threads, mesh=mesh, ops=not no_ops)
        if backend_check:
            cmp.run_backend_check(mesh=mesh)
        if animate:
            from ..animation import animate as run_animation

            output.mkdir(exist_ok=True)
            cmp.add_animation(run_animation(sc, specs, frames=frames, reference=reference, threads=threads,
                                            mesh=mesh, keep_frames=False, output=output / "animation.mp4"))
        page = cmp.to_html(output, bench=bench, bench_plot=bench_plot)
    except ShadelabError as exc:
        fail(str(exc))

    for spec, m in cmp.metrics.items():
        if spec == cmp.reference:
            continue
        ang = m.get("angle_max_deg")
        t = m.get("frame_seconds")
        typer.echo(f"{spec}: max {m['level_max']:g} levels"
                   + (f", max {ang:.3f}°" if ang is not None else "")
                   + (f", {t * 1e3:.1f} ms" if t is not None else "")
                   + (f" (method {m['method_ns_per_px']:.1f} ns/px)" if m.get("method_ns_per_px") is not None else "")
                   + (f"; temporal mean {m['temporal_mean']:.3f}, p99 {m['temporal_p99']:g}, {m['pops']} pops"
                      if m.get("temporal_mean") is not None else ""))
    if cmp.backend:
        for m, r in cmp.backend.items():
            psnr = r.get("psnr_db")
            typer.echo(f"backend {m}: software vs OpenGL: PSNR {psnr:.2f} dB, max {r['level_max']} levels, "
                       f"{r['frac_over_2']:.3%} > 2, {r['frac_over_8']:.3%} > 8")
    typer.echo(f"{len(cmp.frames)} methods against {cmp.reference} -> {page}")
    if open_page and not webbrowser.open(page.resolve().as_uri()):
        typer.echo(f"shadelab: note: no browser could be opened here; open {page} yourself", err=True)
