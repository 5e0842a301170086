"""The band kernel: depth pass, span pass (the method fills the G-buffer), shade pass, per band of rows.

Bands are independent (each owns its rows of every output buffer), so they run in parallel and the image
does not depend on the thread count. Within a band:

1. depth: every binned triangle, row by row, depth-tests its span (float32, LESS) and records the winning
   triangle per pixel (`owner`). Visibility is settled before any shading, so hidden pixels cost no lighting.
2. spans: along each row, in x order, every run of pixels won by one triangle hands that triangle's whole
   row span (first pixel, pixel count, attribute values at the first pixel and per-pixel increments) to
   the span method, which fills the band's G-buffer. A span that is only partly visible is filled into
   scratch and the run copied, so methods always see whole spans (the paper's setting) and never a mask.
3. shade: per row, over the covered pixel range, normalise (methods that output raw vectors), light and
   write colour, normal and depth.
"""
import numba
import numpy as np

from .._jit import kernel
from ..shading.lighting import normalize_range, shade_range
from ..spans.dispatch import fill_spans
from ..spans.registry import ATTR_COLOR, ATTR_FACE, ATTR_VECTORS, KIND_COLOR, KIND_RAW
from .edges import bary_at, pixel_range, row_span, triangle_edges

MAX_K = 10  # span methods may extend a span by up to 2**MAX_K pixels in scratch
OVERSHOOT = 8  # span methods may write this many pixels past a span's end (whole 8-lane chunks)


@kernel(inline="always")
def _depth_band(X, Y, Z, tris, items, i0, i1, y0, y1, width, depth, owner, e):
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


@kernel(inline="always")
def _span_inputs(attr, a, b, c, w0, w1, w2, d0, d1, d2, c0, nc, a0, da):
    for k in range(nc):
        ca = attr[a, c0 + k]
        cb = attr[b, c0 + k]
        cc = attr[c, c0 + k]
        a0[k] = np.float32(w0 * ca + w1 * cb + w2 * cc)
        da[k] = np.float32(d0 * ca + d1 * cb + d2 * cc)


@kernel(inline="always")
def _flush_partial(method_id, ip, npart, pn, pxo, prow, pa0, pda, nvec, part, tmp, a0, da, g, r,
                   run0, run1, runlo, nout):
    """Fill the partly hidden spans into `part`, then copy each one's visible run into row r of g."""
    if npart == 0:
        return
    fill_spans(method_id, ip, npart, pn, pxo, prow, pa0, pda, nvec, part, tmp, a0, da)
    for s in range(npart):
        off = pxo[s] - runlo[s]
        for k in range(nout):
            for x in range(run0[s], run1[s] + 1):
                g[k, r, x] = part[k, 0, x + off]


@kernel(parallel=True)
def render_bands(X, Y, Z, attr, tris, tri_face, face_color, offsets, items, width, height, band_h,
                 method_id, ip, kind, attrs, nvec, lsrc, lconst, lcol, vsrc, vconst, uni, ipow, background,
                 color, normal, depth, owner):
    """Render every band into color (H,W,3), normal (H,W,3), depth (H,W) and owner (H,W); each band
    clears its own rows first (background, zero normal, depth 1, owner -1), so no buffer needs clearing."""
    nb = offsets.shape[0] - 1
    nout = 3 * nvec if attrs == ATTR_VECTORS else 3
    c0 = 0 if attrs == ATTR_VECTORS else 3 * nvec
    nin = nout if attrs == ATTR_VECTORS else (4 if attrs == ATTR_COLOR else 3)
    for band in numba.prange(nb):
        y0 = band * band_h
        y1 = min(y0 + band_h, height)
        i0, i1 = offsets[band], offsets[band + 1]
        for j in range(y0, y1):
            crow = color[j]
            nrow = normal[j]
            drow = depth[j]
            orow = owner[j]
            for px in range(width):
                crow[px, 0] = background[0]
                crow[px, 1] = background[1]
                crow[px, 2] = background[2]
                nrow[px, 0] = 0.0
                nrow[px, 1] = 0.0
                nrow[px, 2] = 0.0
                drow[px] = 1.0
                orow[px] = -1
        if i0 == i1:
            continue
        e = np.empty((3, 4), np.int64)
        _depth_band(X, Y, Z, tris, items, i0, i1, y0, y1, width, depth, owner, e)
        row_lo = np.empty(band_h, np.int64)  # covered pixel range of each row, for the shade pass
        row_hi = np.empty(band_h, np.int64)
        for j in range(y0, y1):
            orow = owner[j]
            xa = width
            xb = 0
            for px in range(width):
                if orow[px] >= 0:
                    xb = px + 1
                    if px < xa:
                        xa = px
            row_lo[j - y0] = xa
            row_hi[j - y0] = xb

        # Spans, visited in x order along each row as runs of one winning triangle. A run that is the
        # triangle's whole row span is filled straight into the G-buffer; otherwise the whole span is
        # filled into `part` and the run copied. Methods may write up to OVERSHOOT pixels past a span's
        # end: in x order those pixels are written again by the next run, or are not covered. A row's
        # runs are handed to the method as two batches (whole spans, partly hidden spans).
        g = np.zeros((nout, band_h, width + OVERSHOOT), np.float32)
        cap = 2 * width + 2 * OVERSHOOT
        part = np.empty((nout, 1, cap + OVERSHOOT), np.float32)
        tmp = np.empty((nout, 1, width + (1 << MAX_K) + 2), np.float32)  # the method's own scratch
        na = max(nin, 4)
        a0 = np.zeros(na, np.float32)  # the current run's span inputs
        da = np.zeros(na, np.float32)
        la0 = np.zeros(na, np.float32)  # fill_spans' own copy of each span's inputs
        lda = np.zeros(na, np.float32)
        fa0 = np.zeros((width, na), np.float32)  # whole spans of the row: inputs, lengths, first pixels
        fda = np.zeros((width, na), np.float32)
        fn = np.empty(width, np.int64)
        fx = np.empty(width, np.int64)
        frow = np.empty(width, np.int64)
        pa0 = np.zeros((width, na), np.float32)  # partly hidden spans: inputs, lengths, offsets in part
        pda = np.zeros((width, na), np.float32)
        pn = np.empty(width, np.int64)
        pxo = np.empty(width, np.int64)
        prow = np.zeros(width, np.int64)
        run0 = np.empty(width, np.int64)  # the visible run of each partly hidden span, and its span start
        run1 = np.empty(width, np.int64)
        runlo = np.empty(width, np.int64)
        for j in range(y0, y1):
            r = j - y0
            orow = owner[j]
            px = row_lo[r]
            xb = row_hi[r]
            nf = 0
            npart = 0
            pcur = 0
            while px < xb:
                t = orow[px]
                if t < 0:
                    px += 1
                    continue
                q = px
                while q + 1 < xb and orow[q + 1] == t:
                    q += 1
                a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
                area2 = triangle_edges(X, Y, a, b, c, e)
                p0, p1 = pixel_range(X, a, b, c, width)
                lo, hi = row_span(e, j, width, p0, p1)
                n = hi - lo + 1
                if attrs == ATTR_FACE:
                    f = tri_face[t]
                    for k in range(3):
                        a0[k] = face_color[f, k]
                        da[k] = 0.0
                else:
                    inv_area = 1.0 / abs(area2)
                    w0, d0 = bary_at(e, 0, lo, j, inv_area)
                    w1, d1 = bary_at(e, 1, lo, j, inv_area)
                    w2, d2 = bary_at(e, 2, lo, j, inv_area)
                    _span_inputs(attr, a, b, c, w0, w1, w2, d0, d1, d2, c0, nin, a0, da)
                if lo == px and hi == q:
                    fn[nf] = n
                    fx[nf] = lo
                    frow[nf] = r
                    fa0[nf] = a0
                    fda[nf] = da
                    nf += 1
                else:
                    if pcur + n + OVERSHOOT > cap:  # part is full: flush both batches, in x order
                        fill_spans(method_id, ip, nf, fn, fx, frow, fa0, fda, nvec, g, tmp, la0, lda)
                        nf = 0
                        _flush_partial(method_id, ip, npart, pn, pxo, prow, pa0, pda, nvec, part, tmp, la0,
                                       lda, g, r, run0, run1, runlo, nout)
                        npart = 0
                        pcur = 0
                    pn[npart] = n
                    pxo[npart] = pcur
                    pa0[npart] = a0
                    pda[npart] = da
                    run0[npart] = px
                    run1[npart] = q
                    runlo[npart] = lo
                    npart += 1
                    pcur += n + OVERSHOOT
                px = q + 1
            fill_spans(method_id, ip, nf, fn, fx, frow, fa0, fda, nvec, g, tmp, la0, lda)
            _flush_partial(method_id, ip, npart, pn, pxo, prow, pa0, pda, nvec, part, tmp, la0, lda, g, r,
                           run0, run1, runlo, nout)

        acc = np.empty((3, width), np.float32)
        work = np.empty((4, width), np.float32)
        for j in range(y0, y1):
            r = j - y0
            xa = row_lo[r]
            xb = row_hi[r]
            if xb <= xa:
                continue
            n = xb - xa
            own = owner[j, xa:xb]
            if kind == KIND_COLOR:
                dst = color[j, xa:xb]
                for k in range(3):
                    src = g[k, r, xa:xb]
                    for i in range(n):
                        if own[i] >= 0:
                            dst[i, k] = min(max(src[i], np.float32(0.0)), np.float32(1.0))
                continue
            if kind == KIND_RAW:
                normalize_range(g, nvec, r, xa, xb)
            shade_range(g, nvec, r, xa, xb, lsrc, lconst, lcol, vsrc, vconst, uni, ipow, acc, work)
            dst = color[j, xa:xb]
            ndst = normal[j, xa:xb]
            for k in range(3):
                src = acc[k]
                nsrc = g[k, r, xa:xb]
                for i in range(n):
                    if own[i] >= 0:
                        dst[i, k] = min(max(src[i], np.float32(0.0)), np.float32(1.0))
                        ndst[i, k] = nsrc[i]
