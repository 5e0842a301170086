"""Coverage rules of SCENE.md: pixel centres, top-left rule in image terms, watertight shared edges."""
import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from shadelab.raster.coverage import rasterize_ids

W, H = 24, 20


def brute_force(tri, width, height):
    """Independent reference: exact integer edge tests at every pixel centre (1/256 fixed point)."""
    P = [(int(round(x * 256)), int(round(y * 256))) for x, y in tri]
    (x0, y0), (x1, y1), (x2, y2) = P
    area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    if area == 0:
        return np.zeros((height, width), bool)
    s = 1 if area > 0 else -1
    py, px = np.mgrid[0:height, 0:width].astype(np.int64) * 256 + 128
    inside = np.ones((height, width), bool)
    for (ax, ay), (bx, by) in [(P[1], P[2]), (P[2], P[0]), (P[0], P[1])]:
        e = s * ((bx - ax) * (py - ay) - (by - ay) * (px - ax))
        # gradient of e: (-s*(by-ay), s*(bx-ax)); an owning edge has the interior to its right, or below
        gx, gy = -s * (by - ay), s * (bx - ax)
        owns = gx > 0 or (gx == 0 and gy > 0)
        inside &= (e > 0) | ((e == 0) & owns)
    return inside


coord_x = st.one_of(st.floats(-6, W + 6, allow_nan=False), st.integers(-3, W + 3).map(lambda v: v + 0.5))
coord_y = st.one_of(st.floats(-6, H + 6, allow_nan=False), st.integers(-3, H + 3).map(lambda v: v + 0.5))
vertex = st.tuples(coord_x, coord_y)


@settings(max_examples=150, deadline=None)
@given(st.tuples(vertex, vertex, vertex))
def test_single_triangle_matches_brute_force(tri):
    got = rasterize_ids([tri], W, H) >= 0
    want = brute_force(tri, W, H)
    assert np.array_equal(got, want)


big_vertex = st.tuples(st.one_of(st.floats(-40, 160, allow_nan=False), st.integers(-20, 140).map(lambda v: v + 0.5)),
                       st.one_of(st.floats(-40, 140, allow_nan=False), st.integers(-20, 120).map(lambda v: v + 0.5)))


@settings(max_examples=80, deadline=None)
@given(st.tuples(big_vertex, big_vertex, big_vertex))
def test_wide_triangles_match_brute_force(tri):
    # wide rows take the analytic edge-bound path of row_span, narrow ones the per-pixel scan
    got = rasterize_ids([tri], 120, 100) >= 0
    assert np.array_equal(got, brute_force(tri, 120, 100))


def test_edges_through_pixel_centres_follow_top_left():
    # right triangle whose legs run exactly through pixel centres: top and left legs own their centres,
    # the hypotenuse (a right edge) does not
    ids = rasterize_ids([[(0.5, 0.5), (4.5, 0.5), (0.5, 4.5)]], 6, 6)
    assert ids[0, :4].tolist() == [0, 0, 0, 0] and ids[0, 4] == -1
    assert ids[:4, 0].tolist() == [0, 0, 0, 0] and ids[4, 0] == -1
    # a bottom edge on centres is excluded, a right edge on centres is excluded
    ids = rasterize_ids([[(0.5, 4.5), (4.5, 0.5), (4.5, 4.5)]], 6, 6)
    assert (ids[4] == -1).all() and (ids[:, 4] == -1).all()


@settings(max_examples=40, deadline=None)
@given(st.tuples(vertex, vertex, vertex, vertex))
def test_shared_edge_is_watertight(quad):
    a, b, c, d = quad

    def side(p):  # which side of the shared edge a-c the point lies on (on the 1/256 grid)
        (ax, ay), (cx, cy) = [(round(v[0] * 256), round(v[1] * 256)) for v in (a, c)]
        px, py = round(p[0] * 256), round(p[1] * 256)
        return np.sign((cx - ax) * (py - ay) - (cy - ay) * (px - ax))

    assume(side(b) * side(d) < 0)  # b and d on opposite sides: two triangles that only share a-c
    t1, t2 = (a, b, c), (a, c, d)
    m1 = rasterize_ids([t1], W, H) >= 0
    m2 = rasterize_ids([t2], W, H) >= 0
    assert not (m1 & m2).any(), "a pixel covered by both triangles of a shared edge"
    both = rasterize_ids([t1, t2], W, H)
    assert np.array_equal(both >= 0, m1 | m2)


def test_fan_around_vertex_covers_every_pixel_exactly_once():
    cx, cy = 11.5, 9.5  # the fan's centre exactly on a pixel centre
    n = 12
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False) + 0.1
    rim = [(cx + 8 * np.cos(t), cy + 7 * np.sin(t)) for t in ang]
    tris = [((cx, cy), rim[k], rim[(k + 1) % n]) for k in range(n)]
    count = sum((rasterize_ids([t], W, H) >= 0).astype(int) for t in tris)
    assert count.max() == 1
    polygon = np.zeros((H, W), bool)
    for t in tris:
        polygon |= brute_force(t, W, H)
    assert np.array_equal(count == 1, polygon)
    assert count[int(cy), int(cx)] == 1  # the shared centre vertex pixel is owned once


def test_depth_less_keeps_nearest_and_first_on_ties():
    tri = [(1.0, 1.0), (20.0, 2.0), (5.0, 18.0)]
    ids = rasterize_ids([tri, tri], W, H, z=[[0.6] * 3, [0.4] * 3])
    assert set(np.unique(ids)) == {-1, 1}
    ids = rasterize_ids([tri, tri], W, H, z=[[0.4] * 3, [0.4] * 3])
    assert set(np.unique(ids)) == {-1, 0}  # LESS: an equal depth does not replace


def test_band_height_does_not_change_coverage():
    rng = np.random.default_rng(3)
    tris = rng.uniform(-5, 30, size=(40, 3, 2))
    z = rng.uniform(0.1, 0.9, size=(40, 3))
    ref = rasterize_ids(tris, 32, 30, z=z, band_h=8)
    for bh in (1, 3, 16, 64):
        assert np.array_equal(rasterize_ids(tris, 32, 30, z=z, band_h=bh), ref)


@settings(max_examples=300, deadline=None)
@given(st.tuples(vertex, vertex, vertex), st.integers(0, 3))
def test_edge_walk_equals_row_span(tri, shift):
    """The depth pass walks the edges of tall triangles row by row (two integer divisions per edge, then
    additions): every row's span must be exactly what row_span computes from scratch."""
    from shadelab.raster.edges import (edge_bound, edge_step, edge_tuple, edge_walk, pixel_range, row_span,
                                       triangle_edges)

    P = np.asarray(tri, np.float64) * (1 + shift)  # taller triangles too
    X = np.rint(P[:, 0] * 256).astype(np.int64)
    Y = np.rint(P[:, 1] * 256).astype(np.int64)
    e = np.empty((3, 4), np.int64)
    if triangle_edges(X, Y, 0, 1, 2, e) == 0:
        return
    w, h = 4 * W, 4 * H
    p0, p1 = pixel_range(X, 0, 1, 2, w)
    j0, j1 = pixel_range(Y, 0, 1, 2, h)
    assume(p0 <= p1 and j0 <= j1)
    ed = edge_tuple(e)
    walks = [edge_walk(ed[k], j0) for k in range(3)]
    for j in range(j0, j1 + 1):
        lo, hi = p0, p1
        for k in range(3):
            lo, hi = edge_bound(ed[k], walks[k][0], lo, hi)
            f, m, a, dq, dr = walks[k]
            walks[k] = (*edge_step(f, m, a, dq, dr), a, dq, dr)
        want = row_span(ed, j, w, p0, p1)
        if want[0] > want[1]:
            assert lo > hi, (j, (lo, hi), want)
        else:
            assert (lo, hi) == want, j


def test_rasterize_ids_refuses_coordinates_past_the_fixed_point_range():
    import pytest

    from shadelab.errors import ShadelabError
    from shadelab.geometry.clip import MAX_WINDOW_PX

    ok = [[(0.5, 0.5), (MAX_WINDOW_PX, 0.5), (0.5, 8.5)]]     # at the limit: exact, and covers its pixels
    assert (rasterize_ids(ok, 8, 8) >= 0).sum() > 20
    for bad in ([[(0.0, 0.0), (1e7, 0.0), (0.0, 5.0)]], [[(0.0, 0.0), (np.nan, 0.0), (0.0, 5.0)]]):
        with pytest.raises(ShadelabError, match="within"):
            rasterize_ids(bad, 8, 8)


def test_guard_band_keeps_window_coordinates_in_the_exact_range():
    """A triangle far larger than the view (corners 1e8 units away) is clipped to the guard band: every
    window coordinate stays within MAX_WINDOW_PX, where the int64 edge functions are exact, and the
    triangle covers the whole image."""
    import shadelab
    from shadelab.camera import SUBPIXEL
    from shadelab.geometry.clip import MAX_WINDOW_PX, clip_guard
    from shadelab.geometry.setup import screen_geometry, world_vertices
    from shadelab.mesh.model import build_mesh
    from shadelab.scene import Scene

    mesh = build_mesh(np.array([[-1e8, -1e8, -5.0], [1e8, -1e8, -5.0], [0.0, 1e8, -5.0]]),
                      np.array([[0, 1, 2]]), "giant", "flat")
    sc = Scene.from_dict({"version": 1, "mesh": {"primitive": "sphere"}, "image": {"width": 40, "height": 30},
                          "camera": {"eye": [0, 0, 0], "target": [0, 0, -1], "near": 0.1, "far": 1e9}})
    wv = world_vertices(sc, mesh)
    X, Y, Z, attr, tris, tri_face = screen_geometry(sc, wv, np.zeros((0, 3)), None)
    used = np.unique(tris)
    # the guard band is |x|, |y| <= guard * w in clip space: the window coordinates it allows, with margin
    limit = (clip_guard(40, 30) * 40 / 2 + 40) * SUBPIXEL
    assert np.abs(X[used]).max() <= limit <= MAX_WINDOW_PX * SUBPIXEL * 1.01
    assert np.abs(Y[used]).max() <= limit
    f = shadelab.render(sc, "flat", mesh=mesh)
    assert f.mask.all()
