"""Frames that measure the shading: stage times measured inside the band kernel, outputs only where asked.

The stage times are thread times read from the CPU's cycle counter (`shadelab.clock`); these tests check
what they must be whatever the machine's speed: present, positive where work was done, zero where a method
has no such stage, and summing to the kernel's wall time on one thread.
"""
import numpy as np
import pytest

import shadelab
from shadelab import clock
from shadelab.frame import ThreadSeconds

pytestmark = pytest.mark.skipif(not clock.AVAILABLE, reason="no cycle counter read on this processor")


def small(w=160, h=120):
    return shadelab.default_scene().with_image_size(w, h)


def test_counter_calibration_is_plausible():
    s = clock.seconds_per_tick()
    assert 1e-11 < s < 1e-8  # 100 MHz .. 100 GHz


def test_every_frame_carries_its_stage_times():
    with shadelab.Renderer(small()) as r:
        r.render("phong")  # compile or load
        f = r.render("phong", scene=small().with_camera(eye=[0.2, 0.4, 3.1]))  # another view: visibility again
        again = r.render("gouraud", scene=small().with_camera(eye=[0.2, 0.4, 3.1]))  # the same view: shaded only
    ts = f.stats.thread_seconds
    assert isinstance(ts, ThreadSeconds)
    for name in ("setup", "visibility", "span_setup", "fill", "normalize", "light", "write"):
        assert getattr(ts, name) > 0, name
    assert again.stats.thread_seconds.visibility == 0.0 and again.stats.thread_seconds.write > 0
    assert ts.method == pytest.approx(ts.fill + ts.normalize + ts.light)
    assert f.stats.method_ns_per_px == pytest.approx(ts.method * 1e9 / f.stats.pixels_shaded)
    d = f.stats.to_dict()
    assert d["method_ns_per_px"] == f.stats.method_ns_per_px and d["thread_seconds"]["method"] == ts.method


def test_stage_times_add_up_to_the_kernel_on_one_thread():
    """On one thread the band kernel's stages cover its whole run: their sum is the kernel's wall time
    (less the parallel loop's own overhead), never more."""
    sc = small(320, 240)
    with shadelab.Renderer(sc, threads=1) as r:
        r.render("phong")
        ratios = []
        for _ in range(5):
            f = r.render("phong")
            ts = f.stats.thread_seconds
            inside = ts.visibility + ts.span_setup + ts.method + ts.write
            ratios.append(inside / f.stats.seconds.raster_shade)
    assert 0.6 < np.median(ratios) <= 1.05, ratios


def test_colour_methods_have_no_normalisation_or_lighting_stage():
    with shadelab.Renderer(small()) as r:
        for m in ("gouraud", "flat"):
            ts = r.render(m).stats.thread_seconds
            assert ts.fill > 0 and ts.normalize == 0 and ts.light == 0, m


def test_phong_scalar_costs_more_of_its_own_time_than_phong():
    """The normalization suite measures phong-scalar 1.6-2x phong; the in-frame method time must see the
    same order (the frame's wall time, mostly the rasterizer, did not). At 320x240 the rows are short and
    the counter's reads around each row's steps weigh as much as the work (the CI run saw 0.94x there);
    at 800x600 a row's spans carry ~3x the pixels."""
    sc = small(800, 600)
    with shadelab.Renderer(sc, threads=1) as r:
        own = {m: [] for m in ("phong", "phong-scalar")}
        for m in own:
            r.render(m)
        for _ in range(7):
            for m in own:
                own[m].append(r.render(m).stats.method_ns_per_px)
    assert np.median(own["phong-scalar"]) > 1.1 * np.median(own["phong"]), own


def test_timers_off_gives_the_same_image_and_no_times():
    from shadelab.backends.software import SoftwareBackend
    from shadelab.mesh import load_mesh

    sc = small()
    mesh = load_mesh(sc.mesh, sc.normals)
    on = SoftwareBackend(timed=True).render(sc, "phong", mesh)
    off = SoftwareBackend(timed=False).render(sc, "phong", mesh)
    assert off.stats.thread_seconds is None and off.stats.method_ns_per_px is None
    assert np.array_equal(on.color, off.color) and np.array_equal(on.normal, off.normal)


def test_image_only_frames_write_no_normals_and_the_same_image():
    sc = small()
    full = shadelab.render(sc, "phong")
    img = shadelab.render(sc, "phong", outputs=("color", "depth"))
    assert np.array_equal(full.color, img.color) and np.array_equal(full.depth, img.depth)
    assert np.array_equal(full.mask, img.mask) and not img.normal.any() and full.normal.any()


def test_reused_frame_switching_outputs_equals_fresh_frames():
    """A frame drawn without normals leaves its normal buffer alone; the next draw that asks for normals
    must still give every pixel's normal exactly as a fresh frame."""
    base = small(96, 80)
    views = [base, base.with_camera(eye=[0.12, 0.3, 1.6]), base.with_camera(eye=[0.12, 0.4, 6.0]), base]
    seq = [None, ("color",), None, ("color", "depth"), ("color", "normal"), None]
    with shadelab.Renderer(base) as r:
        frame = None
        for i, outputs in enumerate(seq):
            sc = views[i % len(views)]
            frame = r.render("phong", scene=sc, out=frame, outputs=outputs)
            fresh = r.render("phong", scene=sc)
            assert np.array_equal(frame.color, fresh.color) and np.array_equal(frame.mask, fresh.mask)
            if outputs is None or "normal" in outputs:
                assert np.array_equal(frame.normal, fresh.normal), i


@pytest.mark.parametrize("bad", [("normal",), ("color", "alpha"), 5])
def test_bad_outputs_name_the_argument(bad):
    with pytest.raises(ValueError, match="^outputs: "):
        shadelab.render(small(), "phong", outputs=bad)


def test_flat_lights_only_the_faces_of_drawable_triangles():
    """flat lights faces in setup; a view that sees nothing lights nothing (it used to light every face),
    and the image of a normal view is unchanged."""
    from shadelab.backends.software import frame_geometry
    from shadelab.mesh import load_mesh
    from shadelab.mesh.order import draw_mesh
    from shadelab.shading.lighting import lighting_for
    from shadelab.spans.registry import Inputs

    sc = small()
    mesh = draw_mesh(load_mesh(sc.mesh, sc.normals))
    away = sc.with_camera(eye=[40.0, 0.0, 0.0], target=[80.0, 0.0, 0.0])
    geo, _ = frame_geometry(away, mesh, Inputs.FACE, lighting_for(away), 160, 120)
    assert not geo.face_color.any()
    geo, setup = frame_geometry(sc, mesh, Inputs.FACE, lighting_for(sc), 160, 120)
    live = setup.box[:, 0] <= setup.box[:, 1]
    lit = geo.face_color.any(axis=1)
    assert lit[geo.tri_face[live]].mean() > 0.9 and lit.sum() < mesh.faces.shape[0]


def test_cli_render_prints_the_method_time(tmp_path):
    import json
    import subprocess
    import sys

    out = tmp_path / "t.png"
    js = tmp_path / "s.json"
    p = subprocess.run([sys.executable, "-m", "shadelab", "render", "--width", "96", "--height", "64",
                        "--repeat", "2", "-o", str(out), "--stats-json", str(js)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "ns/px (fill + normalise + light)" in p.stdout
    d = json.loads(js.read_text())
    assert d["method_ns_per_px"] > 0 and d["thread_seconds"]["light"] > 0
    assert d["repeat"]["method_ns_per_px_median"] > 0
