"""The depth pass of one band of rows, in three steps, each a flat loop:

1. `band_spans`: every binned triangle's row spans in the band (first and last covered pixel per row, by
   the exact edge functions of `raster.edges`) and its depth at each span's first pixel, kept in flat
   records; and each row's covered extent. The per-triangle work (edges, depth plane) is done once here
   and read again by the depth test and the span pass.
2. `reset_rows`: the band's owner rows set to -1 over their extent, the depth rows to 1.0 over the range the
   frame writes (depth is an output: it is tested in place, and cleared only where it may have changed).
3. `depth_test`: every span, in submission order, depth-tests its pixels (float32, LESS) and records the
   winning triangle (its index within the band) in `own`.

Depth at pixel px of a span: float32(z0 + (px - lo) * dz) in float64, z0 and dz from the barycentrics at
the span's first pixel, as the renderer has always computed it (so depth and ties are unchanged).
"""
import numba
import numpy as np

from .._jit import kernel
from .edges import (SCAN_MAX, WALK_MIN_ROWS, bary_at, edge_bound, edge_step, edge_tuple, edge_walk, row_span,
                    triangle_edges)


@kernel(inline="always")
def band_spans(geo, setup, bins, band, y0, width, spans, ext):
    """Step 1 of the module doc for band `band` (first row y0): each band item i's row records
    spans.lo/hi/z0 from spans.first[i] on, its depth step spans.dz[i] and its edge functions
    spans.edges[i] (kept for the span pass, which needs them again for the visible spans), and the
    covered extent [ext[r, 0], ext[r, 1]) of each band row r (updated). `geo` is the frame's
    ScreenGeometry, `setup` its TriangleSetup, `bins` its Bins, `spans` its BandSpans."""
    X, Y, Z, tris = geo.X, geo.Y, geo.Z, geo.tris
    box, inv_areas = setup
    offsets, items = bins
    E, dz, first, row0, rlo, rhi, rz0 = spans.edges, spans.dz, spans.first, spans.row0, spans.lo, spans.hi, spans.z0
    for gi in range(offsets[band], offsets[band + 1]):
        t = items[gi]
        a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
        e = E[gi]
        triangle_edges(X, Y, a, b, c, e)
        ed = edge_tuple(e)
        inv_area = inv_areas[t]
        px0, px1 = box[t, 0], box[t, 1]
        k = first[gi]
        j0 = y0 + row0[gi]
        nq = first[gi + 1] - k
        d = 0.0
        walk = nq >= WALK_MIN_ROWS and px1 - px0 >= SCAN_MAX
        if walk:
            f0, m0, a0, q0, s0 = edge_walk(ed[0], j0)
            f1, m1, a1, q1, s1 = edge_walk(ed[1], j0)
            f2, m2, a2, q2, s2 = edge_walk(ed[2], j0)
        for q in range(nq):
            j = j0 + q
            if walk:
                lo, hi = edge_bound(ed[0], f0, px0, px1)
                lo, hi = edge_bound(ed[1], f1, lo, hi)
                lo, hi = edge_bound(ed[2], f2, lo, hi)
                f0, m0 = edge_step(f0, m0, a0, q0, s0)
                f1, m1 = edge_step(f1, m1, a1, q1, s1)
                f2, m2 = edge_step(f2, m2, a2, q2, s2)
            else:
                lo, hi = row_span(ed, j, width, px0, px1)
            rlo[k + q] = lo
            rhi[k + q] = hi
            if lo > hi:
                continue
            w0, d0 = bary_at(ed[0], lo, j, inv_area)
            w1, d1 = bary_at(ed[1], lo, j, inv_area)
            w2, d2 = bary_at(ed[2], lo, j, inv_area)
            rz0[k + q] = w0 * Z[a] + w1 * Z[b] + w2 * Z[c]
            d = d0 * Z[a] + d1 * Z[b] + d2 * Z[c]
            r = j - y0
            if lo < ext[r, 0]:
                ext[r, 0] = lo
            if hi + 1 > ext[r, 1]:
                ext[r, 1] = hi + 1
        dz[gi] = d


@kernel(inline="always")
def reset_rows(own, depth, y0, y1, ext, wr):
    """Step 2: own[r] = -1 over the row's extent ext[r]; depth[y0 + r] = 1 over the written range wr[r]."""
    for r in range(y1 - y0):
        ru = numba.uint64(r)
        j = numba.uint64(y0 + r)
        for x in range(ext[r, 0], ext[r, 1]):
            own[ru, numba.uint64(x)] = -1
        for x in range(wr[r, 0], wr[r, 1]):
            depth[j, numba.uint64(x)] = np.float32(1.0)


@kernel(inline="always")
def depth_test(n, y0, off, r0, dz, rlo, rhi, rz0, depth, own):
    """Step 3: the n band items' spans, in order, tested against `depth` (LESS); winners' item indices in
    `own` (band_h, W)."""
    for li in range(n):
        k = off[li]
        d = dz[li]
        for q in range(off[li + 1] - k):
            lo = rlo[k + q]
            hi = rhi[k + q]
            if lo > hi:
                continue
            r = numba.uint64(r0[li] + q)
            j = numba.uint64(y0 + r)
            z0 = rz0[k + q]
            # unsigned indices, no row views (a view per span costs reference counting): no negative-index
            # wraparound, so the loop vectorises (compare + select)
            for i in range(hi - lo + 1):
                x = numba.uint64(lo + i)
                z = np.float32(z0 + i * d)
                old = depth[j, x]
                win = z < old
                depth[j, x] = z if win else old
                own[r, x] = np.int32(li) if win else own[r, x]
