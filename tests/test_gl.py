"""OpenGL cross-check backend (shadelab.backends.opengl): conventions of SCENE.md checked on llvmpipe.

Skipped as a whole when moderngl or a headless EGL driver is missing (the reason says what to install);
with SHADELAB_REQUIRE=gl (or all) in the environment the module fails instead of skipping.
Test geometry is given in image pixel coordinates and mapped to world space through an identity view
(eye at the origin looking down -z), so coverage can be compared with a brute-force rasterizer.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from shadelab.backends.opengl import MAX_LIGHTS, GLRenderer, available, render_gl
from shadelab.errors import MethodSpecError, ShadelabError
from shadelab.frame import to_rgb8
from shadelab.metrics import image_diff

from conftest import REQUIRED, mesh_path

_OK, _WHY = available()
if not _OK and REQUIRED & {"gl", "all"}:   # CI: fail loudly instead of skipping
    raise RuntimeError(f"SHADELAB_REQUIRE asks for OpenGL but {_WHY}")
pytestmark = pytest.mark.skipif(not _OK, reason=_WHY)

from shadelab.mesh import Mesh  # noqa: E402
from shadelab.scene import Camera, ImageSpec, Light, Material, MeshRef, Scene, Transform  # noqa: E402

FOV = 60.0
F = 1.0 / math.tan(math.radians(FOV) / 2.0)


def make_scene(w, h, *, bg=(0.0, 0.0, 0.0), lights=None, material=None, ambient=(0.0, 0.0, 0.0),
               viewer="local", interpolation="perspective"):
    return Scene(
        mesh=MeshRef(path=None, primitive="sphere", params={}),
        transform=Transform(),
        normals="auto",
        camera=Camera(eye=(0.0, 0.0, 0.0), target=(0.0, 0.0, -1.0), up=(0.0, 1.0, 0.0),
                      fov_y_deg=FOV, near=0.1, far=100.0),
        image=ImageSpec(width=w, height=h, background=bg),
        ambient=ambient,
        lights=tuple(lights) if lights is not None else
        (Light(type="directional", position=None, direction=(0.0, 0.0, -1.0), color=(1.0, 1.0, 1.0)),),
        material=material or Material(color=(1.0, 1.0, 1.0), ka=0.0, kd=1.0, ks=0.0, shininess=1.0),
        viewer=viewer,
        interpolation=interpolation,
    )


def world(w, h, xw, yw, depth):
    """World point (identity view) that lands on window pixel coordinates (xw, yw), `depth` in front of the eye."""
    xn = 2.0 * xw / w - 1.0
    yn = 1.0 - 2.0 * yw / h
    a = w / h
    return (xn * depth * a / F, yn * depth / F, -depth)


def make_mesh(w, h, tris, normals=None):
    """tris: list of triangles, each 3 (xw, yw) or (xw, yw, depth) window points."""
    pos, nrm = [], []
    for t, tri in enumerate(tris):
        for k, v in enumerate(tri):
            d = v[2] if len(v) > 2 else 2.0
            pos.append(world(w, h, v[0], v[1], d))
            nrm.append(normals[t][k] if normals is not None else (0.0, 0.0, 1.0))
    faces = np.arange(len(pos), dtype=np.int32).reshape(-1, 3)
    return Mesh(positions=np.array(pos, dtype=np.float64), normals=np.array(nrm, dtype=np.float64),
                faces=faces, name="test")


def reference_coverage(w, h, tri):
    """Brute force: pixel centres (i + 0.5, j + 0.5), row 0 at the top, top-left rule in image terms.

    Vertices must lie on the 1/256 pixel grid (times 512 they are exact integers)."""
    p = np.round(np.asarray([v[:2] for v in tri], dtype=np.float64) * 512).astype(np.int64)
    area = (p[1, 0] - p[0, 0]) * (p[2, 1] - p[0, 1]) - (p[1, 1] - p[0, 1]) * (p[2, 0] - p[0, 0])
    if area == 0:
        return np.zeros((h, w), bool)
    if area < 0:
        p = p[[0, 2, 1]]
    jj, ii = np.mgrid[0:h, 0:w]
    cx, cy = (2 * ii + 1) * 256, (2 * jj + 1) * 256
    inside = np.ones((h, w), bool)
    for e in range(3):
        (x0, y0), (x1, y1) = p[e], p[(e + 1) % 3]
        ev = (x1 - x0) * (cy - y0) - (y1 - y0) * (cx - x0)   # > 0 inside (y down)
        nx, ny = -(y1 - y0), (x1 - x0)                     # inward normal
        top_left = nx > 0 or (nx == 0 and ny > 0)          # left edge, or horizontal top edge
        inside &= (ev > 0) | ((ev == 0) & top_left)
    return inside


def gl_coverage(w, h, tri):
    sc = make_scene(w, h)
    return render_gl(sc, "gouraud", mesh=make_mesh(w, h, [tri])).mask


# --------------------------------------------------------------------------- basics


def test_size_row_order_and_background():
    w, h = 40, 24
    sc = make_scene(w, h, bg=(0.3, 0.3, 0.3))
    tri = [(4.25, 1.0), (30.0, 2.0), (12.0, 10.0)]           # only in the top half (y_ndc > 0)
    f = render_gl(sc, "phong", mesh=make_mesh(w, h, [tri]))
    assert f.color.shape == (h, w, 3) and f.color.dtype == np.float32
    assert f.depth.shape == (h, w) and f.depth.dtype == np.float32
    assert f.mask.shape == (h, w) and f.normal.shape == (h, w, 3)
    rows = np.nonzero(f.mask.any(axis=1))[0]
    assert rows.size and rows.min() >= 1 and rows.max() < h // 2
    assert (f.rgb8()[~f.mask] == 77).all()                      # 0.3 -> 77, float32 as GL
    assert (f.depth[~f.mask] == 1.0).all() and (f.depth[f.mask] < 1.0).all()
    assert np.allclose(np.linalg.norm(f.normal[f.mask], axis=1), 1.0, atol=1e-5)
    assert f.stats.backend == "opengl" and f.stats.triangles == 1 and f.stats.triangles_drawn == 1
    assert f.stats.pixels_shaded == int(f.mask.sum())
    assert f.stats.seconds.total >= f.stats.seconds.raster_shade > 0
    with GLRenderer(make_mesh(w, h, [tri])) as r:
        r.render(sc, "phong")
        assert r.depth_bits == 32


def test_unknown_method_and_too_many_lights():
    sc = make_scene(8, 8)
    mesh = make_mesh(8, 8, [[(1, 1), (7, 1), (1, 7)]])
    with pytest.raises(MethodSpecError, match="phong, gouraud"):
        render_gl(sc, "flat", mesh=mesh)
    many = replace(sc, lights=sc.lights * (MAX_LIGHTS + 1))
    with pytest.raises(ShadelabError, match="lights"):
        render_gl(many, "phong", mesh=mesh)


def _subprocess_env():
    """This environment, with the shadelab being tested first on PYTHONPATH (also when not installed)."""
    import shadelab

    env = dict(os.environ)
    src = str(Path(shadelab.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([src] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env.pop("LP_NUM_THREADS", None)
    return env


def test_import_does_not_load_moderngl():
    code = ("import sys, shadelab, shadelab.backends.opengl; assert 'moderngl' not in sys.modules, "
            "'moderngl imported'")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_subprocess_env())
    assert r.returncode == 0, r.stderr


# --------------------------------------------------------------------------- coverage


def test_ties_on_pixel_centres_top_left():
    w, h = 12, 10
    # rectangle x in [2.5, 8.5], y in [1.5, 6.5]: every edge runs through pixel centres
    a, b, c, d = (2.5, 1.5), (8.5, 1.5), (8.5, 6.5), (2.5, 6.5)
    m = gl_coverage(w, h, [a, b, c]) .astype(int) + gl_coverage(w, h, [a, c, d]).astype(int)
    expect = np.zeros((h, w), int)
    expect[1:6, 2:8] = 1          # top row 1 and left column 2 in; bottom row 6 and right column 8 out
    np.testing.assert_array_equal(m, expect)
    for tri in ([a, b, c], [a, c, d], [a, b, d], [b, c, d]):
        np.testing.assert_array_equal(gl_coverage(w, h, tri), reference_coverage(w, h, tri))


@pytest.mark.parametrize("size", [(32, 16), (31, 15)])   # odd sides need the fractional viewport origin
def test_coverage_matches_brute_force(size):
    w, h = size
    rng = np.random.default_rng(7)
    tris = []
    while len(tris) < 60:
        dx, dy = (int(v) for v in rng.integers(-3, 4, 2))
        if dx == 0 and dy == 0:
            continue
        c0 = np.array([rng.integers(0, w) + 0.5, rng.integers(0, h) + 0.5])
        step = np.array([dx, dy], dtype=np.float64)
        # an edge through pixel centres, its ends far outside the image: it crosses the border
        a = c0 - int(rng.integers(5, 40)) * step
        b = c0 + int(rng.integers(5, 40)) * step
        c = np.round(rng.uniform([-40, -40], [w + 40, h + 40]) * 256) / 256
        tris.append([tuple(a), tuple(b), tuple(c)])
    bad = [i for i, t in enumerate(tris) if not np.array_equal(gl_coverage(w, h, t), reference_coverage(w, h, t))]
    assert not bad, f"{len(bad)} of {len(tris)} triangles differ from the brute-force reference: {bad[:5]}"


def test_triangle_crossing_the_border():
    w, h = 16, 16
    tri = [(-20.5, 3.5), (30.5, 3.5), (5.5, 40.0)]   # top edge on row-3 centres, far past both sides
    cov = gl_coverage(w, h, tri)
    np.testing.assert_array_equal(cov, reference_coverage(w, h, tri))
    assert cov[3].all() and not cov[2].any()


# --------------------------------------------------------------------------- shading


def _blinn(P, N, L, V, lc, m, ambient):
    def nz(v):
        n = np.linalg.norm(v)
        return v / n if n > 0 else v * 0
    N, L, V = nz(N), nz(L), nz(V)
    ndl = N @ L
    spec = 0.0
    if ndl > 0:
        spec = 1.0 if m.shininess == 0 else max(0.0, N @ nz(L + V)) ** m.shininess
    col = np.array(m.color)
    return np.clip(m.ka * np.array(ambient) * col + np.array(lc) * (m.kd * col * max(ndl, 0.0) + m.ks * spec), 0, 1)


@pytest.mark.parametrize("method", ["phong", "gouraud"])
def test_lighting_flat_quad_directional(method):
    w, h = 16, 12
    m = Material(color=(0.8, 0.35, 0.2), ka=0.1, kd=0.7, ks=0.5, shininess=0.0)
    d = np.array([0.3, -0.4, -1.0])
    lights = [Light("directional", None, tuple(d), (1.0, 0.9, 0.8))]
    sc = make_scene(w, h, lights=lights, material=m, ambient=(0.5, 0.6, 0.7), viewer="infinite")
    quad = [[(0, 0), (w, 0), (w, h)], [(0, 0), (w, h), (0, h)]]
    f = render_gl(sc, method, mesh=make_mesh(w, h, quad))
    assert f.mask.all()
    # shininess 0: specular = ks where N·L > 0
    expect = _blinn(None, np.array([0, 0, 1.0]), -d, np.array([0, 0, 1.0]), (1.0, 0.9, 0.8), m, (0.5, 0.6, 0.7))
    diff = np.abs(f.rgb8().astype(int) - to_rgb8(expect).astype(int))
    assert diff.max() <= 1, (f.rgb8()[0, 0], to_rgb8(expect))


@pytest.mark.parametrize("case", ["front", "behind"])
def test_lighting_flat_quad_point_light_local_viewer(case):
    w, h = 24, 16
    depth = 2.0
    if case == "front":
        m = Material(color=(0.8, 0.35, 0.2), ka=0.1, kd=0.7, ks=0.5, shininess=40.0)
        lp, n = (0.4, 0.3, -1.2), (0.0, 0.0, 1.0)
    else:   # normal away from the eye, light behind the quad: N·L > 0 but N·H <= 0; shininess 0 -> ks
        m = Material(color=(0.8, 0.35, 0.2), ka=0.1, kd=0.3, ks=0.4, shininess=0.0)
        lp, n = (0.2, -0.1, -3.0), (0.0, 0.0, -1.0)
    lc = (1.0, 1.0, 1.0)
    sc = make_scene(w, h, lights=[Light("point", lp, None, lc)], material=m, ambient=(1.0, 1.0, 1.0))
    quad = [[(0, 0, depth), (w, 0, depth), (w, h, depth)], [(0, 0, depth), (w, h, depth), (0, h, depth)]]
    f = render_gl(sc, "phong", mesh=make_mesh(w, h, quad, [[n] * 3] * 2))
    assert f.mask.all()
    expect = np.zeros((h, w, 3))
    for j in range(h):
        for i in range(w):
            P = np.array(world(w, h, i + 0.5, j + 0.5, depth))
            expect[j, i] = _blinn(P, np.array(n), np.array(lp) - P, -P, lc, m, (1, 1, 1))
    diff = np.abs(f.rgb8().astype(int) - to_rgb8(expect).astype(int))
    assert diff.max() <= 1
    assert np.ptp(f.rgb8()[..., 0]) > 10     # the lighting really varies across the quad


def test_threads_fixed_by_first_context():
    # a fresh process: nothing may create a context (not even available()) before threads=1
    code = ("import warnings\n"
            "from shadelab.backends.opengl import render_gl\n"
            "from shadelab.scene import default_scene\n"
            "sc = default_scene().with_image_size(16, 16)\n"
            "assert render_gl(sc, 'phong', threads=1).stats.threads == 1\n"
            "with warnings.catch_warnings(record=True) as w:\n"
            "    warnings.simplefilter('always')\n"
            "    f = render_gl(sc, 'phong', threads=2)\n"
            "assert f.stats.threads == 1 and any('new process' in str(x.message) for x in w), w\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_subprocess_env())
    assert r.returncode == 0, r.stderr[-2000:]


def test_depth_ordering_independent_of_draw_order():
    w, h = 16, 16
    near = [(1, 1, 1.5), (15, 1, 1.5), (1, 15, 1.5)]
    far = [(15, 15, 3.0), (1, 3, 3.0), (15, 3, 3.0)]
    up, down = (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)   # near one lit, far one facing away (black)
    sc = make_scene(w, h, bg=(0.0, 0.0, 1.0))
    for tris, nrm in (([near, far], [[up] * 3, [down] * 3]), ([far, near], [[down] * 3, [up] * 3])):
        f = render_gl(sc, "phong", mesh=make_mesh(w, h, tris, nrm))
        both = reference_coverage(w, h, near) & reference_coverage(w, h, far)
        assert both.sum() > 10
        assert (f.rgb8()[both] == 255).all()
        only_far = reference_coverage(w, h, far) & ~reference_coverage(w, h, near)
        assert only_far.any() and (f.rgb8()[only_far] == 0).all()
        assert (f.depth[both] < f.depth[only_far].min()).all()


def _gradient_frames(d0, d1):
    w, h = 32, 32
    lights = [Light("directional", None, (0.0, 0.0, -1.0), (1.0, 1.0, 1.0))]
    quad = [[(2, 2, d0), (30, 2, d1), (30, 30, d1)], [(2, 2, d0), (30, 30, d1), (2, 30, d0)]]
    # normals tilt from facing the light (left side) to grazing (right side): a colour ramp in x
    lit, graze = (0.0, 0.0, 1.0), (1.0, 0.0, 0.05)
    nrm = [[lit, graze, graze], [lit, graze, lit]]
    mesh = make_mesh(w, h, quad, nrm)
    out = {}
    for interp in ("perspective", "affine"):
        sc = make_scene(w, h, lights=lights, interpolation=interp)
        out[interp] = render_gl(sc, "gouraud", mesh=mesh)
    return out


def test_perspective_vs_affine():
    slanted = _gradient_frames(1.0, 5.0)
    assert np.array_equal(slanted["perspective"].mask, slanted["affine"].mask)
    d = np.abs(slanted["perspective"].rgb8().astype(int) - slanted["affine"].rgb8().astype(int))
    assert d.max() >= 20
    flat = _gradient_frames(2.0, 2.0)
    d = np.abs(flat["perspective"].rgb8().astype(int) - flat["affine"].rgb8().astype(int))
    assert d.max() <= 1


def test_renderer_reuse_and_timing():
    w, h = 16, 16
    sc = make_scene(w, h)
    with GLRenderer(make_mesh(w, h, [[(1, 1), (15, 1), (1, 15)]])) as r:
        a, b = r.render(sc, "phong"), r.render(sc, "phong")
        assert np.array_equal(a.color, b.color) and np.array_equal(a.depth, b.depth)
        g = r.render(sc, "gouraud")
        assert np.array_equal(g.mask, a.mask)
        assert r.render(sc, "phong", out=g) is g and np.array_equal(g.color, a.color)
        t = r.time_frames(sc, "gouraud", 3)
        assert len(t) == 3 and all(x > 0 for x in t)
        big = r.render(sc.with_image_size(24, 20), "phong")   # another size: new targets, same mesh
        assert big.color.shape == (20, 24, 3) and big.mask.any()


# --------------------------------------------------------------------------- against shadelab.render


def _mesh_scene(base, path, rotate):
    from shadelab.mesh import load_mesh_file

    mesh = load_mesh_file(path, "auto")
    lo, hi = mesh.bounds()
    s = 1.6 / float(np.max(hi - lo))
    ctr = (lo + hi) / 2.0
    return replace(base, mesh=MeshRef(path=Path(path), primitive=None, params={}),
                   transform=Transform(scale=(s, s, s), rotate_deg=rotate,
                                       translate=tuple(float(v) for v in -s * ctr)))


SCENES = (("default", None, None), ("sphere", "sphere/sphere-cylcoords-1k.obj", (0.0, 0.0, 0.0)),
          ("spot", "spot/spot_triangulated.obj", (0.0, 150.0, 0.0)), ("cube", "cube/cube.obj", (25.0, 35.0, 0.0)))
#: measured on llvmpipe (Mesa 22.3) against the software renderer, these scenes at 256x256: PSNR 79-96 dB,
#: at most 1 level anywhere, and the same coverage to within a few pixels on silhouettes
MIN_PSNR_DB = 75.0


@pytest.mark.parametrize("method", ["phong", "gouraud"])
@pytest.mark.parametrize("name,rel,rot", SCENES)
def test_agrees_with_software_renderer(method, name, rel, rot):
    import shadelab
    from shadelab.scene import default_scene

    sc = default_scene().with_image_size(256, 256)
    if rel is not None:
        sc = _mesh_scene(sc, mesh_path(rel), rot)
    sw = shadelab.render(sc, method)
    gl = render_gl(sc, method)
    r = image_diff(sw, gl)
    assert r["psnr_db"] >= MIN_PSNR_DB and r["level_max"] <= 1, f"{name} {method}: {r}"
    assert abs(int(sw.mask.sum()) - int(gl.mask.sum())) <= 0.001 * sw.mask.sum() + 2
    assert sw.stats.triangles == gl.stats.triangles
    assert abs(sw.stats.triangles_drawn - gl.stats.triangles_drawn) <= 0.002 * sw.stats.triangles_drawn + 2


@pytest.mark.parametrize("name,rel,rot", SCENES)
def test_the_view_draw_order_moves_no_pixel_of_the_match_scenes(name, rel, rot):
    """The backend draws the software backend's Z-order curve walked from the viewer's side (order="view");
    depth ties (the first triangle drawn wins) could then resolve otherwise than in the software backend's
    order ("z"). Measured: not one pixel of colour, depth, coverage or normal moves, in these four scenes
    with both methods, nor in the 8-bit images of the bench scenes teapot-fill, armadillo and bunny; so the
    agreement above (PSNR, levels, coverage) is what it was in the software backend's order."""
    from shadelab.mesh import load_mesh
    from shadelab.scene import default_scene

    sc = default_scene().with_image_size(256, 256)
    if rel is not None:
        sc = _mesh_scene(sc, mesh_path(rel), rot)
    mesh = load_mesh(sc.mesh, sc.normals)
    for method in ("phong", "gouraud"):
        with GLRenderer(mesh, order="view") as a, GLRenderer(mesh, order="z") as b:
            fa, fb = a.render(sc, method), b.render(sc, method)
        assert np.array_equal(fa.rgb8(), fb.rgb8()) and np.array_equal(fa.depth, fb.depth)
        assert np.array_equal(fa.mask, fb.mask) and np.array_equal(fa.normal, fb.normal)
        assert fa.stats.triangles_drawn == fb.stats.triangles_drawn


def _fragments_shaded(r, sc):
    """GL_SAMPLES_PASSED of one colour-only draw: the fragments llvmpipe shaded (it tests depth first)."""
    ctx = r._glc.ctx
    q = ctx.query(samples=True)
    with q:
        r.time_frames(sc, "phong", 0, color_only=True)   # its warm-up draw only
    return q.samples


def test_the_view_draw_order_shades_the_near_surface_first():
    """Two stacked sheets, each a grid of quads, seen from either side: in order "view" each pixel is shaded
    once (the near sheet is drawn first, the far one fails the depth test before shading); the software
    backend's order ("z") walks from low z up, so seen from +z the far sheet is drawn, and shaded, first."""
    w, h = 32, 32
    n = 4
    pos, faces = [], []
    for z in (-8.0, 8.0):   # as far apart as they are wide: the curve's first split separates them
        base = len(pos)
        pos += [(x, y, z) for y in np.linspace(-8, 8, n + 1) for x in np.linspace(-8, 8, n + 1)]
        for j in range(n):
            for i in range(n):
                v = base + j * (n + 1) + i
                faces += [(v, v + 1, v + n + 2), (v, v + n + 2, v + n + 1)]
    mesh = Mesh(positions=np.array(pos, dtype=np.float64), normals=np.tile([0.0, 0.0, 1.0], (len(pos), 1)),
                faces=np.array(faces, dtype=np.int64), name="sheets")
    for eye in ((0.0, 0.0, 20.0), (0.0, 0.0, -20.0)):
        sc = replace(make_scene(w, h), camera=Camera(eye=eye, target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0),
                                                     fov_y_deg=FOV, near=0.1, far=100.0))
        with GLRenderer(mesh, order="view") as v, GLRenderer(mesh, order="z") as z:
            covered = v.render(sc, "phong").stats.pixels_shaded
            assert covered == w * h
            assert _fragments_shaded(v, sc) == covered
            if eye[2] > 0:   # "z" draws the sheet at z = -8 first: here the far one, shaded where it shows
                assert _fragments_shaded(z, sc) > 1.2 * covered
            else:
                assert _fragments_shaded(z, sc) == covered


def test_unknown_draw_order_is_refused():
    with pytest.raises(ShadelabError, match="order: must be one of view, z, file"):
        GLRenderer(make_mesh(8, 8, [[(1, 1), (7, 1), (1, 7)]]), order="random")


def test_colour_only_frames_give_the_same_image_and_read_back_only_what_is_asked():
    """Without normals the GL frame is drawn colour-only into RGBA8 (what the peer suite times for the
    image) and gives the full frame's 8-bit image; without depth, no coverage is read back."""
    import shadelab

    sc = shadelab.default_scene().with_image_size(96, 72)
    with shadelab.Renderer(sc, backend="opengl") as r:
        full = r.render("phong")
        img = r.render("phong", outputs=("color", "depth"))
        bare = r.render("phong", outputs=("color",))
    assert np.abs(full.rgb8().astype(int) - img.rgb8().astype(int)).max() <= 1
    assert np.array_equal(img.rgb8(), bare.rgb8()) and np.array_equal(full.mask, img.mask)
    assert full.normal.any() and not img.normal.any()
    assert img.stats.pixels_shaded == full.stats.pixels_shaded and img.stats.triangles_drawn is None
    assert bare.stats.pixels_shaded is None and not bare.mask.any()


def test_cli_render_opengl_repeat(tmp_path):
    out = tmp_path / "gl.png"
    p = subprocess.run([sys.executable, "-m", "shadelab", "render", "--backend", "opengl", "--width", "96",
                        "--height", "72", "--repeat", "3", "-o", str(out)], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert "[opengl]" in p.stdout and "median of 3" in p.stdout and out.is_file()
