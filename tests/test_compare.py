"""`shadelab compare` and `shadelab.report`: metrics.json, heat maps, safe names, escaping, the page in a browser."""
from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from shadelab.errors import MethodSpecError, ShadelabError
from shadelab.report import compare_methods, safe_name
from shadelab.report.grid import FRAME_RGB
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
    from shadelab.cli import _register, app

    _register()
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
