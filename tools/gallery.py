"""Every figure of README.md and docs/, made by the project's own commands and API, into docs/images/.

    python tools/gallery.py                     # every figure, and docs/gallery.md (the page that shows them)
    python tools/gallery.py pair turntable      # only these figures
    python tools/gallery.py --list              # the figures, their files and the commands they run
    python tools/gallery.py pair -o /tmp/g      # somewhere else (docs/gallery.md is then left alone)

Each figure runs `shadelab ...` in a scratch folder laid out like the checkout (`examples/`, `../shared`),
or the public Python API, then lays the result out with Pillow (a labelled montage, a crop, a smaller
size). The commands are written beside each figure in docs/gallery.md, which this script writes from the
same table (`FIGURES`), so the page cannot name a command the figure did not come from.

Bad input (an unknown figure name, an output folder that is not a writable folder) is one line naming the
problem and exit status 2. Every figure is made in a temporary folder first; the files are moved into the
output folder only when all the figures asked for are made, so a failure writes nothing (exit status 1).

The images are small on purpose (each <= 300 KB, all <= 4 MB; tests/test_gallery.py checks): PNG
(optimised) for the renderer's pixels, WebP for the screenshots and the animation.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parents[1]
IMAGES = ROOT / "docs" / "images"
PAGE = ROOT / "docs" / "gallery.md"

MAX_BYTES = 300_000
MAX_TOTAL = 4_000_000

#: the methods of the side-by-side figure: the paper's and its neighbours, and the true surface
METHODS = ["flat", "gouraud", "phong", "binary:k=2", "binary:k=auto", "equal-angle:k=2", "truth"]
TILE = 128
#: what the angle-map tile of a method without per-pixel normals says
NO_NORMALS = {"flat": "one colour\nper face:\nno normals", "gouraud": "colour\ninterpolated:\nno normals"}


class GalleryError(Exception):
    """A figure could not be made: the one line the script prints."""


@dataclass
class Figure:
    name: str
    title: str
    files: list[str]
    commands: list[str]                    # what the figure runs: shell lines, as a user would type them
    caption: str
    make: Callable[["Work"], dict[str, bytes]] = field(repr=False)
    code: str = ""                         # ... or the Python it calls (the public API)


@dataclass
class Work:
    """A scratch folder laid out like the checkout: `repo/examples` and `shared` (the shared meshes)."""
    base: Path

    @property
    def repo(self) -> Path:
        return self.base / "repo"

    def shadelab(self, *args: str, timeout: float = 900) -> subprocess.CompletedProcess:
        env = {**os.environ, "BROWSER": "true", "COLUMNS": "100"}
        r = subprocess.run([sys.executable, "-m", "shadelab", *args], cwd=self.repo, capture_output=True,
                           text=True, env=env, timeout=timeout)
        if r.returncode != 0:
            last = (r.stderr.strip().splitlines() or r.stdout.strip().splitlines() or ["no output"])[-1]
            raise GalleryError(f"shadelab {' '.join(args)}: exit {r.returncode}: {last}")
        return r


def make_work(tmp: Path) -> Work:
    w = Work(tmp)
    w.repo.mkdir(parents=True)
    (w.repo / "examples").symlink_to(ROOT / "examples")
    shared = ROOT.parent / "shared"
    if shared.is_dir():
        (tmp / "shared").symlink_to(shared)
    return w


# --------------------------------------------------------------------------------------------- layout


def _font(size: int, bold: bool = False):
    from shadelab.report.fonts import font

    return font(size, bold)


def png_bytes(img) -> bytes:
    buf = io.BytesIO()
    img.save(buf, format="PNG", optimize=True)
    return buf.getvalue()


def webp_bytes(img, quality: int = 80) -> bytes:
    buf = io.BytesIO()
    img.save(buf, format="WEBP", quality=quality, method=6)
    return buf.getvalue()


def label_tile(img, text: str, width: int | None = None):
    """The image with a caption strip above it."""
    from PIL import Image, ImageDraw

    from shadelab.report.fonts import fit_text

    w = width or img.width
    f = _font(12)
    out = Image.new("RGB", (w, img.height + 18), "white")
    d = ImageDraw.Draw(out)
    d.text((w // 2, 9), fit_text(d, text, f, w - 4), fill="black", font=f, anchor="mm")
    out.paste(img, ((w - img.width) // 2, 18))
    return out


def blank(size: tuple[int, int], text: str):
    from PIL import Image, ImageDraw

    img = Image.new("RGB", size, (236, 238, 241))
    d = ImageDraw.Draw(img)
    f = _font(11)
    y = size[1] // 2 - 8 * (text.count("\n"))
    for line in text.split("\n"):
        d.text((size[0] // 2, y), line, fill=(90, 90, 90), font=f, anchor="mm")
        y += 16
    return img


def colour_bar(scale, width: int, label: str):
    """A horizontal colour bar of `scale` (the report's heat-map colours) with its ticks."""
    import numpy as np
    from PIL import Image, ImageDraw

    h = 12
    if scale.log:
        ramp = np.geomspace(scale.vmin, scale.vmax, width)
    else:
        ramp = np.linspace(scale.vmin, scale.vmax, width)
    rgb = scale.colour(np.tile(ramp, (h, 1)))
    out = Image.new("RGB", (width + 40, h + 34), "white")
    out.paste(Image.fromarray(rgb), (20, 2))
    d = ImageDraw.Draw(out)
    f = _font(10)
    for v, text in scale.tick_labels():
        if scale.log:
            x = np.log(v / scale.vmin) / np.log(scale.vmax / scale.vmin) * (width - 1)
        else:
            x = (v - scale.vmin) / (scale.vmax - scale.vmin) * (width - 1)
        d.line([(20 + x, h + 2), (20 + x, h + 5)], fill="black")
        d.text((20 + x, h + 12), text, fill="black", font=f, anchor="mm")
    d.text((20 + width // 2, h + 26), label, fill="black", font=f, anchor="mm")
    return out


def stack(rows, gap: int = 4, bg="white"):
    from PIL import Image

    w = max(r.width for r in rows)
    h = sum(r.height for r in rows) + gap * (len(rows) - 1)
    out = Image.new("RGB", (w, h), bg)
    y = 0
    for r in rows:
        out.paste(r, (0, y))
        y += r.height + gap
    return out


def side_by_side(tiles, gap: int = 4, bg="white"):
    from PIL import Image

    h = max(t.height for t in tiles)
    w = sum(t.width for t in tiles) + gap * (len(tiles) - 1)
    out = Image.new("RGB", (w, h), bg)
    x = 0
    for t in tiles:
        out.paste(t, (x, 0))
        x += t.width + gap
    return out


def row_label(img, text: str, width: int = 112):
    """`img` with a label column on its left (wrapped at spaces)."""
    from PIL import Image, ImageDraw

    out = Image.new("RGB", (img.width + width, img.height), "white")
    out.paste(img, (width, 0))
    d = ImageDraw.Draw(out)
    f = _font(11, bold=True)
    lines = text.split("\n")
    y = img.height // 2 - 7 * (len(lines) - 1)
    for line in lines:
        d.text((width - 6, y), line, fill="black", font=f, anchor="rm")
        y += 14
    return out


def _open(path: Path):
    from PIL import Image

    with Image.open(path) as im:
        return im.convert("RGB")


def _fit(img, max_w: int):
    from PIL import Image

    if img.width <= max_w:
        return img
    return img.resize((max_w, round(img.height * max_w / img.width)), Image.LANCZOS)


# --------------------------------------------------------------------------------------------- figures


def make_pair(work: Work) -> dict[str, bytes]:
    """Gouraud and Phong on the low-poly sphere, side by side: the cheap figure tests/test_gallery.py
    makes again and compares with the committed one."""
    tiles = []
    for m in ("gouraud", "phong"):
        out = work.repo / f"pair-{m}.png"
        work.shadelab("render", "examples/sphere-lowpoly.json", "-m", m, "--width", "96", "--height", "96",
                      "-o", str(out))
        tiles.append(_open(out))
    return {"pair.png": png_bytes(side_by_side(tiles, gap=2))}


def make_comparison(work: Work) -> dict[str, bytes]:
    """The README's first picture: the torus under every method, and each one's normal-angle error against
    phong and against the true surface, on one logarithmic scale (the report's)."""
    import numpy as np
    from PIL import Image

    import shadelab
    from shadelab.metrics import angle_map_deg
    from shadelab.report.heatmap import HeatScale

    scene = shadelab.load_scene(ROOT / "examples" / "torus.json")
    d = scene.to_dict()
    d["image"]["width"] = d["image"]["height"] = TILE
    scene = shadelab.Scene.from_dict(d)
    with contextlib.redirect_stderr(io.StringIO()):
        cmp = shadelab.compare_methods(scene, METHODS, reference="truth", ops=False, progress=False)
    frames = cmp.frames
    maps = {ref: {m: angle_map_deg(frames[m], frames[ref]) for m in METHODS if m != ref}
            for ref in ("phong", "truth")}
    top = max(float(np.nanmax(a)) for r in maps.values() for a in r.values() if a is not None)
    scale = HeatScale.log_degrees(top)
    size = (TILE, TILE)
    shaded = [label_tile(Image.fromarray(frames[m].rgb8()), m.replace("equal-angle", "equal-ang"), TILE + 8)
              for m in METHODS]
    rows = [row_label(side_by_side(shaded), "image")]
    for ref in ("phong", "truth"):
        tiles = []
        for m in METHODS:
            a = maps[ref].get(m) if m != ref else None
            if m == ref:
                t = blank(size, "the reference")
            elif a is None:
                t = blank(size, NO_NORMALS.get(m, "no normals"))
            else:
                outside = ~(frames[m].mask | frames[ref].mask)
                t = Image.fromarray(scale.colour(a, outside=outside))
            canvas = Image.new("RGB", (TILE + 8, TILE), "white")
            canvas.paste(t, (4, 0))
            tiles.append(canvas)
        rows.append(row_label(side_by_side(tiles), f"angle error\nagainst {ref}"))
    bar = colour_bar(scale, 360, "normal angle error, degrees (logarithmic; 0 takes the lowest colour)")
    img = stack(rows + [bar])
    return {"comparison.png": png_bytes(img)}


def make_compare(work: Work) -> dict[str, bytes]:
    """`shadelab compare`'s own files: one method's angle heat map and the worst-window crops."""
    out = work.repo / "spot-compare"
    work.shadelab("compare", "examples/spot.json", "--methods", "gouraud,binary:k=2,binary:k=2,tail=exact",
                  "--width", "200", "--height", "200", "--no-ops", "-o", str(out))
    names = json.loads((out / "metrics.json").read_text())["files"]
    heat = _fit(_open(out / names["binary:k=2"]["angle"]), 560)
    grid = _fit(_open(out / "grid.png"), 760)
    return {"compare-angle.png": png_bytes(heat),
            "compare-crops.png": png_bytes(grid)}


def make_turntable(work: Work) -> dict[str, bytes]:
    """Gouraud's highlight crawl beside phong's, the light circling, with the error row under them."""
    out = work.repo / "turntable.webp"
    work.shadelab("animate", "-m", "gouraud,phong", "--error", "--frames", "36", "--width", "160",
                  "--height", "120", "--fps", "12", "-o", str(out))
    return {"turntable.webp": out.read_bytes()}


def make_kauto(work: Work) -> dict[str, bytes]:
    """The k that binary:k=auto chooses per span, for three triangle sizes (`shadelab ops --json`)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure as MplFigure

    sizes = (100, 400, 1600)
    hists = {}
    for p in sizes:
        r = work.shadelab("ops", "-m", "binary:k=auto", "--triangle-pixels", str(p), "--json")
        rows = json.loads(r.stdout)
        hists[p] = {int(k): v for k, v in rows[0]["k_histogram"].items()}
    ks = sorted({k for h in hists.values() for k in h})
    fig = MplFigure(figsize=(6.0, 2.8), dpi=100)
    ax = fig.subplots()
    wbar = 0.8 / len(sizes)
    for i, p in enumerate(sizes):
        total = sum(hists[p].values())
        ax.bar([k + (i - (len(sizes) - 1) / 2) * wbar for k in ks],
               [100 * hists[p].get(k, 0) / total for k in ks], width=wbar,
               label=f"triangles of ~{p} px")
    ax.set_xticks(ks)
    ax.set_xlabel("k chosen for the span (segments of 2^k pixels)")
    ax.set_ylabel("spans (%)")
    ax.set_title("binary:k=auto (budget 0.1°): the k chosen per span", fontsize=10, loc="left")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    from PIL import Image

    return {"kauto.png": png_bytes(Image.open(io.BytesIO(buf.getvalue())).convert("RGB"))}


SWEEP_METHODS = "gouraud;phong-scalar;phong;binary:k=2;binary:k=2,tail=exact;binary:k=auto;equal-angle:k=2"


def make_sweep(work: Work) -> dict[str, bytes]:
    """The sweep report's speed-against-error plot."""
    work.shadelab("sweep", "primitive:torus", "primitive:sphere", "primitive:teapot", "-m", SWEEP_METHODS,
                  "--sizes", "128", "--views", "3", "--workers", "1", "-o", "results.parquet", timeout=1800)
    work.shadelab("sweep-report", "results.parquet", "-o", "sweep-report")
    return {"sweep.png": png_bytes(_fit(_open(work.repo / "sweep-report" / "speed-vs-error.png"), 760))}


FRAME_TIMING = "benchmarks/results/frame_timing.json"


def make_stages(work: Work) -> dict[str, bytes]:
    """The frame's stages per method, thread milliseconds, from the committed results of
    benchmarks/frame_timing.py (a measurement wants a quiet machine, which a gallery run need not have)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure as MplFigure

    res = json.loads((ROOT / FRAME_TIMING).read_text())
    stages = res["stages"]  # {method: {stage: thread ms}}
    names = list(next(iter(stages.values())))
    methods = list(stages)[::-1]
    fig = MplFigure(figsize=(7.2, 0.42 * len(methods) + 1.5), dpi=100)
    ax = fig.subplots()
    colours = ["#c9c9c9", "#8c8c8c", "#4c72b0", "#937860", "#dd8452", "#55a868", "#c44e52"]
    left = [0.0] * len(methods)
    for si, st in enumerate(names):
        vals = [stages[m].get(st, 0.0) for m in methods]
        ax.barh(range(len(methods)), vals, left=left, color=colours[si % len(colours)], label=st, height=0.65)
        left = [a + b for a, b in zip(left, vals)]
    ax.set_yticks(range(len(methods)))
    ax.set_yticklabels(methods, fontsize=8)
    ax.set_xlabel("thread milliseconds per frame (summed over threads)")
    m = res["machine"]
    load = ", ".join(f"{x:.1f}" for x in m.get("loadavg", [])[:1])
    ax.set_title(f"Where a frame's time goes: {res['scene']} {res['size']}, {m['cores']} cores ({m['cpu_model']}"
                 f"{', load ' + load if load else ''})", fontsize=10, loc="left")
    ax.legend(fontsize=7, ncol=len(names), loc="upper center", bbox_to_anchor=(0.5, -0.3), frameon=False)
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    from PIL import Image

    return {"stages.png": png_bytes(Image.open(io.BytesIO(buf.getvalue())).convert("RGB"))}


def _chromium():
    exe = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if exe is None:
        raise GalleryError("no chromium binary on PATH (Debian: apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        raise GalleryError("the playwright package is not installed (pip install -e '.[test]')") from None
    return exe, sync_playwright


@contextlib.contextmanager
def _browser():
    exe, sync_playwright = _chromium()
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=exe, args=["--no-sandbox", "--disable-gpu",
                                                                "--disable-background-networking"])
        try:
            yield browser
        finally:
            browser.close()


def _frames_at_least(page, n: int, timeout=240_000):
    page.wait_for_function(f"Number(document.querySelector('.shadelab-viewer')?.dataset.frames) >= {n}",
                           timeout=timeout)


def _settled(page):
    """Orbit a little (the next frames are warm ones), then wait for the operation counts of the stats line."""
    box = page.locator(".shadelab-viewer .sl-view").bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    n = int(page.evaluate("document.querySelector('.shadelab-viewer').dataset.frames"))
    page.mouse.move(x, y)
    page.mouse.down()
    for i in range(1, 6):
        page.mouse.move(x + 8 * i, y + 2 * i)
        page.wait_for_timeout(40)
    page.mouse.up()
    _frames_at_least(page, n + 1)
    page.wait_for_timeout(1500)  # the drag's last frame, then the full-resolution refine
    page.wait_for_function("!(document.querySelector('.shadelab-viewer .sl-stats')?.textContent || 'counting')"
                           ".includes('counting')", timeout=240_000)
    page.wait_for_timeout(500)


def make_viewer(work: Work) -> dict[str, bytes]:
    """`shadelab view` in headless Chromium: gouraud and phong split either side of the line."""
    proc = subprocess.Popen([sys.executable, "-m", "shadelab", "view", "--no-browser", "--port", "0"],
                            cwd=work.repo, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        if "http://" not in line:
            raise GalleryError(f"shadelab view did not start: {line.strip() or proc.stderr.read()[-300:]}")
        url = "http://" + line.split("http://", 1)[1].split()[0].rstrip("/,.") + "/"
        with _browser() as browser:
            # the page's CSP forbids eval, which Playwright's wait_for_function uses (as tests/test_viewer.py)
            page = browser.new_page(viewport={"width": 1000, "height": 680}, bypass_csp=True)
            page.goto(url, timeout=120_000)
            _frames_at_least(page, 1)
            page.select_option(".sl-method-a", "gouraud")
            page.check(".sl-split")
            page.select_option(".sl-method-b", "phong")
            page.wait_for_function("(document.querySelector('.sl-stats')?.textContent || '').includes('phong')",
                                   timeout=240_000)
            _settled(page)
            shot = page.screenshot(type="png")
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
    from PIL import Image

    return {"viewer.webp": webp_bytes(_fit(Image.open(io.BytesIO(shot)).convert("RGB"), 900))}


WIDGET_CELL = ('import shadelab\n'
               'w = shadelab.widget("examples/bunny.json", methods=["phong", "gouraud", "binary"], size=256)\n'
               'w')


def make_widget(work: Work) -> dict[str, bytes]:
    """`shadelab.widget` in a real JupyterLab (headless Chromium), the README's widget cell run."""
    import secrets
    import socket
    import urllib.request

    import nbformat

    root = work.base / "lab"
    root.mkdir()
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = [nbformat.v4.new_code_cell(f"import os\nos.chdir({str(work.repo)!r})"),
                nbformat.v4.new_code_cell(WIDGET_CELL)]
    nbformat.write(nb, root / "widget.ipynb")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    token = secrets.token_hex(16)
    env = {**os.environ, "JUPYTER_CONFIG_DIR": str(root / "config"), "JUPYTER_RUNTIME_DIR": str(root / "rt"),
           "JUPYTERLAB_WORKSPACES_DIR": str(root / "workspaces")}
    log = open(root / "lab.log", "w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "jupyterlab", "--no-browser", "--ip=127.0.0.1", f"--port={port}",
         "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={root}",
         "--LabApp.expose_app_in_browser=True", "--LabApp.news_url=None",
         "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
         *(["--allow-root"] if os.geteuid() == 0 else [])],
        stdout=subprocess.DEVNULL, stderr=log, env=env, start_new_session=True)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                with urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2):
                    break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise GalleryError("JupyterLab did not start") from None
                time.sleep(0.5)
        with _browser() as browser:
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            page.goto(f"{base}/lab/tree/widget.ipynb?token={token}", timeout=120_000)
            page.wait_for_function("window.jupyterapp && document.querySelector('.jp-Notebook .jp-Cell')",
                                   timeout=120_000)
            page.wait_for_function("window.jupyterapp.shell.currentWidget?.sessionContext?.session?.kernel"
                                   "?.status === 'idle'", timeout=120_000)
            page.evaluate("window.jupyterapp.commands.execute('notebook:run-all-cells')")
            _frames_at_least(page, 1)
            page.wait_for_function("(document.querySelector('.shadelab-viewer .sl-stats')?.textContent || '')"
                                   ".startsWith('phong: ')", timeout=120_000)
            page.select_option(".sl-method-a", "binary")
            page.wait_for_function("(document.querySelector('.shadelab-viewer .sl-stats')?.textContent || '')"
                                   ".startsWith('binary')", timeout=120_000)
            _settled(page)
            page.evaluate("document.querySelectorAll('.Toastify, .jp-toast-container').forEach(e => e.remove())")
            cell = page.locator(".jp-Notebook .jp-Cell").nth(1)
            cell.scroll_into_view_if_needed()
            shot = cell.screenshot(type="png")
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=30)
        log.close()
    from PIL import Image

    return {"widget.webp": webp_bytes(_fit(Image.open(io.BytesIO(shot)).convert("RGB"), 900))}


FIGURES: dict[str, Figure] = {f.name: f for f in [
    Figure("comparison", "Every method, and its error against phong and against the true surface",
           ["comparison.png"], [],
           "The built-in torus (48 segments) under each method. Below each image, the angle between the "
           "normal it shaded with and the reference's: against `phong` (the exact interpolated normal) and "
           "against `truth` (the normal of the surface the mesh approximates), on one logarithmic scale. Flat "
           "lights each face once and Gouraud interpolates colours, so neither has a normal per pixel to "
           "measure.", make_comparison,
           code="scene = shadelab.load_scene(\"examples/torus.json\")  # at 128×128\n"
                f"cmp = shadelab.compare_methods(scene, {json.dumps(METHODS)}, reference=\"truth\")\n"
                "shadelab.metrics.angle_map_deg(cmp.frames[m], cmp.frames[ref])  # ref: \"phong\", \"truth\"\n"
                "shadelab.report.heatmap.HeatScale.log_degrees(top).colour(angles)  # the report's colours"),
    Figure("pair", "Gouraud against Phong on a low-poly sphere", ["pair.png"],
           ["shadelab render examples/sphere-lowpoly.json -m gouraud --width 96 --height 96 -o gouraud.png",
            "shadelab render examples/sphere-lowpoly.json -m phong --width 96 --height 96 -o phong.png"],
           "Left Gouraud, right Phong: the highlight Gouraud draws is the vertices' colour interpolated, "
           "so it takes the shape of the triangles.", make_pair),
    Figure("compare", "`shadelab compare`: an angle heat map and the worst-error crops",
           ["compare-angle.png", "compare-crops.png"],
           ["shadelab compare examples/spot.json --methods 'gouraud,binary:k=2,binary:k=2,tail=exact' "
            "--width 200 --height 200 --no-ops -o spot-compare"],
           "`compare` writes each method's image, colour and angle heat maps and `grid.png`: each method's "
           "frame with, under it, the enlarged crop of its own worst window and the reference in the same "
           "window. Shown: `binary:k=2-angle.png` (the paper's extended last segment is the bright tail of "
           "each span) and `grid.png`.", make_compare),
    Figure("turntable", "Gouraud's highlight crawl beside phong's", ["turntable.webp"],
           ["shadelab animate -m gouraud,phong --error --frames 36 --width 160 --height 120 --fps 12 "
            "-o turntable.webp"],
           "The default teapot, the light circling the line of sight; under each method its colour error "
           "against phong. Gouraud's highlight jumps from vertex to vertex.", make_turntable),
    Figure("kauto", "The k that binary:k=auto chooses", ["kauto.png"],
           [f"shadelab ops -m binary:k=auto --triangle-pixels {p} --json" for p in (100, 400, 1600)],
           "The histogram of k chosen per span on the seeded workload of random triangles (the `k_histogram` "
           "of `shadelab ops --json`), for three triangle sizes: larger triangles have longer spans and get "
           "longer segments within the same error budget.", make_kauto),
    Figure("sweep", "The sweep's speed against error", ["sweep.png"],
           [f"shadelab sweep primitive:torus primitive:sphere primitive:teapot -m '{SWEEP_METHODS}' "
            "--sizes 128 --views 3 --workers 1 -o results.parquet",
            "shadelab sweep-report results.parquet -o sweep-report"],
           "The report's `speed-vs-error.png`: each method's time against its worst angle error, over three "
           "built-in meshes seen from three views at 128×128 (a small sweep: its speeds are noisy).",
           make_sweep),
    Figure("stages", "Where a frame's time goes", ["stages.png"],
           [f"python benchmarks/frame_timing.py --json {FRAME_TIMING}  # on a quiet machine; "
            "the figure reads the committed file"],
           "The in-frame stage timers (`Frame.stats.thread_seconds`) of one frame per method on the "
           "pixel-bound teapot-fill scene, summed over threads, as `benchmarks/frame_timing.py` stored them "
           "(its part 3): the rasterizer's setup and visibility pass, which every method pays alike, next "
           "to each method's own span setup, fill, normalise, light and write.", make_stages),
    Figure("viewer", "`shadelab view` in a browser", ["viewer.webp"],
           ["shadelab view --no-browser --port 0  # then in the page: gouraud, split, phong"],
           "The live viewer (headless Chromium) with Gouraud left and Phong right of the split line, the "
           "stats line under the image.", make_viewer),
    Figure("widget", "`shadelab.widget` in JupyterLab", ["widget.webp"], [],
           "The same viewer in a notebook cell (anywidget), after the README's widget cell ran in "
           "JupyterLab (headless Chromium) and the selector was set to `binary`.", make_widget,
           code=WIDGET_CELL + "  # then, in the page, `binary` in the selector"),
]}


# --------------------------------------------------------------------------------------------- page


def page() -> str:
    """docs/gallery.md: every figure with the commands it came from."""
    out = ["# Gallery", "",
           "Every picture of README.md and docs/, each with the commands it came from. One script makes them",
           "all, through shadelab's own commands and API: `python tools/gallery.py` (every figure, and this",
           "page), or `python tools/gallery.py NAME ...` for some (`--list` names them). The images are small",
           "on purpose (at most 300 KB each, 4 MB in all), so they are rendered at small sizes;",
           "`tests/test_gallery.py` makes `pair` again and compares it with the committed one.", ""]
    for f in FIGURES.values():
        out += [f"## {f.title}", ""]
        out += [f"![{f.name}](images/{name})" for name in f.files]
        out += [""] + textwrap.wrap(f.caption, 110) + ["", f"`python tools/gallery.py {f.name}` runs:", ""]
        if f.commands:
            out += ["```", *f.commands, "```", ""]
        if f.code:
            out += ["```python", *f.code.splitlines(), "```", ""]
    return "\n".join(out)


# --------------------------------------------------------------------------------------------- main


def fail(message: str) -> int:
    print(f"gallery: {message}", file=sys.stderr)
    return 2


def check_output(out: Path) -> str | None:
    """Why `out` cannot take the figures, or None."""
    if out.exists() and not out.is_dir():
        return f"-o {out}: not a folder"
    if not out.exists():
        return f"-o {out}: no such folder"
    if not os.access(out, os.W_OK | os.X_OK):
        return f"-o {out}: not writable"
    try:
        with tempfile.NamedTemporaryFile(dir=out, prefix=".gallery-probe-"):
            pass
    except OSError as exc:
        return f"-o {out}: not writable ({exc.strerror or exc})"
    return None


def build(names: list[str], out: Path, log=print) -> dict[str, int]:
    """Make the figures `names` and move their files into `out`, all or nothing; {file: bytes}."""
    made: dict[str, bytes] = {}
    with tempfile.TemporaryDirectory(prefix="shadelab-gallery-") as tmp:
        for n in names:
            f = FIGURES[n]
            t0 = time.monotonic()
            work = make_work(Path(tmp) / n)
            try:
                files = f.make(work)
            except (GalleryError, KeyboardInterrupt):
                raise
            except Exception as exc:  # a browser that timed out, a file that did not appear: one line
                line = (str(exc).strip().splitlines() or [""])[0]
                raise GalleryError(f"{n}: {type(exc).__name__}: {line}") from exc
            if sorted(files) != sorted(f.files):
                raise GalleryError(f"{n}: made {sorted(files)}, its table names {sorted(f.files)}")
            for name, data in files.items():
                if len(data) > MAX_BYTES:
                    raise GalleryError(f"{n}: {name} is {len(data)} bytes, more than {MAX_BYTES}")
            made.update(files)
            log(f"{n}: {', '.join(f'{k} {len(v) / 1000:.0f} KB' for k, v in files.items())} "
                f"({time.monotonic() - t0:.0f} s)")
    stage = Path(tempfile.mkdtemp(prefix=".gallery-", dir=out))
    try:
        for name, data in made.items():
            (stage / name).write_bytes(data)
        for name in made:
            os.replace(stage / name, out / name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return {k: len(v) for k, v in made.items()}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse's own prints the usage too)
        raise SystemExit(fail(message))


def main(argv=None) -> int:
    ap = _Parser(prog="tools/gallery.py", description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help=f"figures to make (default: all): {', '.join(FIGURES)}")
    ap.add_argument("-o", "--output", type=Path, default=None, help="folder for the images (default: docs/images)")
    ap.add_argument("--list", action="store_true", help="name each figure, its files and its commands")
    ap.add_argument("--page", action="store_true", help="print docs/gallery.md as this script writes it")
    try:
        a = ap.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    unknown = [n for n in a.names if n not in FIGURES]
    if unknown:
        return fail(f"unknown figure {unknown[0]!r} (known: {', '.join(FIGURES)})")
    if a.list:
        for f in FIGURES.values():
            print(f"{f.name}: {', '.join(f.files)}")
            for c in f.commands + f.code.splitlines():
                print(f"    {c}")
        return 0
    if a.page:
        sys.stdout.write(page())
        return 0
    out = a.output if a.output is not None else IMAGES
    why = check_output(out)
    if why:
        return fail(why)
    names = list(dict.fromkeys(a.names)) or list(FIGURES)
    try:
        build(names, out)
    except GalleryError as exc:
        print(f"gallery: {exc} (nothing written)", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("gallery: interrupted (nothing written)", file=sys.stderr)
        return 130
    if a.output is None and not a.names:
        PAGE.write_text(page())
        print(f"page -> {PAGE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:  # `--list | head`: the reader went away
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(1)
