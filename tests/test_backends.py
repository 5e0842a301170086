"""The backend contract: every backend returns the same Frame with the same FrameStats, through the API and
through the CLI (render, --repeat, --stats-json, an unsupported method)."""
from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import shadelab
from shadelab.backends import BACKENDS, get_backend
from shadelab.errors import ShadelabError
from shadelab.frame import FrameStats, StageSeconds

from conftest import gl_status, need

SIZE = (64, 48)


@pytest.fixture(params=list(BACKENDS))
def backend(request):
    if request.param == "opengl":
        ok, why = gl_status()
        need("gl", ok, why)
    return request.param


def _scene():
    return shadelab.default_scene().with_image_size(*SIZE)


def test_registry_lists_both_backends():
    assert set(BACKENDS) == {"software", "opengl"}
    with pytest.raises(ShadelabError, match="backend: must be one of"):
        get_backend("vulkan")


@pytest.mark.parametrize("method", ["phong", "gouraud"])
def test_api_frame_and_stats_have_one_meaning(backend, method):
    f = shadelab.render(_scene(), method, backend=backend)
    s = f.stats
    assert isinstance(s, FrameStats) and isinstance(s.seconds, StageSeconds)
    assert [fl.name for fl in dataclasses.fields(s)] == [fl.name for fl in dataclasses.fields(FrameStats)]
    assert s.backend == backend and s.method == method and (s.width, s.height) == SIZE
    assert f.color.shape == (SIZE[1], SIZE[0], 3) and f.color.dtype == np.float32
    assert f.depth.dtype == np.float32 and f.mask.dtype == bool and f.normal.shape == f.color.shape
    assert s.pixels_shaded == int(f.mask.sum()) > 300
    assert 0 < s.triangles_drawn < s.triangles
    assert s.seconds.total >= s.seconds.raster_shade > 0 and s.seconds.load > 0
    assert s.device


def test_backends_agree_on_what_they_count():
    ok, why = gl_status()
    need("gl", ok, why)
    sw = shadelab.render(_scene(), "phong")
    gl = shadelab.render(_scene(), "phong", backend="opengl")
    assert sw.stats.triangles == gl.stats.triangles
    assert abs(sw.stats.pixels_shaded - gl.stats.pixels_shaded) <= 3
    assert abs(sw.stats.triangles_drawn - gl.stats.triangles_drawn) <= 3


def test_renderer_reuses_buffers(backend):
    with shadelab.Renderer(_scene(), backend=backend) as r:
        a = r.render("phong")
        ptr = a.color.ctypes.data
        b = r.render("phong", out=a)
        assert b is a and a.color.ctypes.data == ptr and b.stats.seconds.load == 0.0
        other = r.render("gouraud", scene=_scene().with_camera(eye=[0.5, 1.5, 3.0]))
        assert not np.array_equal(other.mask, a.mask)
        with pytest.raises(ShadelabError, match="one mesh"):
            r.render("phong", scene=shadelab.Scene.from_dict({**_scene().to_dict(), "mesh": {"primitive": "sphere"}}))
        with pytest.raises(ShadelabError, match="out: the frame is"):
            r.render("phong", scene=_scene().with_image_size(32, 32), out=a)


def test_unsupported_method_is_refused(gl):
    with pytest.raises(shadelab.MethodSpecError, match="the opengl backend has only phong, gouraud"):
        shadelab.render(_scene(), "binary:k=2", backend="opengl")


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "shadelab", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600)


def test_cli_render_repeat_and_stats_json(backend, tmp_path):
    out, js = tmp_path / "f.png", tmp_path / "s.json"
    r = run_cli("render", "--backend", backend, "-m", "phong", "--width", "64", "--height", "48", "--repeat", "3",
                "-o", str(out), "--stats-json", str(js))
    assert r.returncode == 0, r.stderr
    assert f"phong [{backend}]: 64x48" in r.stdout and "median of 3" in r.stdout and out.is_file()
    st = json.loads(js.read_text())
    assert st["backend"] == backend and st["pixels_shaded"] > 300 and st["repeat"]["frames"] == 3
    assert set(st) >= {f.name for f in dataclasses.fields(FrameStats)}


def test_cli_unsupported_method_exits_2(backend, tmp_path):
    if backend == "software":
        r = run_cli("render", "--backend", backend, "-m", "nope", "-o", str(tmp_path / "x.png"))
    else:
        r = run_cli("render", "--backend", backend, "-m", "binary:k=2", "-o", str(tmp_path / "x.png"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert not (tmp_path / "x.png").exists()


def _leaf_keys(d: dict, prefix: str = "") -> set:
    out = set()
    for k, v in d.items():
        out |= _leaf_keys(v, f"{prefix}{k}.") if isinstance(v, dict) else {prefix + k}
    return out


def test_cli_stats_json_has_the_same_keys_for_every_backend(tmp_path):
    """One stats contract (docs/stats.md): `render --stats-json` writes every key for every backend, null
    where the backend cannot measure it (OpenGL: the stage thread times and the method's own time)."""
    ok, why = gl_status()
    need("gl", ok, why)
    got = {}
    for b in BACKENDS:
        js = tmp_path / f"{b}.json"
        r = run_cli("render", "--backend", b, "-m", "phong", "--width", "64", "--height", "48", "--repeat", "1",
                    "-o", str(tmp_path / f"{b}.png"), "--stats-json", str(js))
        assert r.returncode == 0, r.stderr
        got[b] = json.loads(js.read_text())
    keys = {b: _leaf_keys(d) for b, d in got.items()}
    assert keys["software"] == keys["opengl"], {b: sorted(k ^ keys["software"]) for b, k in keys.items()}
    from shadelab.frame import STATS_KEYS

    assert set(STATS_KEYS) <= keys["software"]
    sw, gl = got["software"], got["opengl"]
    assert all(isinstance(v, float) for v in sw["thread_seconds"].values()) and sw["method_ns_per_px"] > 0
    assert all(v is None for v in gl["thread_seconds"].values())
    assert gl["method_ns_per_px"] is None and gl["raster_ns_per_px"] is None
    assert gl["repeat"]["method_ns_per_px_median"] is None and sw["repeat"]["method_ns_per_px_median"] > 0
    doc = (Path(__file__).resolve().parents[1] / "docs" / "stats.md").read_text()
    assert not [k for k in sorted(keys["software"]) if f"`{k}`" not in doc], "keys docs/stats.md does not name"
