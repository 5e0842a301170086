"""The band kernel: depth pass, span pass and the shading stage, per band of rows, in parallel.

Bands are independent (each owns its rows of every output buffer), so they run in parallel and the image
does not depend on the thread count. Within a band:

1. depth: every binned triangle, row by row, depth-tests its span (float32, LESS) and records the winning
   triangle per pixel (`owner`). Visibility is settled before any shading, so hidden pixels cost no lighting.
2. spans: along each row, in x order, every run of pixels won by one triangle hands that triangle's whole
   row span (first pixel, pixel count, attribute values at the first pixel and per-pixel increments) to
   the shading stage as a batch; a span that is only partly visible goes to the partial batch.
3. the shading stage (`shading.stage.shade_row`) fills, normalises and lights the row; the band writes
   colour, normal and depth.

The kernel is compiled once per span method (its `method` is a MethodTag): only that method's code is in it.
"""
from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from ..._jit import kernel
from ...raster.depth import depth_band
from ...raster.edges import bary_at, pixel_range, row_span, triangle_edges
from ...shading.stage import OVERSHOOT, PartBatch, StageScratch, fill_partial, shade_row
from ...spans.batch import Scratch, SpanBatch
from ...spans.dispatch import fill_spans, method_inputs, method_kind
from ...spans.registry import Inputs, Kind

VECTORS, FACE = int(Inputs.VECTORS), int(Inputs.FACE)
COLOR_IN = int(Inputs.COLOR)
RAW, COLOR = int(Kind.RAW), int(Kind.COLOR)


class ScreenGeometry(NamedTuple):
    """The triangles in window space, as the vertex stage leaves them."""

    X: np.ndarray           # (V,) int64 fixed-point window x (1/SUBPIXEL px)
    Y: np.ndarray           # (V,) int64
    Z: np.ndarray           # (V,) float64 window depth
    attr: np.ndarray        # (V, NA) float32: 3*nvec vector components, then colour*q (3), q (1)
    tris: np.ndarray        # (T, 3) int64 vertex indices
    tri_face: np.ndarray    # (T,) int64 face of each triangle (clipping splits faces)
    face_color: np.ndarray  # (F, 3) float32 flat colour per face (zeros unless the method needs it)


class Bins(NamedTuple):
    offsets: np.ndarray  # (nb + 1,) int64: band b's triangles are items[offsets[b]:offsets[b + 1]]
    items: np.ndarray    # triangle indices, in submission (draw) order within each band


class BandParams(NamedTuple):
    width: int
    height: int
    band_h: int
    background: np.ndarray  # (3,) float32
    scratch_pad: int        # pixels a method may use past a span in its scratch (the registry's largest)


class Targets(NamedTuple):
    color: np.ndarray   # (H, W, 3) float32
    normal: np.ndarray  # (H, W, 3) float32
    depth: np.ndarray   # (H, W) float32
    owner: np.ndarray   # (H, W) int32: winning triangle, -1 where nothing is drawn


@kernel(inline="always")
def _span_inputs(attr, a, b, c, w0, w1, w2, d0, d1, d2, c0, nc, a0, da):
    for k in range(nc):
        ca = attr[a, c0 + k]
        cb = attr[b, c0 + k]
        cc = attr[c, c0 + k]
        a0[k] = np.float32(w0 * ca + w1 * cb + w2 * cc)
        da[k] = np.float32(d0 * ca + d1 * cb + d2 * cc)


@kernel(inline="always")
def _clear_band(bp, out, y0, y1):
    for j in range(y0, y1):
        crow = out.color[j]
        nrow = out.normal[j]
        drow = out.depth[j]
        orow = out.owner[j]
        for px in range(bp.width):
            crow[px, 0] = bp.background[0]
            crow[px, 1] = bp.background[1]
            crow[px, 2] = bp.background[2]
            nrow[px, 0] = 0.0
            nrow[px, 1] = 0.0
            nrow[px, 2] = 0.0
            drow[px] = 1.0
            orow[px] = -1


@kernel(parallel=True)
def render_bands(method, params, geo, bins, light, bp, out):
    """Render every band into `out` (Targets); each band clears its own rows first (background, zero
    normal, depth 1, owner -1), so no buffer needs clearing."""
    kind = method_kind(method)
    inputs = method_inputs(method)
    width, band_h = bp.width, bp.band_h
    nvec = light.nvec
    nout = 3 if kind == COLOR else 3 * nvec
    c0 = 0 if inputs == VECTORS else 3 * nvec
    nin = nout if inputs == VECTORS else (4 if inputs == COLOR_IN else 3)
    nb = bins.offsets.shape[0] - 1
    for band in numba.prange(nb):
        y0 = band * band_h
        y1 = min(y0 + band_h, bp.height)
        i0, i1 = bins.offsets[band], bins.offsets[band + 1]
        _clear_band(bp, out, y0, y1)
        if i0 == i1:
            continue
        e = np.empty((3, 4), np.int64)
        depth_band(geo.X, geo.Y, geo.Z, geo.tris, bins.items, i0, i1, y0, y1, width, out.depth, out.owner, e)
        row_lo = np.empty(band_h, np.int64)  # covered pixel range of each row, for the shading stage
        row_hi = np.empty(band_h, np.int64)
        for j in range(y0, y1):
            orow = out.owner[j]
            xa = width
            xb = 0
            for px in range(width):
                if orow[px] >= 0:
                    xb = px + 1
                    if px < xa:
                        xa = px
            row_lo[j - y0] = xa
            row_hi[j - y0] = xb

        g = np.zeros((nout, band_h, width + OVERSHOOT), np.float32)
        cap = 2 * width + 2 * OVERSHOOT
        na = max(nin, 4)
        scratch = StageScratch(
            Scratch(np.empty((nout, 1, width + bp.scratch_pad + 2), np.float32), np.zeros(na, np.float32),
                    np.zeros(na, np.float32)),
            np.empty((nout, 1, cap + OVERSHOOT), np.float32),
            np.empty((3, width), np.float32), np.empty((4, width), np.float32))
        a0 = np.zeros(na, np.float32)  # the current run's span inputs
        da = np.zeros(na, np.float32)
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
            orow = out.owner[j]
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
                a, b, c = geo.tris[t, 0], geo.tris[t, 1], geo.tris[t, 2]
                area2 = triangle_edges(geo.X, geo.Y, a, b, c, e)
                p0, p1 = pixel_range(geo.X, a, b, c, width)
                lo, hi = row_span(e, j, width, p0, p1)
                n = hi - lo + 1
                if inputs == FACE:
                    f = geo.tri_face[t]
                    for k in range(3):
                        a0[k] = geo.face_color[f, k]
                        da[k] = 0.0
                else:
                    inv_area = 1.0 / abs(area2)
                    w0, d0 = bary_at(e, 0, lo, j, inv_area)
                    w1, d1 = bary_at(e, 1, lo, j, inv_area)
                    w2, d2 = bary_at(e, 2, lo, j, inv_area)
                    _span_inputs(geo.attr, a, b, c, w0, w1, w2, d0, d1, d2, c0, nin, a0, da)
                if lo == px and hi == q:
                    fn[nf] = n
                    fx[nf] = lo
                    frow[nf] = r
                    fa0[nf] = a0
                    fda[nf] = da
                    nf += 1
                else:
                    if pcur + n + OVERSHOOT > cap:  # part is full: fill both batches so far, in x order
                        fill_spans(method, params, SpanBatch(nf, fn, fx, frow, fa0, fda), nvec, g, scratch.spans)
                        nf = 0
                        fill_partial(method, params, PartBatch(SpanBatch(npart, pn, pxo, prow, pa0, pda), run0,
                                                               run1, runlo), nvec, nout, g, r, scratch)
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
            xa = row_lo[r]
            shade_row(method, params, SpanBatch(nf, fn, fx, frow, fa0, fda),
                      PartBatch(SpanBatch(npart, pn, pxo, prow, pa0, pda), run0, run1, runlo),
                      g, r, xa, xb, light, scratch)
            if xb <= xa:
                continue
            n = xb - xa
            own = out.owner[j, xa:xb]
            dst = out.color[j, xa:xb]
            if kind == COLOR:
                for k in range(3):
                    src = g[k, r, xa:xb]
                    for i in range(n):
                        if own[i] >= 0:
                            dst[i, k] = min(max(src[i], np.float32(0.0)), np.float32(1.0))
                continue
            ndst = out.normal[j, xa:xb]
            for k in range(3):
                src = scratch.acc[k]
                nsrc = g[k, r, xa:xb]
                for i in range(n):
                    if own[i] >= 0:
                        dst[i, k] = min(max(src[i], np.float32(0.0)), np.float32(1.0))
                        ndst[i, k] = nsrc[i]
