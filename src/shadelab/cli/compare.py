"""`shadelab compare`: render a scene with several span methods and write a self-contained HTML report."""
from __future__ import annotations

import webbrowser
from pathlib import Path
from typing import Optional

import typer

from . import app, fail


@app.command()
def compare(
    scene: Optional[Path] = typer.Argument(None, help="Scene JSON file (default: the built-in teapot)."),
    methods: Optional[str] = typer.Option(
        None, "--methods", "-m",
        help="Comma-separated method specs, e.g. 'gouraud,binary:k=2,tail=exact,phong' (a ',' starts a new "
             "method only before a method name). Default: gouraud, phong, slerp, binary:k=2, "
             "binary:k=2,tail=exact, equal-angle (those registered)."),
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
):
    """Compare shading methods on one scene: PNGs, error heat maps, a grid, metrics.json and index.html."""
    from ..errors import ShadelabError
    from ..mesh import load_mesh
    from ..report.comparison import available_defaults, compare_methods, split_methods
    from ..spans.registry import parse_method
    from .render import _load

    try:
        if methods is None:
            specs, skipped = available_defaults()
            for s in skipped:
                typer.echo(f"shadelab: note: skipping {s} (not registered in this build)", err=True)
        else:
            specs = split_methods(methods)
            if not specs:
                fail("--methods: no method given")
        for s in specs:
            parse_method(s)
        parse_method(reference)
        if bench is not None and not bench.is_file():
            fail(f"--bench: {bench}: file not found")
        if bench_plot is not None and not bench_plot.is_file():
            fail(f"--bench-plot: {bench_plot}: file not found")
        if backend_check:
            try:
                from ..gl import available
            except ImportError as exc:
                fail(f"--backend-check: shadelab.gl is not installed ({exc})")
            ok, why = available()
            if not ok:
                fail(f"--backend-check: OpenGL unavailable: {why}")
        sc = _load(scene, width, height)
        mesh = load_mesh(sc.mesh, sc.normals)
        cmp = compare_methods(sc, specs, reference=reference, threads=threads, mesh=mesh, ops=not no_ops)
        if methods is None and available_defaults()[1]:
            cmp.notes.insert(0, "skipped (not registered in this build): " + ", ".join(available_defaults()[1]))
        if backend_check:
            cmp.run_backend_check(mesh=mesh)
        page = cmp.to_html(output, bench=bench, bench_plot=bench_plot)
    except ShadelabError as exc:
        fail(str(exc).splitlines()[0] if str(exc) else type(exc).__name__)

    for spec, m in cmp.metrics.items():
        if spec == cmp.reference:
            continue
        ang = m.get("angle_max_deg")
        t = m.get("frame_seconds")
        typer.echo(f"{spec}: max {m['level_max']:g} levels"
                   + (f", max {ang:.3f}°" if ang is not None else "")
                   + (f", {t * 1e3:.1f} ms" if t is not None else ""))
    if cmp.backend:
        for m, r in cmp.backend.items():
            psnr = r.get("psnr_db")
            typer.echo(f"backend {m}: software vs OpenGL: PSNR {psnr:.2f} dB, max {r['max_diff']} levels, "
                       f"{r['frac_over_2']:.3%} > 2, {r['frac_over_8']:.3%} > 8")
    if cmp.ops_note and cmp.ops_note.startswith("operation counts omitted"):
        typer.echo(f"shadelab: note: {cmp.ops_note}", err=True)
    typer.echo(f"{len(cmp.frames)} methods against {cmp.reference} -> {page}")
    if open_page:
        webbrowser.open(page.resolve().as_uri())
