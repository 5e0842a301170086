"""Visibility compiled once and kept between frames; each method a small kernel of its own.

The software backend draws a frame in two passes, visibility (`raster.visibility`, a `BandSpans` record)
and shading (`backends.software.band`), both compiled once for every method: the method's batch loop is a
function value (`spans.dispatch`). A frame whose geometry is the last frame's is only shaded again.
"""
from __future__ import annotations

import numpy as np
import pytest

import shadelab
from shadelab.scene import Scene, default_scene_dict


def small(**changes) -> Scene:
    d = default_scene_dict()
    d["image"] = {"width": 96, "height": 72, "background": [0.1, 0.2, 0.3]}
    d.update(changes)
    return Scene.from_dict(d)


def test_one_compiled_visibility_and_shading_pass_for_every_method():
    """After a process has rendered every registered method (and rasterized bare triangles), the kernels
    of both passes hold one signature each: no method is compiled into them."""
    from shadelab.backends.software.band import run_bands, shade_band
    from shadelab.raster.coverage import rasterize_ids
    from shadelab.raster.visibility import visibility_band
    from shadelab.spans.registry import METHODS

    torus = small(mesh={"primitive": "torus"})
    for name, m in METHODS.items():
        shadelab.render(torus if m.scene_params is not None else small(), name)
    shadelab.render(small(), "binary:k=3,layout=soa")
    shadelab.render(small(), "binary:k=auto")
    rasterize_ids([[[1, 1], [30, 2], [5, 20]]], 32, 24)
    # run_bands is called from Python: its signature is listed whether it was compiled or loaded from the
    # cache; the two passes are called inside it (and visibility in rasterize_ids), so theirs are listed
    # only where this process compiled them
    assert len(run_bands.signatures) == 1, run_bands.signatures
    assert len(visibility_band.signatures) <= 1, visibility_band.signatures
    assert len(shade_band.signatures) <= 1, shade_band.signatures


def test_binary_compiles_only_the_loop_its_parameters_select():
    from shadelab.spans.dispatch import fill_function, variant_of
    from shadelab.spans.registry import parse_method

    assert variant_of(parse_method("binary:k=2")) == "small"
    assert variant_of(parse_method("binary:k=2,tail=exact")) == "small"
    assert variant_of(parse_method("binary:k=5")) == "general"
    assert variant_of(parse_method("binary:k=2,layout=soa")) == "soa"
    assert variant_of(parse_method("binary:k=auto")) == "auto"
    assert variant_of(parse_method("binary:k=auto,layout=soa")) == "auto-soa"
    # one compiled loop per variant, shared by the specs that select it
    assert fill_function("binary:k=1") is fill_function("binary:k=2,divisor=shared")
    assert fill_function("binary:k=1") is not fill_function("binary:k=3")


def test_a_frame_of_the_same_geometry_is_only_shaded_again():
    """compare, animate and the viewer draw several methods of one view: the second and later frames
    reuse the first one's visibility (no visibility time) and equal frames drawn from scratch."""
    sc = small()
    with shadelab.Renderer(sc) as r:
        a = r.render("phong")
        vis = r.backend.visibility()
        assert vis is not None and a.stats.thread_seconds.visibility > 0
        frames = {m: r.render(m) for m in ("gouraud", "flat", "binary:k=2", "phong")}
        assert r.backend.visibility() is vis
        # another light or viewer: the same visibility
        lit = r.render("phong", scene=sc.with_changes(viewer="infinite", lights=[
            {"type": "directional", "direction": [0.3, -1, -1]}]))
        assert r.backend.visibility() is vis
        # another camera: visibility again
        moved = r.render("phong", scene=sc.with_camera(eye=[0.3, 0.5, 3.2]))
        assert r.backend.visibility() is not vis
    for m, f in frames.items():
        assert f.stats.thread_seconds.visibility == 0.0
        fresh = shadelab.render(sc, m)
        assert np.array_equal(f.rgb8(), fresh.rgb8()), m
        assert np.array_equal(f.depth, fresh.depth) and np.array_equal(f.mask, fresh.mask), m
    assert np.array_equal(lit.rgb8(), shadelab.render(lit_scene(sc), "phong").rgb8())
    assert np.array_equal(moved.depth, shadelab.render(sc.with_camera(eye=[0.3, 0.5, 3.2]), "phong").depth)


def test_whole_frames_when_asked():
    """Renderer(reuse_visibility=False), as the frame benchmarks use it: every frame draws visibility."""
    with shadelab.Renderer(small(), reuse_visibility=False) as r:
        r.render("phong")
        first = r.backend.visibility()
        f = r.render("gouraud")
        assert r.backend.visibility() is not first and f.stats.thread_seconds.visibility > 0


def lit_scene(sc):
    return sc.with_changes(viewer="infinite", lights=[{"type": "directional", "direction": [0.3, -1, -1]}])


def test_reused_visibility_into_a_reused_frame_after_another_view():
    """out= frames drawn alternately from two views and two methods stay equal to fresh frames (the
    depth and extents of a reused buffer and of the kept visibility are each the right ones)."""
    sc = small()
    other = sc.with_camera(eye=[-0.6, 0.4, 2.6])
    with shadelab.Renderer(sc) as r:
        f = r.render("phong")
        for view, m in ((other, "gouraud"), (other, "phong"), (sc, "slerp"), (sc, "flat"), (other, "phong")):
            r.render(m, scene=view, out=f)
            fresh = shadelab.render(view, m)
            assert np.array_equal(f.rgb8(), fresh.rgb8()) and np.array_equal(f.depth, fresh.depth), (m,)
            assert np.array_equal(f.mask, fresh.mask)


def test_the_viewer_switching_method_on_a_still_camera_does_not_redo_visibility():
    from shadelab.viewer.frames import FrameSource
    from shadelab.viewer.request import parse_view

    src = FrameSource(small())
    base = {"azimuth": 10, "elevation": 5, "width": 96, "height": 72, "view": "shaded"}
    src.render(parse_view({**base, "method": "phong"}))
    vis = src.renderer.backend.visibility()
    src.render(parse_view({**base, "method": "gouraud"}))
    src.render(parse_view({**base, "method": "binary:k=2"}))
    assert src.renderer.backend.visibility() is vis
    src.render(parse_view({**base, "azimuth": 40, "method": "binary:k=2"}))
    assert src.renderer.backend.visibility() is not vis


@pytest.mark.parametrize("spec", ["binary:k=2", "gouraud"])
def test_fill_function_runs_from_python_as_in_the_pass(spec):
    """The function value the pass calls is callable from Python with the same records (the benchmark
    and the tests call it so)."""
    from shadelab.shading.stage import OVERSHOOT
    from shadelab.spans.batch import Scratch, SpanBatch
    from shadelab.spans.dispatch import FILL_SIGNATURE, fill_function
    from shadelab.spans.registry import parse_method

    ms = parse_method(spec)
    fn = fill_function(ms)
    assert fn.signature() == FILL_SIGNATURE
    n = np.array([5, 9], np.int64)
    A0 = np.tile(np.array([[0.2, 0.3, 0.9, 1.0]], np.float32), (2, 1))
    DA = np.full((2, 4), 0.01, np.float32)
    out = np.zeros((3, 1, 14 + OVERSHOOT), np.float32)
    fn(ms.iparams, SpanBatch(2, n, np.array([0, 5], np.int64), np.zeros(2, np.int64), A0, DA), 1, out,
       Scratch(np.zeros((3, 1, 64), np.float32), np.zeros(4, np.float32), np.zeros(4, np.float32)))
    assert np.abs(out[:, 0, :14]).sum() > 0
