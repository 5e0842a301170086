"""Write a comparison's files and its one self-contained page (`index.html`).

The page embeds every image as a base64 data URI (the PNGs are also written beside it), uses inline CSS
and a few lines of inline JS (table sort), and loads nothing from the network. Every string that comes
from a scene file, a mesh path, a method spec or a bench file is HTML-escaped.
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


def _cell(v, fmt: str, cls: str = "") -> str:
    if v is None:
        return '<td data-v="">—</td>'
    if isinstance(v, float) and math.isinf(v):
        return f'<td data-v="1e308"{cls}>∞</td>'
    try:
        text = fmt.format(int(v) if "d}" in fmt else v)
    except (ValueError, TypeError):
        text = str(v)
    return f'<td data-v="{esc(v)}"{cls}>{esc(text)}</td>'


def _metrics_table(cmp, data: dict) -> str:
    has_ops = any("ops_per_pixel" in m for m in cmp.metrics.values())
    head = ["<th>method</th>"] + [f'<th title="{esc(tip)}">{esc(h)}</th>' for _, h, _, tip in COLUMNS]
    temporal = [c for c in TEMPORAL_COLUMNS if any(m.get(c[0]) is not None for m in cmp.metrics.values())]
    head += [f'<th title="{esc(tip)}">{esc(h)}</th>' for _, h, _, tip in temporal]
    head.append('<th title="frame time of this run (stats seconds total)">frame ms</th>')
    head.append('<th title="the method\'s own thread time inside the frame (fill + normalise + light) per shaded '
                'pixel, measured in the band kernel">method ns/px</th>')
    if has_ops:
        head += ['<th title="operations per pixel, normal only">ops/px N</th>',
                 '<th title="operations per pixel, normal + light + view vectors">ops/px NLV</th>']
    rows = []
    for spec, m in cmp.metrics.items():
        ref = spec == cmp.reference
        psnr = m.get("psnr_db")
        if psnr is None and m.get("level_max") == 0:
            psnr = math.inf
        tds = [f'<td data-v="{esc(spec)}"><code>{esc(spec).replace(",", ",<wbr>")}</code>'
               f'{" <small>(reference)</small>" if ref else ""}</td>']
        for key, _, fmt, _ in COLUMNS:
            v = psnr if key == "psnr_db" else m.get(key)
            tds.append(_cell(v, fmt))
        tds += [_cell(m.get(key), fmt) for key, _, fmt, _ in temporal]
        t = m.get("frame_seconds")
        tds.append(_cell(None if t is None else t * 1e3, "{:.2f}"))
        tds.append(_cell(m.get("method_ns_per_px"), "{:.1f}"))
        if has_ops:
            ops = m.get("ops_per_pixel") or {}
            for vec in ("N", "NLV"):
                tot = (ops.get(vec) or {}).get("total")
                tds.append(_cell(tot, "{:.1f}"))
        rows.append(("<tr class=\"ref\">" if ref else "<tr>") + "".join(tds) + "</tr>")
    return ('<div class="scroll"><table class="sortable" id="metrics"><thead><tr>' + "".join(head) +
            "</tr></thead><tbody>" + "\n".join(rows) + "</tbody></table></div>")


def _tail_paragraph(cmp) -> str:
    from ..spans.registry import parse_method

    general = (
        "<code>binary</code> subdivides each span into segments of 2<sup>k</sup> pixels, normalises the "
        "interpolated vectors exactly only at segment ends and fills the pixels in between cheaply. A span "
        "is rarely a whole number of segments long. With <code>tail=extend</code> (the paper's rule) the "
        "last segment is extrapolated past the span's last exact sample to cover the leftover pixels, so "
        "the error there grows with the length of the extrapolated tail and is largest on short spans and "
        "at large k; <code>tail=exact</code> instead ends the last segment exactly at the span's end, which "
        "costs one more normalisation per span and keeps the error at the interpolation's own small level.")
    measured = []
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
            measured.append(f"<code>{esc(spec)}</code> (tail={esc(p.params['tail'])}): " + ", ".join(parts))
    if measured:
        tail = (" Measured in this run, against <code>" + esc(cmp.reference) + "</code> on this scene: " +
                "; ".join(measured) + ". (Numbers from this page's <code>metrics.json</code>; other scenes "
                "and triangle sizes give other figures.)")
    else:
        tail = " This run includes no <code>binary</code> method, so the page states no figures for it."
    return f'<p class="explain">{general}{tail}</p>'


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


def _bench_section(bench_data, bench_name, plot_png) -> str:
    parts = ['<h2 id="bench">Benchmark</h2>']
    if bench_name is not None:
        parts.append(f'<p class="meta">From <code>{esc(bench_name)}</code>.</p>')
    if plot_png is not None:
        parts.append(f'<figure><img src="{data_uri(plot_png)}" alt="benchmark plot">'
                     f'<figcaption>Benchmark plot.</figcaption></figure>')
    if bench_data is not None:
        parts.append(_bench_suites(bench_data))
    return "\n".join(parts)


#: The columns of a bench case shown in the page's tables: (key in the case, header, format).
_BENCH_COLUMNS = (("group", "group", "{}"), ("label", "case", "{}"), ("median", "median", "{:.4g}"),
                  ("min", "min", "{:.4g}"), ("max", "max", "{:.4g}"), ("ratio", "ratio", "{:.3f}"),
                  ("ratio_to", "ratio to", "{}"), ("fps", "fps", "{:.1f}"))


def _bench_suites(data: dict) -> str:
    """A `shadelab bench --json` report: the machine, then one table of cases per suite."""
    out = []
    m = data.get("machine") or {}
    keys = ("cpu_model", "cores", "numba_threads", "threading_layer", "numba_version", "numpy_version", "date")
    out.append('<p class="meta">' + " · ".join(f"{esc(k)}: <code>{esc(m[k])}</code>" for k in keys if k in m)
               + "</p>")
    for name, suite in data["suites"].items():
        cases = suite.get("cases", [])
        unit = suite.get("unit", "")
        out.append(f"<h3>{esc(name)}{f' ({esc(unit)})' if unit else ''}</h3>")
        if suite.get("note"):
            out.append(f'<p class="meta">{esc(suite["note"])}</p>')
        if suite.get("skipped") and not cases:
            out.append(f"<p>Skipped: {esc(suite['skipped'])}</p>")
            continue
        head = "".join(f"<th>{esc(h)}</th>" for _, h, _ in _BENCH_COLUMNS)
        rows = "".join("<tr>" + "".join(_cell(c.get(k), fmt) for k, _, fmt in _BENCH_COLUMNS) + "</tr>"
                       for c in cases)
        out.append(f'<div class="scroll"><table class="sortable"><thead><tr>{head}</tr></thead>'
                   f"<tbody>{rows}</tbody></table></div>")
    return "\n".join(out)


def _backend_section(cmp, backend_imgs: dict) -> str:
    rows = []
    device = ""
    for m, r in cmp.backend.items():
        device = r.get("device", device)
        psnr = r.get("psnr_db")
        rows.append("<tr>" + f'<td data-v="{esc(m)}"><code>{esc(m)}</code></td>' +
                    _cell(psnr, "{:.2f}") + _cell(r.get("level_max"), "{:d}") +
                    _cell(r.get("frac_over_2"), "{:.3%}") + _cell(r.get("frac_over_8"), "{:.3%}") + "</tr>")
    figs = "".join(
        f'<figure><img class="pix" src="{data_uri(png)}" alt="{esc(m)} backend difference">'
        f'<figcaption><code>{esc(m)}</code>: per-pixel difference between the software renderer and '
        f'OpenGL, in 8-bit levels (file <code>backend-{esc(_stem(m))}-error.png</code>).</figcaption></figure>'
        for m, png in backend_imgs.items())
    return ('<h2 id="backend">Backend check: software vs OpenGL</h2>'
            f'<p class="meta">OpenGL device: <code>{esc(device)}</code>. The same scene rendered by both '
            'backends and compared in 8-bit.</p>'
            '<div class="scroll"><table class="sortable"><thead><tr><th>method</th><th>PSNR dB</th>'
            '<th>max diff (levels)</th><th>&gt; 2 levels</th><th>&gt; 8 levels</th></tr></thead><tbody>'
            + "".join(rows) + f'</tbody></table></div><div class="maps">{figs}</div>')


def _animation_section(cmp, files: dict) -> str:
    a = cmp.animation
    temporal = any(m.get("temporal_mean") is not None for m in a.metrics.values())
    what = (f"{a.n_frames} frames, {esc(a.motion)} motion over {a.degrees:g}°, {a.fps:g} frames/s "
            f"(file <code>{esc(files['file'])}</code>)")
    measured = (f"The temporal columns of the table measure, per method, how much more its image changes "
                f"from one frame to the next than <code>{esc(a.reference)}</code>'s (|D<sub>m</sub> − "
                f"D<sub>ref</sub>|, docs/methods.md); a pop is a pixel in a frame where that exceeds 8 levels."
                if temporal else esc(" ".join(a.notes)))
    return ('<h2 id="animation">Moving</h2>'
            f'<figure>{video_tag(files["mp4"], "animation of the methods side by side")}'
            f'<figcaption>The methods side by side: {what}. {measured}</figcaption></figure>'
            f'<figure><img src="{data_uri(files["plot_png"])}" alt="error over frames">'
            f'<figcaption>Each method\'s largest error in every frame'
            f'{" and its pops between one frame and the next" if temporal else ""}, against the angle '
            f'(file <code>{esc(files["plot"])}</code>).</figcaption></figure>')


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


def render_page(cmp, data, images, grid_png, grid, backend_imgs, bench_data, bench_name, plot_png,
                anim_files=None, angle_scale=None) -> str:
    sc = data.get("scene", {})
    src = sc.get("source") or "built-in default scene"
    title = f"shadelab compare — {Path(src).name if sc.get('source') else 'default scene'}"
    now = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    meta = (f'Scene <code>{esc(src)}</code> · mesh <code>{esc(sc.get("mesh", "?"))}</code> · '
            f'{esc(sc.get("width", "?"))}×{esc(sc.get("height", "?"))} px · '
            f'{esc(sc.get("triangles", "?"))} triangles · {esc(sc.get("lights", "?"))} light(s), '
            f'{esc(sc.get("viewer", "?"))} viewer, {esc(sc.get("interpolation", "?"))} interpolation · '
            f'reference <code>{esc(cmp.reference)}</code> · generated {esc(now)}')
    notes = ""
    if cmp.notes:
        notes = '<div class="notes">' + "<br>".join(esc(n) for n in cmp.notes) + "</div>"
    ts = grid.tile_scale
    shown = (f"enlarged {ts:g}× (nearest-neighbour)" if ts > 1 else
             f"shrunk to {ts:.0%}; full-size PNGs sit beside this page" if ts < 1 else "at full size")
    windows = "; ".join(f"<code>{esc(s)}</code> ({x0}–{x1} × {y0}–{y1}, " +
                        (f"its largest error {grid.worst[s][2]:g} levels at ({grid.worst[s][0]}, "
                         f"{grid.worst[s][1]}))" if grid.worst[s][2] > 0 else "no error: the middle of the mesh)")
                        for s, (x0, y0, x1, y1) in grid.boxes.items())
    grid_fig = (f'<figure><a href="grid.png"><img src="{data_uri(grid_png)}" alt="comparison grid">'
                f'</a><figcaption>Each method\'s frame ({shown}). Below it, enlarged {grid.crop_scale}× with '
                f'nearest-neighbour sampling, the crop of that method\'s own worst window (yellow box): the '
                f'window that holds its largest error and, of those, the most error in all; under it the '
                f'reference in the same window. Windows in frame pixels: {windows or "none"}.</figcaption></figure>')
    maps = []
    for spec, imgs in images.items():
        if spec == cmp.reference:
            continue
        maps.append(f'<figure><img src="{data_uri(imgs["error"])}" alt="{esc(spec)} colour error">'
                    f'<figcaption><code>{esc(spec)}</code>: colour error against <code>{esc(cmp.reference)}'
                    f'</code> per pixel, largest channel, in 8-bit levels; grey = background in both.'
                    f'</figcaption></figure>')
        if "angle" in imgs:
            maps.append(f'<figure><img src="{data_uri(imgs["angle"])}" alt="{esc(spec)} angle error">'
                        f'<figcaption><code>{esc(spec)}</code>: angle between its normal and the reference '
                        f'normal, in degrees, on a logarithmic scale shared by every method '
                        f'({angle_scale.vmin:g}° to {angle_scale.vmax:g}°; smaller errors, 0 included, take its '
                        f'lowest colour).</figcaption></figure>')
    if not maps:
        maps.append("<p>Only the reference was rendered: nothing to map.</p>")
    ops_note = cmp.ops_note or ""
    foot_files = ", ".join(f"<code>{esc(f)}</code>" for f in ["grid.png", "metrics.json"] +
                           [v["frame"] for v in data["files"].values()])
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{esc(title)}</title><style>{CSS}</style></head><body><main>",
        f'<header><h1>Shading methods compared</h1><div class="meta">{meta}</div></header>',
        notes,
        '<h2 id="grid">Images</h2>', grid_fig,
        _animation_section(cmp, anim_files) if anim_files is not None else "",
        '<h2 id="metrics-h">Accuracy and cost</h2>',
        f'<p class="meta">Against <code>{esc(cmp.reference)}</code>; click a column header to sort. '
        f'Frame time: one frame of this run (<code>stats.seconds.total</code>, after a warm-up frame). '
        f'{esc(ops_note[:1].upper() + ops_note[1:])}.</p>',
        _metrics_table(cmp, data),
        '<h3>What <code>tail=extend</code> does to accuracy</h3>', _tail_paragraph(cmp),
        '<h2 id="maps">Error maps</h2>', f'<div class="maps">{"".join(maps)}</div>',
    ]
    if cmp.backend:
        parts.append(_backend_section(cmp, backend_imgs))
    if bench_data is not None or plot_png is not None:
        parts.append(_bench_section(bench_data, bench_name, plot_png))
    parts += [f'<footer>Written by <code>shadelab compare</code>. Metrics: <code>shadelab.metrics.compare</code>. '
              f'Files beside this page: {foot_files} and the heat maps.</footer>',
              f"</main><script>{JS}</script></body></html>"]
    return "\n".join(p for p in parts if p)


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
