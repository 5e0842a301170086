"""Rasterize bare screen-space triangles through the real band kernel: for tests and for users who want
to see exactly which pixels the rules of SCENE.md give a triangle (pixel centres, top-left, LESS)."""
from __future__ import annotations

import numpy as np

from ..geometry.setup import SUBPIXEL
from ..spans.registry import ATTR_FACE, FLAT, KIND_COLOR
from .bins import bin_triangles
from .kernel import render_bands


def rasterize_ids(xy, width: int, height: int, z=None, band_h: int = 8) -> np.ndarray:
    """Triangle id covering each pixel (-1: none), for triangles `xy` (T, 3, 2) in window pixels
    (row 0 at the top) with optional window depths `z` (T, 3) in [0, 1) (default 0.5: first one wins)."""
    xy = np.asarray(xy, np.float64).reshape(-1, 3, 2)
    T = xy.shape[0]
    X = np.rint(xy[..., 0].ravel() * SUBPIXEL).astype(np.int64)
    Y = np.rint(xy[..., 1].ravel() * SUBPIXEL).astype(np.int64)
    Z = np.full(3 * T, 0.5) if z is None else np.asarray(z, np.float64).ravel()
    tris = np.arange(3 * T, dtype=np.int64).reshape(T, 3)
    offsets, items = bin_triangles(X, Y, tris, width, height, band_h)
    color = np.empty((height, width, 3), np.float32)
    normal = np.empty((height, width, 3), np.float32)
    depth = np.empty((height, width), np.float32)
    owner = np.empty((height, width), np.int32)
    zf = np.zeros(3, np.float32)
    render_bands(X, Y, Z, np.zeros((3 * T, 4), np.float32), tris, np.arange(T, dtype=np.int64),
                 np.ones((T, 3), np.float32), offsets, items, width, height, band_h, FLAT,
                 np.zeros(4, np.int64), KIND_COLOR, ATTR_FACE, 0, np.zeros(0, np.int64),
                 np.zeros((0, 3), np.float32), np.zeros((0, 3), np.float32), -1, zf, np.zeros(8, np.float32),
                 0, zf, color, normal, depth, owner)
    return owner
