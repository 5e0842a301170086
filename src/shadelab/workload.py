"""Seeded span workloads: "the average triangle of 100 pixels" and long spans, with their end vectors.

Distribution of `random_triangles(count, pixels, seed, min_angle_deg)` (the paper's "average triangle of
100 pixels"; the same recipe as the span prototype note):

* shape: the three interior angles are drawn uniformly on the simplex A + B + C = 180° (A, B uniform,
  C = 180 − A − B), rejecting draws where any angle is below `min_angle_deg` (default 20°), so there are no
  slivers; the triangle is built from its angles by the law of sines;
* size: its area is uniform in [0.7, 1.3] × `pixels` (square pixels);
* orientation: rotated by a uniform angle in [0, 2π) about its centroid, vertex order randomly flipped
  (both windings occur);
* position: centroid at (512, 512) plus a uniform sub-pixel offset in [0, 1)², so pixel-centre coverage
  varies from triangle to triangle.

`span_lengths(tri)` rasterises one triangle with the renderer's own rules: the vertices snap to 1/256 pixel
(`camera.SUBPIXEL`), then `raster.edges.triangle_edges`/`pixel_range`/`row_span` give each row's span
(pixel centres, top-left tie rule), exactly as the band kernel (`backends.software.band`) does. The number of covered
pixels is therefore close to, but not exactly, the triangle's area.

`span_vectors(lengths, nvec, seed, max_angle_deg)`: per span and vector, NA is a random unit vector on the
z > 0 hemisphere (uniform on it), NB is NA rotated by an angle uniform in [0.5°, max_angle_deg] about a random
axis perpendicular to NA; a0 = NA, da = (NB − NA)/(n − 1) (da = 0 for n = 1). float32, shape (S, 3*nvec), so
a span's vectors go from unit NA to unit NB along a straight chord, as the rasteriser hands them.
"""
from __future__ import annotations

import numpy as np

from .camera import SUBPIXEL
from .raster import edges as _edges

_CENTRE = 512.0
_BIG = 1 << 20  # image size used for clamping: large enough never to clip a workload triangle


def _angles(rng: np.random.Generator, count: int, min_angle_deg: float) -> np.ndarray:
    if not (0.0 <= min_angle_deg < 60.0):
        raise ValueError(f"min_angle_deg must be in [0, 60), got {min_angle_deg}")
    out = np.empty((0, 3))
    while out.shape[0] < count:
        m = max(64, 2 * (count - out.shape[0]))
        a = rng.uniform(0.0, 180.0, size=(m, 2))
        ang = np.column_stack([a[:, 0], a[:, 1], 180.0 - a[:, 0] - a[:, 1]])
        ok = np.all(ang >= min_angle_deg, axis=1) & (ang[:, 2] > 0)
        out = np.concatenate([out, ang[ok]], axis=0)
    return out[:count]


def random_triangles(count: int, pixels: float = 100.0, seed: int = 0, min_angle_deg: float = 20.0) -> np.ndarray:
    """(count, 3, 2) float64 screen coordinates (pixels, y down) of random triangles; see module doc."""
    if count < 0:
        raise ValueError("count must be >= 0")
    if not pixels > 0:
        raise ValueError("pixels must be > 0")
    rng = np.random.default_rng(seed)
    ang = np.radians(_angles(rng, count, min_angle_deg))
    area = rng.uniform(0.7, 1.3, size=count) * pixels
    rot = rng.uniform(0.0, 2.0 * np.pi, size=count)
    flip = rng.random(count) < 0.5
    off = rng.random((count, 2))
    # Unit-circumradius triangle with angles A, B, C: side a = 2 sin A opposite vertex 0, etc.
    A, B, C = ang[:, 0], ang[:, 1], ang[:, 2]
    c = 2.0 * np.sin(C)          # side from v0 to v1
    b = 2.0 * np.sin(B)          # side from v0 to v2
    v = np.zeros((count, 3, 2))
    v[:, 1, 0] = c
    v[:, 2, 0] = b * np.cos(A)
    v[:, 2, 1] = b * np.sin(A)
    unit_area = 0.5 * c * b * np.sin(A)
    v *= np.sqrt(area / unit_area)[:, None, None]
    v -= v.mean(axis=1, keepdims=True)
    cr, sr = np.cos(rot), np.sin(rot)
    x = v[..., 0] * cr[:, None] - v[..., 1] * sr[:, None]
    y = v[..., 0] * sr[:, None] + v[..., 1] * cr[:, None]
    v = np.stack([x, y], axis=-1)
    v[flip] = v[flip][:, ::-1]
    v += _CENTRE + off[:, None, :]
    return v


def span_lengths(tri: np.ndarray) -> np.ndarray:
    """Row span lengths (int64, top row first, empty rows skipped) of one triangle, rasterised exactly as
    the renderer does it (1/256-pixel snap, pixel centres, top-left rule)."""
    t = np.asarray(tri, np.float64).reshape(3, 2)
    X = np.rint(t[:, 0] * SUBPIXEL).astype(np.int64)
    Y = np.rint(t[:, 1] * SUBPIXEL).astype(np.int64)
    e = np.empty((3, 4), np.int64)
    area2 = _edges.triangle_edges(X, Y, 0, 1, 2, e)
    if area2 == 0:
        return np.zeros(0, np.int64)
    j0, j1 = _edges.pixel_range(Y, 0, 1, 2, _BIG)
    p0, p1 = _edges.pixel_range(X, 0, 1, 2, _BIG)
    out = []
    ed = _edges.edge_tuple(e)
    for j in range(j0, j1 + 1):
        lo, hi = _edges.row_span(ed, j, _BIG, p0, p1)
        if lo <= hi:
            out.append(hi - lo + 1)
    return np.asarray(out, np.int64)


def triangle_spans(count: int, pixels: float = 100.0, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Spans of `count` random triangles: (lengths int64 concatenated, index of the triangle of each span)."""
    tris = random_triangles(count, pixels=pixels, seed=seed)
    lens, idx = [], []
    for i in range(count):
        s = span_lengths(tris[i])
        lens.append(s)
        idx.append(np.full(s.shape[0], i, np.int64))
    if not lens:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(lens), np.concatenate(idx)


def long_spans(count: int, lo: int = 64, hi: int = 512, seed: int = 0) -> np.ndarray:
    """`count` span lengths uniform in lo..hi (inclusive), int64."""
    if not (1 <= lo <= hi):
        raise ValueError("need 1 <= lo <= hi")
    return np.random.default_rng(seed).integers(lo, hi + 1, size=count).astype(np.int64)


def _unit_hemisphere(rng, m):
    v = rng.normal(size=(m, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    v[:, 2] = np.abs(v[:, 2])
    return v


def span_vectors(lengths: np.ndarray, nvec: int, seed: int = 0, max_angle_deg: float = 20.0
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(a0, da), float32 (S, 3*nvec): per span and vector, NA unit on z > 0, NB = NA rotated by
    U(0.5°, max_angle_deg) about a random axis ⟂ NA; a0 = NA, da = (NB − NA)/(n − 1), 0 for n = 1."""
    n = np.asarray(lengths, np.int64)
    S = n.shape[0]
    rng = np.random.default_rng(seed)
    a0 = np.empty((S, 3 * nvec), np.float32)
    da = np.empty((S, 3 * nvec), np.float32)
    for j in range(nvec):
        na = _unit_hemisphere(rng, S)
        r = rng.normal(size=(S, 3))
        axis = r - np.sum(r * na, axis=1, keepdims=True) * na
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        th = np.radians(rng.uniform(0.5, max_angle_deg, size=S))[:, None]
        nb = na * np.cos(th) + axis * np.sin(th)  # rotation about na x axis: stays unit, angle th
        den = np.maximum(n - 1, 1).astype(np.float64)[:, None]
        d = np.where((n > 1)[:, None], (nb - na) / den, 0.0)
        a0[:, 3 * j:3 * j + 3] = na
        da[:, 3 * j:3 * j + 3] = d
    return a0, da
