"""Write a comparison's files and its one self-contained page (`index.html`).

The page is a Jinja2 template (`report/templates/compare.html.j2`, as the sweep's report is) with autoescape
on, so every string that comes from a scene file, a mesh path, a method spec or a bench file is escaped. It
embeds every image as a base64 data URI (the PNGs are also written beside it), uses inline CSS and a few
lines of inline JS (table sort), and loads nothing from the network.
"""
from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from markupsafe import Markup, escape

from ..errors import ShadelabError


def esc(x: Any) -> str:
    return html.escape(str(x), quote=True)


def data_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _png_bytes(img) -> bytes:
    import io

    buf = io.BytesIO()
    img.save(buf, format="PNG", optimize=True)
    return buf.getvalue()


def scene_summary(scene, ref_frame=None) -> dict:
    """A JSON-able description of the scene (file, mesh, size, lights) for metrics.json and the page."""
    out: dict[str, Any] = {}
    if scene is not None:
        src = getattr(scene, "source", None)
        out["source"] = str(src) if src is not None else None
        m = scene.mesh
        out["mesh"] = str(m.path) if getattr(m, "path", None) is not None else f"primitive:{m.primitive}"
        out["width"], out["height"] = scene.image.width, scene.image.height
        out["lights"] = len(scene.lights)
        out["viewer"] = scene.viewer
        out["interpolation"] = scene.interpolation
        out["normals"] = scene.normals
    if ref_frame is not None:
        out.setdefault("width", ref_frame.width)
        out.setdefault("height", ref_frame.height)
        st = ref_frame.stats
        if st is not None:
            out.update(triangles=st.triangles, triangles_drawn=st.triangles_drawn, pixels_shaded=st.pixels_shaded,
                       threads=st.threads)
    return out


# --------------------------------------------------------------------------- files


def write_report(cmp, directory: Path, bench=None, bench_plot=None) -> Path:
    """Write <method>.png, <method>-error.png, <method>-angle.png, grid.png, backend-*-error.png,
    metrics.json and index.html into `directory`; return index.html's path."""
    from PIL import Image

    from ..metrics import level_map
    from .heatmap import HeatScale, heatmap_png

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    names = cmp.file_names()
    ref = cmp.frames[cmp.reference]
    angles = {s: cmp.angle_map(s) for s in cmp.frames}
    tops = [float(np.nanmax(a)) for a in angles.values() if a is not None and np.isfinite(a).any()]
    angle_scale = HeatScale.log_degrees(max(tops, default=1.0))  # one scale for every method's map
    images: dict[str, dict[str, bytes]] = {}
    for spec, fr in cmp.frames.items():
        stem = names[spec]
        imgs: dict[str, bytes] = {}
        imgs["frame"] = _png_bytes(Image.fromarray(fr.rgb8()))
        outside = ~(fr.mask | ref.mask)
        err = cmp.error_map(spec)
        emax = float(err.max()) if err.size else 0.0
        imgs["error"] = heatmap_png(err, f"{spec}: colour error vs {cmp.reference} (max {emax:g} levels)",
                                    "8-bit levels (max over R, G, B)", outside=outside)
        ang = angles[spec]
        if ang is not None:
            fin = ang[np.isfinite(ang)]
            amax = float(fin.max()) if fin.size else 0.0
            imgs["angle"] = heatmap_png(ang, f"{spec}: normal angle error (max {amax:.3f}°)",
                                        "degrees (logarithmic)", scale=angle_scale)
        for kind, data in imgs.items():
            suffix = "" if kind == "frame" else f"-{kind}"
            (directory / f"{stem}{suffix}.png").write_bytes(data)
        images[spec] = imgs

    grid = cmp.grid_image()
    grid_png = _png_bytes(grid.image)
    (directory / "grid.png").write_bytes(grid_png)

    backend_imgs: dict[str, bytes] = {}
    if cmp.backend:
        for m in cmp.backend:
            sw, gl = cmp.backend_frames.get(f"software:{m}"), cmp.backend_frames.get(m)
            if sw is None or gl is None:
                continue
            d = level_map(sw, gl).astype(np.float32)
            png = heatmap_png(d, f"{m}: software vs OpenGL (max {int(d.max())} levels)",
                              "8-bit levels (max over R, G, B)", outside=~(sw.mask | gl.mask))
            stem = "backend-" + _stem(m)
            (directory / f"{stem}-error.png").write_bytes(png)
            backend_imgs[m] = png

    data = cmp.to_json()
    data["files"] = {s: {"frame": f"{names[s]}.png", "error": f"{names[s]}-error.png",
                         **({"angle": f"{names[s]}-angle.png"} if "angle" in images[s] else {})}
                     for s in cmp.frames}
    data["grid"] = {"file": "grid.png", "crop_windows": {s: list(b) for s, b in grid.boxes.items()},
                    "worst_pixels": {s: list(w) for s, w in grid.worst.items()}, "crop_zoom": grid.crop_scale,
                    "tile_scale": grid.tile_scale, "window_error_levels_sum": grid.window_error}
    data["angle_scale"] = {"log": True, "vmin_deg": angle_scale.vmin, "vmax_deg": angle_scale.vmax}
    anim_files = _animation_files(cmp.animation, directory) if cmp.animation is not None else None
    if anim_files is not None:
        data["animation"].update(file=anim_files["file"], plot=anim_files["plot"])
    (directory / "metrics.json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")

    bench_data = None if bench is None else read_bench(bench)
    plot_png = None
    if bench_plot is not None:
        try:
            plot_png = Path(bench_plot).read_bytes()
        except OSError as exc:
            raise ShadelabError(f"--bench-plot: cannot read {bench_plot}: {exc}") from None
        if not plot_png.startswith(b"\x89PNG"):
            raise ShadelabError(f"--bench-plot: {bench_plot} is not a PNG file")

    page = render_page(cmp, data, images, grid_png, grid, backend_imgs, bench_data,
                       Path(bench).name if bench is not None else None, plot_png, anim_files, angle_scale)
    out = directory / "index.html"
    out.write_text(page, encoding="utf-8")
    written = [f for fs in data["files"].values() for f in fs.values()]
    written += ["grid.png", "metrics.json", "index.html"] + [f"backend-{_stem(m)}-error.png" for m in backend_imgs]
    if anim_files is not None:
        written += [anim_files["file"], anim_files["plot"]]
    update_manifest(directory, written)
    return out


#: The list of files a report wrote into its folder, with their SHA-256 (`update_manifest`).
MANIFEST = "manifest.json"


def _sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def update_manifest(directory: Path, written: list[str]) -> list[str]:
    """Record the files this report wrote in `directory/manifest.json`, and remove those an earlier report
    there wrote that this one did not (a run with other methods leaves no stale PNGs). A file is removed only
    when the old manifest names it, it is a plain file directly in `directory`, and its bytes are still the
    ones recorded: nothing the report did not write, or that was changed since, is touched. Returns the
    names removed."""
    directory = Path(directory)
    names = sorted(set(written))
    old: dict = {}
    try:
        rec = json.loads((directory / MANIFEST).read_text(encoding="utf-8"))
        if isinstance(rec, dict) and isinstance(rec.get("files"), dict):
            old = rec["files"]
    except (OSError, ValueError):
        pass
    removed = []
    for name, digest in old.items():
        if not isinstance(name, str) or name in names or name == MANIFEST or Path(name).name != name \
                or name in ("", ".", ".."):
            continue
        p = directory / name
        try:
            if p.is_file() and not p.is_symlink() and _sha256(p) == digest:
                p.unlink()
                removed.append(name)
        except OSError:
            pass
    files = {n: _sha256(directory / n) for n in names if (directory / n).is_file()}
    (directory / MANIFEST).write_text(json.dumps({"written_by": "shadelab compare", "files": files}, indent=1)
                                      + "\n", encoding="utf-8")
    return removed


# --------------------------------------------------------------------------- the page

CSS = """
:root { --ink:#1d232b; --muted:#5f6b78; --line:#e2e6eb; --soft:#f4f6f8; --accent:#b4451f; }
* { box-sizing: border-box; }
body { margin:0; background:#fff; color:var(--ink); font:15px/1.55 -apple-system, "Segoe UI", Roboto,
       "Helvetica Neue", Arial, "DejaVu Sans", sans-serif; }
main { max-width:1240px; margin:0 auto; padding:28px 28px 60px; }
header { border-bottom:1px solid var(--line); margin-bottom:22px; padding-bottom:14px; }
h1 { font-size:26px; margin:0 0 4px; letter-spacing:-0.01em; }
h2 { font-size:19px; margin:34px 0 10px; padding-top:6px; border-top:1px solid var(--line); }
h3 { font-size:15px; margin:18px 0 8px; }
.meta { color:var(--muted); font-size:13.5px; }
.meta code, td code, p code, li code { background:var(--soft); padding:1px 5px; border-radius:4px;
       font:12.5px/1.4 ui-monospace, SFMono-Regular, Menlo, Consolas, "DejaVu Sans Mono", monospace; }
.notes { background:#fff8e6; border:1px solid #f1dfae; border-radius:6px; padding:8px 14px; font-size:14px; }
figure { margin:14px 0; }
figure img { display:block; max-width:100%; height:auto; border-radius:4px; }
figcaption { color:var(--muted); font-size:13px; margin-top:6px; }
.pix { image-rendering: pixelated; }
video.anim { display:block; max-width:100%; height:auto; border-radius:4px; background:#000; }
.maps { display:grid; grid-template-columns:repeat(auto-fill, minmax(360px, 1fr)); gap:10px 22px; }
.maps figure { margin:6px 0; background:var(--soft); border-radius:6px; padding:8px; }
.scroll { overflow-x:auto; }
table { border-collapse:collapse; font-size:13px; min-width:100%; }
th, td { padding:5px 6px; border-bottom:1px solid var(--line); text-align:right; white-space:nowrap; }
th { white-space:normal; vertical-align:bottom; }  /* headers wrap at their spaces: tables fit at 1280 px */
th:first-child, td:first-child { text-align:left; }
td:first-child { white-space:normal; min-width:9em; }
td:first-child code { overflow-wrap:anywhere; }  /* a long spec breaks rather than widens the table */
thead th { background:var(--soft); font-weight:600; position:sticky; top:0; }
table.sortable th { cursor:pointer; user-select:none; }
table.sortable th:hover { background:#e9edf1; }
th.asc::after { content:" \\25B2"; font-size:10px; } th.desc::after { content:" \\25BC"; font-size:10px; }
tr.ref td { background:#fbf3ef; }
tbody tr:hover td { background:#f7f9fb; }
.num-bad { color:var(--accent); font-weight:600; }
p.explain { max-width:900px; }
footer { margin-top:40px; color:var(--muted); font-size:12.5px; border-top:1px solid var(--line); padding-top:10px; }
pre { background:var(--soft); padding:10px; border-radius:6px; overflow-x:auto; font-size:12px; }
"""

JS = """
document.querySelectorAll('table.sortable').forEach(function (t) {
  var ths = t.tHead.rows[0].cells;
  Array.prototype.forEach.call(ths, function (th, i) {
    th.title = 'sort';
    th.addEventListener('click', function () {
      var asc = !th.classList.contains('asc');
      Array.prototype.forEach.call(ths, function (h) { h.classList.remove('asc', 'desc'); });
      th.classList.add(asc ? 'asc' : 'desc');
      var body = t.tBodies[0], rows = Array.prototype.slice.call(body.rows);
      rows.sort(function (a, b) {
        var x = a.cells[i].getAttribute('data-v'), y = b.cells[i].getAttribute('data-v');
        if (x === '' && y === '') return 0; if (x === '') return 1; if (y === '') return -1;
        var nx = parseFloat(x), ny = parseFloat(y), c;
        if (!isNaN(nx) && !isNaN(ny) && String(nx) !== 'NaN') c = nx - ny; else c = x.localeCompare(y);
        return asc ? c : -c;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
"""

# (metrics key, header, format, unit/tooltip)
COLUMNS = [
    ("angle_max_deg", "angle max °", "{:.3f}", "largest angle between the method's and the reference's unit normal"),
    ("angle_mean_deg", "angle mean °", "{:.4f}", "mean normal angle error over covered pixels"),
    ("angle_p99_deg", "angle p99 °", "{:.3f}", "99th percentile of the normal angle error"),
    ("level_max", "level max", "{:g}", "largest colour error in 8-bit levels (pixels covered in both)"),
    ("level_mean", "level mean", "{:.4f}", "mean colour error in 8-bit levels over covered pixels and channels"),
    ("psnr_db", "PSNR dB", "{:.2f}", "8-bit PSNR against the reference (∞: identical)"),
    ("frac_over_1", "> 1 level", "{:.3%}", "fraction of pixels off by more than one 8-bit level"),
    ("coverage_mismatch", "coverage Δ", "{:d}", "pixels covered in one frame but not the other"),
    ("pixels", "pixels", "{:d}", "pixels compared"),
]

#: The animation's columns (shown when `compare --animate` measured them).
TEMPORAL_COLUMNS = [
    ("temporal_mean", "temporal mean", "{:.4f}", "mean |D_m - D_ref| over covered pixels and frames, levels"),
    ("temporal_p99", "temporal p99", "{:g}", "99th percentile of |D_m - D_ref|, levels"),
    ("pops", "pops", "{:d}", "pixel-frames whose |D_m - D_ref| exceeds 8 levels"),
]


def _cell(v, fmt: str) -> dict:
    """A table cell for the template: its sort value `v` and its text (— for none, ∞ for infinity)."""
    cell = {"none": v is None, "inf": isinstance(v, float) and math.isinf(v), "code": False, "v": v, "text": ""}
    if not (cell["none"] or cell["inf"]):
        try:
            cell["text"] = fmt.format(int(v) if "d}" in fmt else v)
        except (ValueError, TypeError):
            cell["text"] = str(v)
    return cell


def _metrics_table(cmp) -> dict:
    """The metrics table: its columns ({header, tip}) and one row per method."""
    has_ops = any("ops_per_pixel" in m for m in cmp.metrics.values())
    temporal = [c for c in TEMPORAL_COLUMNS if any(m.get(c[0]) is not None for m in cmp.metrics.values())]
    columns = [{"header": h, "tip": tip} for _, h, _, tip in COLUMNS + temporal]
    columns.append({"header": "frame ms", "tip": "frame time of this run (stats seconds total)"})
    columns.append({"header": "method ns/px", "tip": "the method's own thread time inside the frame (fill + "
                    "normalise + light) per shaded pixel, measured in the band kernel"})
    if has_ops:
        columns += [{"header": "ops/px N", "tip": "operations per pixel, normal only"},
                    {"header": "ops/px NLV", "tip": "operations per pixel, normal + light + view vectors"}]
    rows = []
    for spec, m in cmp.metrics.items():
        psnr = m.get("psnr_db")
        if psnr is None and m.get("level_max") == 0:
            psnr = math.inf
        cells = [_cell(psnr if key == "psnr_db" else m.get(key), fmt) for key, _, fmt, _ in COLUMNS]
        cells += [_cell(m.get(key), fmt) for key, _, fmt, _ in temporal]
        t = m.get("frame_seconds")
        cells.append(_cell(None if t is None else t * 1e3, "{:.2f}"))
        cells.append(_cell(m.get("method_ns_per_px"), "{:.1f}"))
        if has_ops:
            ops = m.get("ops_per_pixel") or {}
            cells += [_cell((ops.get(vec) or {}).get("total"), "{:.1f}") for vec in ("N", "NLV")]
        rows.append({"spec": spec, "spec_html": Markup(escape(spec).replace(",", Markup(",<wbr>"))),
                     "reference": spec == cmp.reference, "cells": cells})
    return {"columns": columns, "rows": rows}


def _tail_figures(cmp) -> list[dict]:
    """The binary methods of this run with a tail rule, and their measured errors, for the tail paragraph."""
    from ..spans.registry import parse_method

    out = []
    for spec, m in cmp.metrics.items():
        try:
            p = parse_method(m.get("canonical") or spec)
        except Exception:
            continue
        if p.name != "binary" or "tail" not in p.params:
            continue
        parts = []
        if m.get("angle_max_deg") is not None:
            parts.append(f"{m['angle_max_deg']:.3f}° largest normal error")
        if m.get("level_max") is not None:
            parts.append(f"{m['level_max']:g} levels largest colour error")
        if m.get("level_mean") is not None:
            parts.append(f"{m['level_mean']:.4f} levels on average")
        if parts:
            out.append({"spec": spec, "tail": p.params["tail"], "figures": ", ".join(parts)})
    return out


def read_bench(path) -> dict:
    """A `shadelab bench --json` report from `path` (ShadelabError naming the file when it is not one)."""
    from ..bench import SCHEMA

    try:
        data = json.loads(Path(path).read_text(encoding="utf-8-sig"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ShadelabError(f"--bench: cannot read {path}: {exc}") from None
    if not isinstance(data, dict) or data.get("schema") != SCHEMA or not isinstance(data.get("suites"), dict):
        raise ShadelabError(f"--bench: {path} is not a shadelab bench report (the JSON of "
                            f"`shadelab bench --json`, schema {SCHEMA})")
    return data


#: The columns of a bench case shown in the page's tables: (key in the case, header, format).
_BENCH_COLUMNS = (("group", "group", "{}"), ("label", "case", "{}"), ("median", "median", "{:.4g}"),
                  ("min", "min", "{:.4g}"), ("max", "max", "{:.4g}"), ("ratio", "ratio", "{:.3f}"),
                  ("ratio_to", "ratio to", "{}"), ("fps", "fps", "{:.1f}"))
_MACHINE_KEYS = ("cpu_model", "cores", "numba_threads", "threading_layer", "numba_version", "numpy_version", "date")


def _bench(bench_data, bench_name, plot_png) -> dict:
    """The benchmark section: the file's name, the plot, the machine and one table of cases per suite."""
    out = {"name": bench_name, "plot_uri": data_uri(plot_png) if plot_png is not None else None,
           "machine": None, "suites": [], "head": [h for _, h, _ in _BENCH_COLUMNS]}
    if bench_data is not None:
        m = bench_data.get("machine") or {}
        out["machine"] = [(k, m[k]) for k in _MACHINE_KEYS if k in m]
        for name, suite in bench_data["suites"].items():
            cases = suite.get("cases", [])
            out["suites"].append({
                "name": name, "unit": suite.get("unit", ""), "note": suite.get("note"),
                "skipped": suite.get("skipped") if suite.get("skipped") and not cases else None,
                "rows": [[_cell(c.get(k), fmt) for k, _, fmt in _BENCH_COLUMNS] for c in cases]})
    return out


def _backend(cmp, backend_imgs: dict) -> dict:
    """The software-against-OpenGL section: one row per method, and the difference maps."""
    device, rows = "", []
    for m, r in cmp.backend.items():
        device = r.get("device", device)
        rows.append([{**_cell(m, "{}"), "code": True}, _cell(r.get("psnr_db"), "{:.2f}"),
                     _cell(r.get("level_max"), "{:d}"), _cell(r.get("frac_over_2"), "{:.3%}"),
                     _cell(r.get("frac_over_8"), "{:.3%}")])
    return {"device": device, "rows": rows,
            "figures": [{"method": m, "stem": _stem(m), "uri": data_uri(png)} for m, png in backend_imgs.items()]}


def _animation(cmp, files: dict) -> dict:
    a = cmp.animation
    return {"frames": a.n_frames, "motion": a.motion, "degrees": f"{a.degrees:g}", "fps": f"{a.fps:g}",
            "file": files["file"], "plot": files["plot"], "reference": a.reference,
            "temporal": any(m.get("temporal_mean") is not None for m in a.metrics.values()),
            "notes": " ".join(a.notes), "video_uri": video_uri(files["mp4"]), "plot_uri": data_uri(files["plot_png"])}


def _stem(m: str) -> str:
    from .names import safe_name

    return safe_name(m)


def _animation_files(anim, directory: Path) -> dict:
    """Write the animation (animation.mp4, unless it was rendered there) and its error-over-frames plot
    (frames.png) into `directory`; their bytes and names for the page."""
    from .frameplot import error_over_frames_png

    video = directory / "animation.mp4"
    if anim.path is None or Path(anim.path).resolve() != video.resolve():
        anim.save(video)
    plot = error_over_frames_png(anim)
    (directory / "frames.png").write_bytes(plot)
    return {"file": video.name, "plot": "frames.png", "mp4": video.read_bytes(), "plot_png": plot}


#: The compare page's template (report/templates/), filled by `render_page` with autoescape on.
TEMPLATE = "compare.html.j2"


def render_page(cmp, data, images, grid_png, grid, backend_imgs, bench_data, bench_name, plot_png,
                anim_files=None, angle_scale=None) -> str:
    """index.html: the template filled with this comparison's values (every one escaped by Jinja2)."""
    import jinja2

    sc = data.get("scene", {})
    src = sc.get("source") or "built-in default scene"
    ts = grid.tile_scale
    shown = (f"enlarged {ts:g}× (nearest-neighbour)" if ts > 1 else
             f"shrunk to {ts:.0%}; full-size PNGs sit beside this page" if ts < 1 else "at full size")
    windows = [{"spec": s, "x0": x0, "y0": y0, "x1": x1, "y1": y1, "x": grid.worst[s][0], "y": grid.worst[s][1],
                "error": f"{grid.worst[s][2]:g}" if grid.worst[s][2] > 0 else None}
               for s, (x0, y0, x1, y1) in grid.boxes.items()]
    maps = [{"spec": spec, "error_uri": data_uri(imgs["error"]),
             "angle_uri": data_uri(imgs["angle"]) if "angle" in imgs else None}
            for spec, imgs in images.items() if spec != cmp.reference]
    ops_note = cmp.ops_note or ""
    env = jinja2.Environment(loader=jinja2.PackageLoader("shadelab.report", "templates"), autoescape=True,
                             undefined=jinja2.StrictUndefined, keep_trailing_newline=False)
    return env.get_template(TEMPLATE).render(
        title=f"shadelab compare — {Path(src).name if sc.get('source') else 'default scene'}",
        scene={"source": src, **{k: sc.get(k, "?") for k in ("mesh", "width", "height", "triangles", "lights",
                                                               "viewer", "interpolation")}},
        reference=cmp.reference, now=_dt.datetime.now().strftime("%Y-%m-%d %H:%M"), notes=list(cmp.notes),
        grid={"uri": data_uri(grid_png), "shown": shown, "crop_scale": grid.crop_scale, "windows": windows},
        animation=_animation(cmp, anim_files) if anim_files is not None else None,
        ops_note=ops_note[:1].upper() + ops_note[1:], metrics=_metrics_table(cmp), tails=_tail_figures(cmp),
        maps=maps, angle_scale={"vmin": f"{angle_scale.vmin:g}", "vmax": f"{angle_scale.vmax:g}"} if angle_scale
        else None,
        backend=_backend(cmp, backend_imgs) if cmp.backend else None,
        bench=_bench(bench_data, bench_name, plot_png) if bench_data is not None or plot_png is not None else None,
        files=["grid.png", "metrics.json"] + [v["frame"] for v in data["files"].values()], css=CSS, js=JS)


def notebook_html(cmp) -> str:
    """Jupyter view of a Comparison: the grid and a compact metrics table (no script)."""
    grid = cmp.grid_image()
    rows = []
    for spec, m in cmp.metrics.items():
        def f(k, fmt):
            v = m.get(k)
            return "—" if v is None else (("∞" if isinstance(v, float) and math.isinf(v) else fmt.format(v)))
        t = m.get("frame_seconds")
        rows.append(f"<tr><td><code>{esc(spec)}</code></td><td>{esc(f('angle_max_deg', '{:.3f}'))}</td>"
                    f"<td>{esc(f('level_max', '{:.2f}'))}</td><td>{esc(f('psnr_db', '{:.2f}'))}</td>"
                    f"<td>{'—' if t is None else f'{t * 1e3:.1f}'}</td></tr>")
    return (f'<div><img src="{data_uri(_png_bytes(grid.image))}" style="max-width:100%">'
            f"<table><thead><tr><th>method</th><th>angle max °</th><th>level max</th><th>PSNR dB</th>"
            f"<th>frame ms</th></tr></thead><tbody>{''.join(rows)}</tbody></table>"
            f"<p>reference: <code>{esc(cmp.reference)}</code></p></div>")


def video_uri(mp4: bytes) -> str:
    return "data:video/mp4;base64," + base64.b64encode(mp4).decode("ascii")


def video_tag(mp4: bytes, alt: str) -> str:
    """An inline, looping, muted MP4 that plays by itself (browsers autoplay only muted videos)."""
    return (f'<video class="anim" controls autoplay loop muted playsinline aria-label="{esc(alt)}" '
            f'src="{video_uri(mp4)}"></video>')


def animation_html(mp4: bytes, anim) -> str:
    """Jupyter view of an Animation: the video and its temporal figures (no script)."""
    rows = []
    for spec, m in anim.metrics.items():
        cells = "".join(f"<td>{esc(_fmt(m.get(k), f))}</td>" for k, f in
                        (("temporal_mean", "{:.3f}"), ("temporal_p99", "{:g}"), ("pops", "{:d}")))
        peak = max(m["max_levels_per_frame"]) if m.get("max_levels_per_frame") else None
        rows.append(f"<tr><td><code>{esc(spec)}</code></td>{cells}<td>{esc(_fmt(peak, '{:d}'))}</td></tr>")
    return (f'<div>{video_tag(mp4, "animation")}'
            f"<table><thead><tr><th>method</th><th>temporal mean</th><th>temporal p99</th><th>pops</th>"
            f"<th>max levels</th></tr></thead><tbody>{''.join(rows)}</tbody></table>"
            f"<p>{esc(anim.n_frames)} frames, {esc(anim.motion)} motion over {esc(f'{anim.degrees:g}')}°, "
            f"against <code>{esc(anim.reference)}</code></p></div>")


def _fmt(v, fmt: str) -> str:
    return "—" if v is None else fmt.format(v)
