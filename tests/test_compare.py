"""`shadelab compare` and `shadelab.report`: metrics.json, heat maps, safe names, escaping, the page in a browser."""
from __future__ import annotations

import base64
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from shadelab.errors import MethodSpecError, ShadelabError
from shadelab.report import compare_methods, safe_name
from matplotlib.colors import to_rgb

from shadelab.report.grid import FRAME_RGB, worst_window
from shadelab.report.heatmap import OUTSIDE, HeatScale, heatmap_rgb
from shadelab.scene import default_scene, default_scene_dict
from shadelab.spans.registry import split_methods

from conftest import chromium

#: the accuracy fields of shadelab.metrics.compare every method's metrics carry
ACCURACY_KEYS = ("angle_max_deg", "angle_mean_deg", "angle_p99_deg", "level_max", "level_mean", "level_p99",
                 "psnr_db", "frac_over_1", "frac_over_2", "frac_over_8", "pixels", "coverage_mismatch")

SIZE = 96
SAFE = re.compile(r"^[A-Za-z0-9._-]+$")


def _methods():
    return ["gouraud", "phong", "phong-scalar", "binary:k=2", "binary:k=2,tail=exact"]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    scene = default_scene().with_image_size(SIZE, SIZE)
    cmp = compare_methods(scene, ",".join(_methods()), reference="phong", progress=False)
    out = tmp_path_factory.mktemp("compare")
    page = cmp.to_html(out)
    return cmp, out, page


def _cli():
    from shadelab.cli import register_commands, app

    register_commands()
    return app


# --------------------------------------------------------------------------- method lists and names


def test_split_methods_keeps_params_with_their_method():
    assert split_methods("binary:k=2,tail=exact,phong") == ["binary:k=2,tail=exact", "phong"]
    assert split_methods("gouraud, phong,binary:k=3") == ["gouraud", "phong", "binary:k=3"]
    assert split_methods("binary:k=2") == ["binary:k=2"]
    assert split_methods("binary,tail=exact") == ["binary:tail=exact"]
    assert split_methods("binary:k=2;binary:k=3,tail=exact;slerp") == ["binary:k=2", "binary:k=3,tail=exact",
                                                                       "slerp"]
    assert split_methods(["phong,slerp", "binary:k=2,tail=exact"]) == ["phong", "slerp", "binary:k=2,tail=exact"]
    assert split_methods("nope,phong") == ["nope", "phong"]  # unknown names still split (parse reports them)
    for bad in ("binary:k=2;tail=exact", "tail=exact", "phong;k=2"):
        with pytest.raises(MethodSpecError, match="no method before it"):
            split_methods(bad)


def test_safe_names():
    assert safe_name("binary:k=2,tail=exact") == "binary_k-2_tail-exact"
    taken: set[str] = set()
    for s in ["<script>alert(1)</script>", "../../etc/passwd", "a/b\\c", "grid", "index", " :,= ", "é"]:
        n = safe_name(s, taken)
        assert SAFE.match(n) and not n.startswith(".") and n.lower() not in {"grid", "index", "metrics"}, n
    assert len(taken) == 7  # all distinct


# --------------------------------------------------------------------------- metrics and heat maps


def test_metrics_json_has_every_method_and_field(report):
    cmp, out, _ = report
    data = json.loads((out / "metrics.json").read_text())
    assert data["reference"] == "phong"
    assert set(data["methods"]) == set(_methods())
    for spec, m in data["methods"].items():
        for key in ACCURACY_KEYS + ("frame_seconds", "raster_shade_seconds", "canonical"):
            assert key in m, (spec, key)
        assert m["frame_seconds"] > 0
        assert m["pixels"] > 0
        names = data["files"][spec]
        for f in names.values():
            assert SAFE.match(Path(f).stem) and (out / f).is_file(), f
    assert "counted by shadelab.ops" in data["ops_per_pixel_basis"]
    for spec, m in data["methods"].items():
        assert m["ops_per_pixel"]["N"]["total"] > 0 and m["ops_per_pixel"]["NLV"]["total"] > 0, spec
    # gouraud lights vertices, not pixels: the fewest operations per pixel; phong-scalar's are its closed form
    ops = {s: m["ops_per_pixel"]["NLV"]["total"] for s, m in data["methods"].items()}
    assert ops["gouraud"] < min(v for s, v in ops.items() if s != "gouraud")
    from shadelab.ops.forms import closed_form
    assert ops["phong-scalar"] == pytest.approx(sum(closed_form("phong-scalar", 10, "NLV")["total"].values()) / 10)
    # interpolating methods get an angle map, Gouraud (no normals) does not
    assert (out / "binary_k-2_tail-exact-angle.png").is_file()
    assert not (out / "gouraud-angle.png").exists()
    assert data["methods"]["gouraud"]["angle_max_deg"] is None
    assert (out / "grid.png").is_file()


def test_heat_maps_zero_for_identical_and_nonzero_where_methods_differ(report):
    cmp, out, _ = report
    same = cmp.error_map("phong")
    assert same.shape == (SIZE, SIZE) and float(same.max()) == 0.0
    assert cmp.metrics["phong"]["level_max"] == 0
    assert float(np.nanmax(cmp.angle_map("phong"))) == 0.0
    diff = cmp.error_map("gouraud")
    assert float(diff.max()) > 1.0 and cmp.metrics["gouraud"]["level_max"] > 1.0
    # the error is where the teapot is, not on the background
    covered = cmp.frames["phong"].mask
    assert float(diff[~covered].max(initial=0.0)) == 0.0
    # the colours the heat maps draw: a single colour inside the teapot for the self-comparison (the
    # scale's zero), many for gouraud; light grey outside for both
    grey = tuple(int(round(c * 255)) for c in to_rgb(OUTSIDE))
    zero = tuple(HeatScale.linear(1.0).colour(np.zeros((1, 1), np.int16))[0, 0])
    n_zero = {}
    for spec, n_inside in (("phong", 1), ("gouraud", 20)):
        rgb, _ = heatmap_rgb(cmp.error_map(spec), outside=~(cmp.frames[spec].mask | covered))
        inside = np.unique(rgb[covered], axis=0)
        assert (len(inside) == 1 and tuple(inside[0]) == zero) if n_inside == 1 else len(inside) >= n_inside, \
            (spec, len(inside))
        assert (rgb[~covered] == grey).all()
        png = np.asarray(Image.open(out / f"{spec}-error.png").convert("RGB"))
        n_zero[spec] = int((png == zero).all(axis=-1).sum())
    # and the PNGs show them: the zero colour fills the teapot (enlarged by the figure) only in phong's
    assert n_zero["phong"] > covered.sum() and n_zero["gouraud"] < 0.7 * n_zero["phong"], n_zero


def test_angle_maps_use_a_labelled_log_scale(report):
    """binary's 5-degree worst and a tenth of a degree must not look alike (they did on a linear 0..max)."""
    cmp, out, _ = report
    data = json.loads((out / "metrics.json").read_text())
    top = max(m["angle_max_deg"] for m in data["methods"].values() if m["angle_max_deg"] is not None)
    scale = HeatScale.log_degrees(top)
    assert data["angle_scale"] == {"log": True, "vmin_deg": 0.01, "vmax_deg": scale.vmax} and scale.vmax >= top
    assert [t for _, t in scale.tick_labels()][:3] == ["0.01°", "0.1°", "1°"]
    c = scale.colour(np.array([[0.0, 0.01, 0.1, 0.5, 5.0]]))[0].astype(int)
    assert (c[0] == c[1]).all()  # zero takes the floor's colour
    assert min(np.abs(c[i + 1] - c[i]).sum() for i in range(1, 4)) > 60  # each step a clearly other colour
    lin = HeatScale.linear(5.0, "viridis").colour(np.array([[0.01, 0.1]]))[0].astype(int)
    assert np.abs(lin[1] - lin[0]).sum() < 20  # what a linear scale made of them
    assert "logarithmic scale" in (out / "index.html").read_text()


def test_each_method_gets_the_crop_of_its_own_worst_pixel(report):
    cmp, out, _ = report
    grid = cmp.grid_image()
    data = json.loads((out / "metrics.json").read_text())["grid"]
    assert set(grid.boxes) == set(_methods()) - {"phong"}
    for spec, (x0, y0, x1, y1) in grid.boxes.items():
        err = cmp.error_map(spec)
        peak = float(err.max())
        ys, xs = np.nonzero(err == peak)
        assert any(x0 <= x < x1 and y0 <= y < y1 for x, y in zip(xs, ys)), spec  # its worst pixel is in it
        assert data["crop_windows"][spec] == [x0, y0, x1, y1] and data["worst_pixels"][spec][2] == peak
    # the methods' windows are not all one window (the old grid gave every method Gouraud's)
    assert len({b for b in grid.boxes.values()}) >= 3
    page = (out / "index.html").read_text()
    assert "own worst window" in page


def test_worst_window_holds_an_isolated_peak():
    err = np.zeros((40, 40))
    err[5:15, 5:15] = 3.0  # a broad region of small errors (sum 300) ...
    err[30, 33] = 11.0     # ... and one pixel of the largest error elsewhere
    x0, y0, total, (px, py, peak) = worst_window(err, np.ones((40, 40), bool), 8)
    assert (px, py, peak) == (33, 30, 11.0) and x0 <= 33 < x0 + 8 and y0 <= 30 < y0 + 8 and total == 11.0
    x0, y0, total, _ = worst_window(np.zeros((40, 40)), np.ones((40, 40), bool), 8)
    assert total == 0.0 and (x0, y0) == (15, 15)  # centred on the covered pixels


def test_html_escapes_method_and_scene_strings(tmp_path):
    d = default_scene_dict()
    d["image"].update(width=48, height=48)
    d["mesh"] = {"primitive": "sphere", "subdivisions": 2}
    scene_file = tmp_path / "evil<script>alert(1)<b>.json"
    scene_file.write_text(json.dumps(d))
    cmp = compare_methods(scene_file, ["gouraud", "phong"], ops=False, progress=False)
    evil = "<script>alert('x')</script>"
    cmp.frames[evil] = cmp.frames.pop("gouraud")
    cmp.metrics[evil] = cmp.metrics.pop("gouraud")
    page = cmp.to_html(tmp_path / "out").read_text()
    assert page.count("<script>") == 1  # only the page's own sort script
    assert "alert(1)" in page and "evil&lt;script&gt;alert(1)&lt;b&gt;.json" in page
    assert "&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;" in page  # the template's autoescape (markupsafe)
    for f in (tmp_path / "out").iterdir():
        assert SAFE.match(f.name), f.name
    assert "<img" in cmp._repr_html_() and "<script>alert" not in cmp._repr_html_()


def test_bench_table_and_plot(report, tmp_path):
    from shadelab.bench import SCHEMA

    cmp, _, _ = report
    bench = tmp_path / "bench.json"
    plot = tmp_path / "plot.png"
    Image.new("RGB", (20, 10), (1, 2, 3)).save(plot)
    # the `shadelab bench --json` layout: machine + one table of cases per suite
    bench.write_text(json.dumps({"schema": SCHEMA, "machine": {"cpu_model": "<i>TestCPU</i>", "cores": 2},
                                 "suites": {"frame": {"unit": "ms/frame", "cases": [
                                     {"group": "teapot", "label": "phong", "median": 31.25, "samples": [1, 2],
                                      "ratio": 1.5, "ratio_to": "phong-scalar"}]}}}))
    page = cmp.to_html(tmp_path / "b", bench=bench, bench_plot=plot).read_text()
    assert 'id="bench"' in page and "31.25" in page and "phong-scalar" in page and "[1, 2]" not in page
    assert "&lt;i&gt;TestCPU&lt;/i&gt;" in page
    assert page.count("data:image/png;base64,") >= len(cmp.frames) + 2
    # any other JSON (a scene file, say) is refused with the file's name, never shown raw
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(default_scene_dict()))
    with pytest.raises(ShadelabError, match="scene.json is not a shadelab bench report"):
        cmp.to_html(tmp_path / "b3", bench=scene)


# --------------------------------------------------------------------------- compare --animate

ANIM_FRAMES = 8
VIDEO_PROBE = """<script>(function () { var v = document.querySelector('video');
function done() { document.title = 'video:' + v.videoWidth + 'x' + v.videoHeight + ':' + v.readyState; }
if (v.readyState >= 2) done(); v.addEventListener('loadeddata', done);
v.addEventListener('error', function () { document.title = 'video-error:' + (v.error && v.error.code); });
})();</script></body>"""


@pytest.fixture(scope="module")
def animated(tmp_path_factory):
    out = tmp_path_factory.mktemp("animated") / "cmp"
    r = subprocess.run([sys.executable, "-m", "shadelab", "compare", "-m", "gouraud,phong,binary:k=2", "--width",
                        "64", "--height", "64", "--animate", "--frames", str(ANIM_FRAMES), "--no-ops", "-o", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return out, r


def _video_frames(data: bytes, tmp_path) -> np.ndarray:
    import imageio.v3 as iio

    f = tmp_path / "v.mp4"
    f.write_bytes(data)
    return np.stack(list(iio.imiter(f, plugin="FFMPEG")))


def test_compare_animate_page_video_plot_and_temporal_columns(animated, tmp_path):
    out, r = animated
    page = (out / "index.html").read_text()
    data = json.loads((out / "metrics.json").read_text())
    anim = data["animation"]
    assert anim["frames"] == ANIM_FRAMES and anim["motion"] == "light" and anim["file"] == "animation.mp4"
    # the page's video is the file beside it, and it decodes to every frame at the tiled size
    uris = re.findall(r'<video[^>]+src="data:video/mp4;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(uris) == 1
    embedded = base64.b64decode(uris[0])
    assert embedded == (out / "animation.mp4").read_bytes()
    w, h = anim["tiled_size"]
    assert _video_frames(embedded, tmp_path).shape == (ANIM_FRAMES, h, w, 3)
    # the error-over-frames plot, and the temporal columns filled from the animation's metrics
    assert (out / "frames.png").is_file() and 'alt="error over frames"' in page
    for col in ("temporal mean", "temporal p99", "pops"):
        assert f">{col}</th>" in page
    for spec in ("gouraud", "binary:k=2"):
        m = data["methods"][spec]
        assert m["pops"] is not None and len(m["max_levels_per_frame"]) == ANIM_FRAMES
    assert data["methods"]["gouraud"]["temporal_mean"] > data["methods"]["binary:k=2"]["temporal_mean"]
    assert data["methods"]["phong"]["pops"] == 0
    assert "temporal mean" in r.stdout and "pops" in r.stdout


def test_compare_animate_page_in_chromium(animated, tmp_path):
    exe = chromium()
    out, _ = animated
    shot = tmp_path / "page.png"
    base = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
    subprocess.run(base + ["--window-size=1200,2400", f"--screenshot={shot}", (out / "index.html").as_uri()],
                   capture_output=True, timeout=120)
    img = np.asarray(Image.open(shot).convert("RGB"))
    assert img.std() > 20  # not blank
    assert (img == FRAME_RGB).all(axis=-1).sum() > 1000  # the grid's frame is drawn
    # Chromium decodes the embedded video: a copy of the page with a probe that names the video's size
    probe = out / "probe.html"
    probe.write_text((out / "index.html").read_text().replace("</body>", VIDEO_PROBE))
    r = subprocess.run(base + ["--autoplay-policy=no-user-gesture-required", "--virtual-time-budget=10000",
                               "--dump-dom", probe.as_uri()], capture_output=True, text=True, timeout=120)
    probe.unlink()
    w, h = json.loads((out / "metrics.json").read_text())["animation"]["tiled_size"]
    title = re.search(r"<title>(.*?)</title>", r.stdout)
    assert title and title.group(1).startswith(f"video:{w}x{h}:"), (title and title.group(1), r.stderr[-500:])


def test_compare_frames_without_animate_is_exit_2(tmp_path):
    r = subprocess.run([sys.executable, "-m", "shadelab", "compare", "--frames", "10", "-o", str(tmp_path / "c")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 2 and r.stderr.strip() == "shadelab: error: --frames goes with --animate"
    r = subprocess.run([sys.executable, "-m", "shadelab", "compare", "--animate", "--frames", "1", "-o",
                        str(tmp_path / "c")], capture_output=True, text=True, timeout=600)
    assert r.returncode == 2 and "--frames: must be an integer in 2..10000, got 1" in r.stderr
    assert not (tmp_path / "c").exists()


# --------------------------------------------------------------------------- the page at common widths

WIDE_METHODS = "gouraud,phong,phong-scalar,binary:k=5,tail=exact,divisor=shared,layout=soa,equal-angle:k=2"


@pytest.fixture(scope="module")
def wide(tmp_path_factory):
    """The widest table the compare page makes: long specs, the ops columns and the temporal ones."""
    out = tmp_path_factory.mktemp("wide") / "cmp"
    r = subprocess.run([sys.executable, "-m", "shadelab", "compare", "-m", WIDE_METHODS, "--width", "48",
                        "--height", "48", "--animate", "--frames", "3", "-o", str(out)],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    return out


def test_compare_tables_fit_the_page_at_1280_and_1920_px(wide, tmp_path):
    from conftest import table_overflow

    page = (wide / "index.html").read_text()
    assert ">ops/px NLV</th>" in page and ">pops</th>" in page  # the widest table is there
    got = table_overflow(wide / "index.html", shots=tmp_path)
    assert got == {1280: [], 1920: []}, got


def test_grid_captions_are_whole(wide):
    """grid.png's captions wrap instead of ending in "...": every line fits its column and together
    they are the whole text; no double space in "phong (reference)"."""
    from PIL import Image, ImageDraw

    from shadelab.report import compare_methods
    from shadelab.report.fonts import font

    cmp = compare_methods(default_scene().with_image_size(48, 48), WIDE_METHODS, reference="phong",
                          progress=False, ops=False)
    grid = cmp.grid_image()
    draw = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    assert grid.captions["phong"]["title"] == ["phong (reference)"]
    spec = "binary:k=5,tail=exact,divisor=shared,layout=soa"
    assert len(grid.captions[spec]["title"]) > 1  # the long spec wrapped
    for s, caps in grid.captions.items():
        for kind, lines in caps.items():
            f = font(16, bold=True) if kind == "title" else font(12)
            for line in lines:
                assert "…" not in line and draw.textlength(line, font=f) <= grid.column_width, (s, kind, line)
        x0, y0, x1, y1 = grid.boxes.get(s, (0, 0, 0, 0))
        if s in grid.boxes:
            assert "".join(caps["crop"]).replace(" ", "").startswith(f"itsworstwindow{grid.crop_scale}x:"
                                                                      f"({x0},{y0})-({x1},{y1}),")
        title = s + (" (reference)" if s == "phong" else "")
        assert "".join(caps["title"]).replace(" ", "") == title.replace(" ", ""), caps["title"]


def test_compare_again_removes_only_its_own_stale_files(tmp_path):
    """A second `compare -o DIR` with other methods removes the first run's PNGs (its manifest lists them),
    and nothing it did not write or that was changed since."""
    out = tmp_path / "cmp"
    base = [sys.executable, "-m", "shadelab", "compare", "--width", "32", "--height", "32", "--no-ops", "-o", str(out)]
    r = subprocess.run(base + ["-m", "gouraud,phong,phong-scalar"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    first = {p.name for p in out.iterdir()}
    assert {"gouraud.png", "phong-scalar.png", "phong-scalar-angle.png", "manifest.json"} <= first
    manifest = json.loads((out / "manifest.json").read_text())["files"]
    assert set(manifest) == first - {"manifest.json"}
    (out / "mine.png").write_bytes(b"not the report's")              # the user's own file
    (out / "phong-scalar-error.png").write_bytes(b"edited since")    # the report's, changed by the user
    r = subprocess.run(base + ["-m", "gouraud,phong"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    now = {p.name for p in out.iterdir()}
    assert "phong-scalar.png" not in now and "phong-scalar-angle.png" not in now  # stale: removed
    assert {"mine.png", "phong-scalar-error.png"} <= now                          # not the report's to remove
    assert {"gouraud.png", "phong.png", "index.html", "metrics.json", "grid.png"} <= now
    assert set(json.loads((out / "manifest.json").read_text())["files"]) == now - {"manifest.json", "mine.png",
                                                                                    "phong-scalar-error.png"}
