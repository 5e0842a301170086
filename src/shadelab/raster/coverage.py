"""Rasterize bare window-space triangles through the real band kernel: for tests and for users who want
to see exactly which pixels the rules of SCENE.md give a triangle (pixel centres, top-left, LESS)."""
from __future__ import annotations

import numpy as np

from ..camera import SUBPIXEL
from ..errors import ShadelabError
from ..geometry.clip import MAX_WINDOW_PX


def rasterize_ids(xy, width: int, height: int, z=None, band_h: int = 8) -> np.ndarray:
    """Triangle id covering each pixel (-1: none), for triangles `xy` (T, 3, 2) in window pixels
    (row 0 at the top) with optional window depths `z` (T, 3) in [0, 1) (default 0.5: first one wins).

    Coordinates must lie within +-MAX_WINDOW_PX (2^22) pixels: the fixed-point edge functions are exact
    only there (the renderer's clipping guarantees it for scenes; here it is checked)."""
    from .._jit import MethodTag
    from ..backends.software.band import BandParams, Bins, ScreenGeometry, Targets, band_order, render_bands
    from ..clock import STAGES
    from ..shading.lighting import lighting_for, standard_scene
    from ..spans.registry import METHODS
    from .bins import bin_triangles
    from .triangles import setup_triangles

    xy = np.asarray(xy, np.float64).reshape(-1, 3, 2)
    if not np.isfinite(xy).all() or (xy.size and np.abs(xy).max() > MAX_WINDOW_PX):
        raise ShadelabError(f"rasterize_ids: window coordinates must be finite and within +-{MAX_WINDOW_PX:g} "
                            f"pixels, got up to {np.abs(xy).max() if xy.size else 0:g}")
    T = xy.shape[0]
    X = np.rint(xy[..., 0].ravel() * SUBPIXEL).astype(np.int64)
    Y = np.rint(xy[..., 1].ravel() * SUBPIXEL).astype(np.int64)
    Z = np.full(3 * T, 0.5) if z is None else np.asarray(z, np.float64).ravel()
    tris = np.arange(3 * T, dtype=np.int64).reshape(T, 3)
    geo = ScreenGeometry(X, Y, Z, np.zeros((3 * T, 4), np.float32), tris, np.arange(T, dtype=np.int64),
                         np.ones((T, 3), np.float32))
    setup = setup_triangles(X, Y, tris, width, height)
    bins = Bins(*bin_triangles(setup.box, height, band_h))
    # each triangle's colour is (id + 1) / 2^24, exact in float32 and below 1 (so not clamped): the id comes
    # back out of the flat method's colour, through the whole band kernel
    if T >= 1 << 24:
        raise ShadelabError(f"rasterize_ids: at most {(1 << 24) - 1} triangles, got {T}")
    ids = ((np.arange(T, dtype=np.float64) + 1) / float(1 << 24)).astype(np.float32)[:, None].repeat(3, axis=1)
    geo = geo._replace(face_color=ids)
    ext = np.empty((height, 2), np.int64)
    ext[:, 0], ext[:, 1] = 0, width
    nb = bins.offsets.shape[0] - 1
    out = Targets(np.empty((height, width, 3), np.float32), np.empty((height, width, 3), np.float32),
                  np.empty((height, width), np.float32), np.empty((height, width), bool), ext,
                  np.zeros(T, np.uint8), np.zeros((nb, len(STAGES)), np.int64))
    render_bands(MethodTag(METHODS["flat"].id), METHODS["flat"].encode({}), geo, setup, bins,
                 lighting_for(standard_scene("N")),
                 BandParams(width, height, band_h, np.zeros(3, np.float32), 0, band_order(nb, 1), False, False),
                 out)
    return np.where(out.mask, np.rint(out.color[..., 0].astype(np.float64) * (1 << 24)).astype(np.int64) - 1, -1)
