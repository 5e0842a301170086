"""Binning of screen triangles into bands of rows, in submission order (so LESS ties resolve as in GL)."""
import numba
import numpy as np

from .._jit import kernel
from .edges import SUB, pixel_range


@kernel(parallel=True)
def _band_ranges(X, Y, tris, width, height, band_h, first, last):
    """First and last band of each triangle (first > last: left out), in parallel."""
    for t in numba.prange(tris.shape[0]):
        i0, i1, i2 = tris[t, 0], tris[t, 1], tris[t, 2]
        first[t] = 1
        last[t] = 0
        area2 = (X[i1] - X[i0]) * (Y[i2] - Y[i0]) - (Y[i1] - Y[i0]) * (X[i2] - X[i0])
        if area2 == 0:
            continue
        xmin = min(X[i0], min(X[i1], X[i2]))
        xmax = max(X[i0], max(X[i1], X[i2]))
        if xmax < 0 or xmin > SUB * width:
            continue
        j0, j1 = pixel_range(Y, i0, i1, i2, height)
        if j0 > j1:
            continue
        first[t] = j0 // band_h
        last[t] = j1 // band_h


@kernel
def bin_triangles(X, Y, tris, width, height, band_h):
    """Returns (offsets (nb+1,), items): the triangles overlapping each band, in order.

    Triangles with zero area, or entirely outside the image, are left out."""
    T = tris.shape[0]
    nb = (height + band_h - 1) // band_h
    first = np.empty(T, np.int64)
    last = np.empty(T, np.int64)
    _band_ranges(X, Y, tris, width, height, band_h, first, last)
    counts = np.zeros(nb + 1, np.int64)
    for t in range(T):
        for b in range(first[t], last[t] + 1):
            counts[b + 1] += 1
    for b in range(nb):
        counts[b + 1] += counts[b]
    items = np.empty(counts[nb], np.int64)
    fill = counts[:nb].copy()
    for t in range(T):
        for b in range(first[t], last[t] + 1):
            items[fill[b]] = t
            fill[b] += 1
    return counts, items
