"""Rasterize bare window-space triangles through the renderer's visibility pass: for tests and for users who
want to see exactly which pixels the rules of SCENE.md give a triangle (pixel centres, top-left, LESS)."""
from __future__ import annotations

import numpy as np

from ..camera import SUBPIXEL
from ..errors import ShadelabError
from ..geometry.clip import MAX_WINDOW_PX


def rasterize_ids(xy, width: int, height: int, z=None, band_h: int = 8) -> np.ndarray:
    """Triangle id covering each pixel (-1: none), for triangles `xy` (T, 3, 2) in window pixels
    (row 0 at the top) with optional window depths `z` (T, 3) in [0, 1) (default 0.5: first one wins).

    Coordinates must lie within +-MAX_WINDOW_PX (2^22) pixels: the fixed-point edge functions are exact
    only there (the renderer's clipping guarantees it for scenes; here it is checked). The ids are read
    from the visibility record (`raster.visibility.BandSpans`) the renderer's shading pass reads."""
    from ..backends.software.band import Bins, ScreenGeometry
    from .bins import bin_triangles
    from .triangles import setup_triangles
    from .visibility import band_spans_for, visibility_frame, winners

    xy = np.asarray(xy, np.float64).reshape(-1, 3, 2)
    if not np.isfinite(xy).all() or (xy.size and np.abs(xy).max() > MAX_WINDOW_PX):
        raise ShadelabError(f"rasterize_ids: window coordinates must be finite and within +-{MAX_WINDOW_PX:g} "
                            f"pixels, got up to {np.abs(xy).max() if xy.size else 0:g}")
    T = xy.shape[0]
    X = np.rint(xy[..., 0].ravel() * SUBPIXEL).astype(np.int64)
    Y = np.rint(xy[..., 1].ravel() * SUBPIXEL).astype(np.int64)
    Z = np.full(3 * T, 0.5) if z is None else np.ascontiguousarray(z, np.float64).ravel()
    tris = np.arange(3 * T, dtype=np.int64).reshape(T, 3)
    geo = ScreenGeometry(X, Y, Z, np.zeros((3 * T, 4), np.float32), tris, np.arange(T, dtype=np.int64),
                         np.zeros((T, 3), np.float32))
    setup = setup_triangles(X, Y, tris, width, height)
    bins = Bins(*bin_triangles(setup.box, height, band_h))
    spans = band_spans_for(setup, bins, band_h, height, width)
    visibility_frame(geo, setup, bins, band_h, width, height, spans, False)
    ids = np.empty((height, width), np.int64)
    winners(spans, bins, band_h, ids)
    return ids
