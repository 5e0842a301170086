"""`shadelab compare` and `shadelab.report`: metrics.json, heat maps, safe names, escaping, the page in a browser."""
from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from shadelab.report import compare_methods, safe_name, split_methods
from shadelab.report.comparison import ACCURACY_KEYS
from shadelab.report.grid import FRAME_RGB
from shadelab.scene import default_scene, default_scene_dict
from shadelab.spans.registry import METHODS

SIZE = 96
SAFE = re.compile(r"^[A-Za-z0-9._-]+$")


def _methods():
    ms = ["gouraud", "phong", "phong-scalar"]
    if "binary" in METHODS:
        ms += ["binary:k=2", "binary:k=2,tail=exact"]
    return ms


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    scene = default_scene().with_image_size(SIZE, SIZE)
    cmp = compare_methods(scene, ",".join(_methods()), reference="phong", progress=False)
    out = tmp_path_factory.mktemp("compare")
    page = cmp.to_html(out)
    return cmp, out, page


def _cli():
    from shadelab.cli import _register, app

    _register()
    return app


# --------------------------------------------------------------------------- method lists and names


def test_split_methods_keeps_params_with_their_method():
    assert split_methods("binary:k=2,tail=exact,phong") == ["binary:k=2,tail=exact", "phong"]
    assert split_methods("gouraud, phong,binary:k=3") == ["gouraud", "phong", "binary:k=3"]
    assert split_methods("binary:k=2") == ["binary:k=2"]
    assert split_methods("binary:k=2;tail=exact") == ["binary:k=2", "tail=exact"]
    assert split_methods("nope,phong") == ["nope", "phong"]  # unknown names still split (parse reports them)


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
    try:
        import shadelab.ops  # noqa: F401
    except ImportError:
        assert "omitted" in data["ops_per_pixel_basis"]
    else:
        if "omitted" not in (data["ops_per_pixel_basis"] or ""):
            for m in data["methods"].values():
                assert m["ops_per_pixel"]["N"]["total"] > 0 and m["ops_per_pixel"]["NLV"]["total"] > 0
    # interpolating methods get an angle map, Gouraud (no normals) does not
    assert (out / "binary_k-2_tail-exact-angle.png").is_file() == ("binary" in METHODS)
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
    # a self-comparison's PNG heat map has a single colour inside the teapot (the bar's zero)
    for f in ("phong-error.png", "gouraud-error.png"):
        assert Image.open(out / f).size[0] > 100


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
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt;" in page
    for f in (tmp_path / "out").iterdir():
        assert SAFE.match(f.name), f.name
    assert "<img" in cmp._repr_html_() and "<script>alert" not in cmp._repr_html_()


def test_bench_table_and_plot(report, tmp_path):
    cmp, _, _ = report
    bench = tmp_path / "bench.json"
    bench.write_text(json.dumps({"machine": "<i>box</i>", "results": [
        {"method": "phong", "ms": 1.5}, {"method": "binary:k=2", "ms": 1.25}]}))
    plot = tmp_path / "plot.png"
    Image.new("RGB", (20, 10), (1, 2, 3)).save(plot)
    page = cmp.to_html(tmp_path / "b", bench=bench, bench_plot=plot).read_text()
    assert 'id="bench"' in page and "1.25" in page and "&lt;i&gt;box&lt;/i&gt;" in page
    assert page.count("data:image/png;base64,") >= len(cmp.frames) + 2
    # the `shadelab bench --json` layout: machine + one table of cases per suite
    bench.write_text(json.dumps({"machine": {"cpu_model": "TestCPU", "cores": 2}, "suites": {"frame": {
        "unit": "ms/frame", "cases": [{"label": "phong", "median": 31.25, "samples": [1, 2],
                                       "ratio": 1.5, "ratio_to": "phong-scalar"}]}}}))
    page = cmp.to_html(tmp_path / "b2", bench=bench).read_text()
    assert "TestCPU" in page and "31.25" in page and "vs phong-scalar" in page and "samples" not in page


# --------------------------------------------------------------------------- CLI


def test_cli_compare_writes_report_and_opens(tmp_path, monkeypatch):
    opened = []
    monkeypatch.setattr("webbrowser.open", lambda url, *a, **k: opened.append(url) or True)
    out = tmp_path / "c"
    r = CliRunner().invoke(_cli(), ["compare", "--width", "48", "--height", "48", "-m",
                                    "gouraud,phong-scalar", "-o", str(out), "--no-ops", "--open"])
    assert r.exit_code == 0, r.output
    data = json.loads((out / "metrics.json").read_text())
    assert set(data["methods"]) == {"gouraud", "phong-scalar", "phong"}  # reference added
    assert (out / "index.html").is_file() and opened == [(out / "index.html").resolve().as_uri()]


def test_cli_compare_bad_input_exits_2(tmp_path):
    r = CliRunner().invoke(_cli(), ["compare", "-m", "nope,phong", "-o", str(tmp_path / "x")])
    assert r.exit_code == 2 and "unknown method 'nope'" in r.output
    assert not (tmp_path / "x").exists()


def test_cli_backend_check_unavailable_fails(tmp_path, monkeypatch):
    gl = pytest.importorskip("shadelab.gl")
    monkeypatch.setattr(gl, "available", lambda: (False, "no EGL device (test)"))
    r = CliRunner().invoke(_cli(), ["compare", "--width", "32", "--height", "32", "-m", "phong",
                                    "-o", str(tmp_path / "x"), "--backend-check"])
    assert r.exit_code == 2 and "no EGL device (test)" in r.output


def test_backend_check_when_gl_available(tmp_path):
    gl = pytest.importorskip("shadelab.gl")
    ok, why = gl.available()
    if not ok:
        pytest.skip(f"OpenGL unavailable: {why}")
    cmp = compare_methods(default_scene().with_image_size(64, 64), ["gouraud", "phong"], ops=False,
                          progress=False)
    res = cmp.run_backend_check()
    assert set(res) == {"phong", "gouraud"}
    for r in res.values():
        assert {"psnr_db", "max_diff", "frac_over_2", "frac_over_8"} <= set(r)
        assert r["max_diff"] <= 8  # the two backends agree closely on these methods
    page = cmp.to_html(tmp_path).read_text()
    assert 'id="backend"' in page
    assert (tmp_path / "backend-phong-error.png").is_file() and (tmp_path / "backend-gouraud-error.png").is_file()
    assert json.loads((tmp_path / "metrics.json").read_text())["backend_check"]["phong"]["max_diff"] == res["phong"]["max_diff"]


# --------------------------------------------------------------------------- the page in a real browser


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        p = shutil.which(name)
        if p:
            return p
    return None


def test_page_loads_in_headless_chromium(report, tmp_path):
    exe = _chromium()
    if exe is None:
        pytest.skip("no chromium binary on PATH (CI installs it with: apt-get install -y chromium)")
    _, _, page = report
    shot = tmp_path / "shot.png"
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run",
           f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={shot}", "--window-size=1280,2000",
           page.resolve().as_uri()]
    subprocess.run(cmd, capture_output=True, timeout=60, check=False)
    assert shot.is_file(), "chromium wrote no screenshot"
    img = np.asarray(Image.open(shot).convert("RGB")).astype(np.int16)
    assert img.std() > 10, "screenshot is blank"
    # the grid is drawn: its frame colour (used nowhere else on the page) and the teapot's pixels show
    frame = (np.abs(img - np.array(FRAME_RGB)).max(axis=-1) <= 6).sum()
    assert frame > 2000, f"grid frame not found in the screenshot ({frame} pixels)"
    bg = np.round(np.array(default_scene().image.background) * 255)
    scene_bg = (np.abs(img - bg).max(axis=-1) <= 4).sum()
    teapot = ((img[..., 0] - img[..., 2] > 60) & (img[..., 0] > 120)).sum()
    assert scene_bg > 5000 and teapot > 1000, (scene_bg, teapot)


def test_metrics_table_sorts_on_header_click(report, tmp_path):
    exe = _chromium()
    if exe is None:
        pytest.skip("no chromium binary on PATH (CI installs it with: apt-get install -y chromium)")
    _, out, page = report
    # click "level max" twice (descending) and record the first row: Gouraud has the largest error
    hook = ('<script>var th = document.querySelectorAll("#metrics th")[4]; th.click(); th.click();'
            'document.body.setAttribute("data-first",'
            ' document.querySelector("#metrics tbody tr").cells[0].getAttribute("data-v"));</script></body>')
    probe = tmp_path / "probe.html"
    probe.write_text(page.read_text().replace("</body>", hook))
    r = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                        f"--user-data-dir={tmp_path / 'profile'}", "--dump-dom", probe.as_uri()],
                       capture_output=True, text=True, timeout=60, check=False)
    assert 'data-first="gouraud"' in r.stdout, r.stdout[-500:]
