"""The depth pass of one band: every binned triangle depth-tests its row spans (float32, LESS) and records
the winning triangle per pixel, so visibility is settled before any shading."""
import numpy as np

from .._jit import kernel
from .edges import bary_at, pixel_range, row_span, triangle_edges


@kernel(inline="always")
def depth_band(X, Y, Z, tris, items, i0, i1, y0, y1, width, depth, owner, e):
    """Triangles items[i0:i1] over rows y0..y1-1: depth (H, W) float32 and owner (H, W) int32 updated
    where a triangle's depth is less than the stored one; `e` is (3, 4) int64 scratch for the edges."""
    for it in range(i0, i1):
        t = items[it]
        a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
        area2 = triangle_edges(X, Y, a, b, c, e)
        inv_area = 1.0 / abs(area2)
        j0, j1 = pixel_range(Y, a, b, c, y1)
        if j0 < y0:
            j0 = y0
        p0, p1 = pixel_range(X, a, b, c, width)
        for j in range(j0, j1 + 1):
            lo, hi = row_span(e, j, width, p0, p1)
            if lo > hi:
                continue
            w0, d0 = bary_at(e, 0, lo, j, inv_area)
            w1, d1 = bary_at(e, 1, lo, j, inv_area)
            w2, d2 = bary_at(e, 2, lo, j, inv_area)
            z0 = w0 * Z[a] + w1 * Z[b] + w2 * Z[c]
            dz = d0 * Z[a] + d1 * Z[b] + d2 * Z[c]
            for px in range(lo, hi + 1):
                z = np.float32(z0 + (px - lo) * dz)
                if z < depth[j, px]:
                    depth[j, px] = z
                    owner[j, px] = t
