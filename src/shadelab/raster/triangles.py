"""Triangle setup, once per frame and in parallel: what the depth and span passes of every band share.

For each window-space triangle: the pixel box whose centres its extent covers (clamped to the image) and
1/|2 area|. A triangle with zero area, or whose box holds no pixel centre in x or in y (most of the
sub-pixel triangles of a dense mesh: the armadillo's average 0.8 px), gets an empty box and is never binned,
so no band spends any work on it.
"""
from typing import NamedTuple

import numba
import numpy as np

from .._jit import kernel
from .edges import pixel_range


class TriangleSetup(NamedTuple):
    box: np.ndarray       # (T, 4) int32: first and last pixel column, first and last row (empty: py0 > py1)
    inv_area: np.ndarray  # (T,) float64: 1 / |twice the signed area| in 1/SUBPIXEL^2 units


@kernel(parallel=True)
def setup_triangles(X, Y, tris, width, height):
    T = tris.shape[0]
    box = np.empty((T, 4), np.int32)
    inv_area = np.empty(T, np.float64)
    for t in numba.prange(T):
        i0, i1, i2 = tris[t, 0], tris[t, 1], tris[t, 2]
        area2 = (X[i1] - X[i0]) * (Y[i2] - Y[i0]) - (Y[i1] - Y[i0]) * (X[i2] - X[i0])
        p0, p1 = pixel_range(X, i0, i1, i2, width)
        j0, j1 = pixel_range(Y, i0, i1, i2, height)
        if area2 == 0 or p0 > p1 or j0 > j1:
            box[t, 0], box[t, 1], box[t, 2], box[t, 3] = 0, -1, 0, -1
            inv_area[t] = 0.0
            continue
        box[t, 0], box[t, 1], box[t, 2], box[t, 3] = p0, p1, j0, j1
        inv_area[t] = 1.0 / abs(area2)
    return TriangleSetup(box, inv_area)
