"""The shading pass: per band of rows, the visible runs handed to the method, then the shading stage.

Visibility (`raster.visibility`) has already settled which triangle wins each pixel and each winner's row
spans (a `BandSpans` record). Here, along each row of a band, in x order, every run of pixels won by one
triangle hands that triangle's whole row span (first pixel, pixel count, attribute values at the first
pixel and per-pixel increments) to the shading stage, in one batch per row; a span that is only partly
visible is filled whole past the row's end and its visible run copied in. The shading stage
(`shading.stage.shade_row`) fills, normalises and lights the row in a one-row G-buffer, and the row's
colour, normal and mask are written once, over the range this frame or the frame before covered
(`extents`): a reused frame's pixels that stay background are not rewritten.

Compiled once for every method: the method's batch loop arrives as a function value (`spans.dispatch`),
its kind and inputs as ints (`Shader`). Bands are independent (each owns its rows of every buffer), so
they run in parallel (`schedule`) and the image does not depend on the thread count.
"""
from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from ..._jit import kernel, next_item
from ...clock import STAGES, ticks
from ...raster.edges import bary_at, edge_tuple
from ...raster.visibility import visibility_band, write_range
from ...shading.stage import OVERSHOOT, Runs, shade_row, stage_scratch
from ...spans.batch import SpanBatch
from ...spans.registry import Inputs, Kind

VECTORS, FACE = int(Inputs.VECTORS), int(Inputs.FACE)
VERTEX_COLOR = int(Inputs.VERTEX_COLOR)
POSITION = int(Inputs.POSITION)
RAW, COLOR = int(Kind.RAW), int(Kind.COLOR)
F0, F1 = np.float32(0.0), np.float32(1.0)
NSTAGES = len(STAGES)  # one tick count per stage, in STAGES order


class Shader(NamedTuple):
    """What the shading pass needs of the method besides its loop: the registry's values, as ints."""

    kind: int            # Kind: what the loop writes into the G-buffer
    inputs: int          # Inputs: what the rasterizer hands it per span
    params: np.ndarray   # (MAX_PARAMS,) int64: its parameters (Method.encode / scene_params)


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
    order: np.ndarray       # (nb,) int64: bands in the order the parallel loop takes them (load balance)
    timed: bool             # read the cycle counter at the stage boundaries (`shadelab.clock`)
    normals: bool           # write the normal buffer (only when the caller asked for normals)


class Targets(NamedTuple):
    color: np.ndarray    # (H, W, 3) float32
    normal: np.ndarray   # (H, W, 3) float32
    depth: np.ndarray    # (H, W) float32
    mask: np.ndarray     # (H, W) bool
    extents: np.ndarray  # (H, 2) int64: in, the pixels [x0, x1) of each row the buffers may differ from
                         # the background (the whole row for new buffers); out, this frame's covered extent
    drawn: np.ndarray    # (F,) uint8: set to 1 for every face that owns a pixel
    clocks: np.ndarray   # (nb, len(clock.STAGES)) int64: each band's thread time per stage, in counter ticks


class RowScratch(NamedTuple):
    """What the shading pass of one worker uses row after row (made once per worker and frame: allocated
    per band, the stage's ~200 KB of scratch came from fresh pages every band)."""

    g: np.ndarray       # (C, 1, columns) float32: the one-row G-buffer (the row, then the hidden spans)
    stage: object       # shading.stage.StageScratch
    a0: np.ndarray      # (W, NA) float32: the row's spans' inputs at their first pixel
    da: np.ndarray      # (W, NA) float32: and per pixel
    n: np.ndarray       # (W,) int64: their lengths
    x: np.ndarray       # (W,) int64: their first columns in g
    rows: np.ndarray    # (W,) int64: zeros (every span fills G-buffer row 0)
    run0: np.ndarray    # (W,) int64: the visible run of each partly hidden span
    run1: np.ndarray
    shift: np.ndarray   # (W,) int64: where its span was filled, relative to its pixels


@kernel
def row_scratch(kind, inputs, nvec, width, pad, timed):
    """A worker's RowScratch for methods of `kind` and `inputs` with nvec vectors, rows of `width`."""
    nout = 3 if kind == COLOR else 3 * nvec
    nin = nout if inputs == VECTORS else (nout + 4 if inputs == POSITION else (4 if inputs == VERTEX_COLOR else 3))
    na = max(nin, 4)
    gs = width + OVERSHOOT
    room = 2 * width + 2 * OVERSHOOT
    return RowScratch(np.empty((nout, 1, gs + room + OVERSHOOT), np.float32),
                      stage_scratch(nout, width, na, width, pad, timed), np.empty((width, na), np.float32),
                      np.empty((width, na), np.float32), np.empty(width, np.int64), np.empty(width, np.int64),
                      np.zeros(width, np.int64), np.empty(width, np.int64), np.empty(width, np.int64),
                      np.empty(width, np.int64))


def band_order(nb: int, nthreads: int) -> np.ndarray:
    """The order the band loop hands out the bands: top to bottom (each worker takes the next band when
    it is done with one: `schedule`), whatever the thread count."""
    return np.arange(nb, dtype=np.int64)


@kernel(inline="always")
def _span_inputs(attr, a, b, c, w0, w1, w2, d0, d1, d2, c0, nc, A0, DA, s):
    """Span s's attributes at its first pixel and per pixel, from the barycentrics there (A0[s], DA[s])."""
    for k in range(nc):
        ca = attr[a, c0 + k]
        cb = attr[b, c0 + k]
        cc = attr[c, c0 + k]
        A0[s, k] = np.float32(w0 * ca + w1 * cb + w2 * cc)
        DA[s, k] = np.float32(d0 * ca + d1 * cb + d2 * cc)


@kernel
def _row_buffer(g, columns):
    """`g` when it has `columns` columns, else a G-buffer row of its own that has (a function of its own:
    inlined, the choice between two arrays of different shapes trips numba's parfor array analysis)."""
    if g.shape[2] >= columns:
        return g
    return np.empty((g.shape[0], 1, columns), np.float32)


@kernel(inline="always")
def _zero_normals(nrow, x0, x1):
    for x in range(x0, x1):
        u = numba.uint64(x)
        nrow[u, 0] = F0
        nrow[u, 1] = F0
        nrow[u, 2] = F0


@kernel(inline="always")
def _write_background(crow, nrow, mrow, x0, x1, bg, normals):
    for x in range(x0, x1):
        u = numba.uint64(x)
        crow[u, 0] = bg[0]
        crow[u, 1] = bg[1]
        crow[u, 2] = bg[2]
        mrow[u] = False
    if normals:
        _zero_normals(nrow, x0, x1)


@kernel(inline="always")
def _copy_depth(drow, vrow, x0, x1):
    for x in range(x0, x1):
        u = numba.uint64(x)
        drow[u] = vrow[u]


@kernel(inline="always")
def _write_colors(crow, mrow, orow, g, acc, xa, xb, bg, lit):
    """The colour and mask of pixels xa..xb-1: the lit colour (acc, with `lit`) or the colour the method
    wrote (g) where a triangle won the pixel, clamped; the background elsewhere. Two loops, so neither
    branches per pixel on `lit` (a run-time value: the pass is compiled once for every method), and no
    helper inside them: an inlined function taking arrays costs their reference counts per call (measured
    here: 40 ns per pixel)."""
    b0, b1, b2 = bg[0], bg[1], bg[2]
    if lit:
        for x in range(xa, xb):
            u = numba.uint64(x)
            i = numba.uint64(x - xa)
            cov = orow[u] >= 0
            crow[u, 0] = min(max(acc[0, i], F0), F1) if cov else b0
            crow[u, 1] = min(max(acc[1, i], F0), F1) if cov else b1
            crow[u, 2] = min(max(acc[2, i], F0), F1) if cov else b2
            mrow[u] = cov
    else:
        for x in range(xa, xb):
            u = numba.uint64(x)
            cov = orow[u] >= 0
            crow[u, 0] = min(max(g[0, 0, u], F0), F1) if cov else b0
            crow[u, 1] = min(max(g[1, 0, u], F0), F1) if cov else b1
            crow[u, 2] = min(max(g[2, 0, u], F0), F1) if cov else b2
            mrow[u] = cov


@kernel(inline="always")
def _write_row(kind, crow, nrow, mrow, orow, g, acc, xa, xb, wa, wb, bg, normals):
    """A row's colour, mask and (with `normals`) normal over [wa, wb): lit or written colour where a
    triangle won the pixel (own >= 0, within the covered extent [xa, xb)), the background elsewhere."""
    if xa >= xb:
        _write_background(crow, nrow, mrow, wa, wb, bg, normals)
        return
    _write_background(crow, nrow, mrow, wa, xa, bg, normals)
    _write_background(crow, nrow, mrow, xb, wb, bg, normals)
    if normals and kind != COLOR:
        for x in range(xa, xb):
            u = numba.uint64(x)
            cov = orow[u] >= 0
            nrow[u, 0] = g[0, 0, u] if cov else F0
            nrow[u, 1] = g[1, 0, u] if cov else F0
            nrow[u, 2] = g[2, 0, u] if cov else F0
    elif normals:  # colour methods interpolate no normals
        _zero_normals(nrow, xa, xb)
    _write_colors(crow, mrow, orow, g, acc, xa, xb, bg, kind != COLOR)


class Drawn(NamedTuple):
    """The frame's triangles as both passes read them: window-space geometry, triangle setup, bins."""

    geo: ScreenGeometry
    setup: object  # raster.triangles.TriangleSetup
    bins: Bins


@kernel
def shade_band(band, fill, shader, drawn_tris, light, bp, spans, out, work):
    """One band of rows: the span pass, the shading stage and the outputs (see the module doc), from the
    band's `spans` (BandSpans), in the worker's RowScratch `work`. Returns the band's thread time per stage
    in counter ticks (STAGES order, the first, visibility, 0; zeros unless bp.timed)."""
    kind, inputs, params = shader
    geo, setup, bins = drawn_tris
    width, band_h = bp.width, bp.band_h
    nvec = light.nvec
    nout = 3 if kind == COLOR else 3 * nvec
    c0 = 0 if inputs == VECTORS or inputs == POSITION else 3 * nvec
    nin = nout if inputs == VECTORS else (nout + 4 if inputs == POSITION else (4 if inputs == VERTEX_COLOR else 3))
    # every bundle's arrays as locals first: a field read in a loop costs a reference count per access
    color, normal, depth, mask, extents, drawn, _ = out
    timed = bp.timed
    normals = bp.normals
    tk = ticks() if timed else 0
    attr, tris, tri_face, face_color = geo.attr, geo.tris, geo.tri_face, geo.face_color
    inv_areas = setup.inv_area
    offsets, items = bins
    vdepth, own, extent, edges, _, first, row0, rlo, rhi, _ = spans
    background = bp.background
    y0 = band * band_h
    y1 = min(y0 + band_h, bp.height)
    nr = y1 - y0
    i0 = offsets[band]
    wr = np.empty((nr, 2), np.int64)  # the range of each row written: this extent and the last one
    if not write_range(extents, extent, y0, y1, wr):
        return 0, (ticks() - tk) if timed else 0, 0, 0, 0, 0

    # the span pass and the shading stage, row by row, in a one-row G-buffer whose columns past the row
    # (from gs on) hold the partly hidden spans, filled whole (shading.stage); a row whose hidden spans
    # need more room than that gets a buffer of its own
    gs = width + OVERSHOOT
    g_band, scratch, sa0, sda, sn, sx, rows0, run0, run1, shift = work
    # thread time per stage (shadelab.clock), summed in locals and returned once at the band's end
    c_spans = c_fill = c_norm = c_light = c_write = np.int64(0)
    for r in range(nr):
        j = y0 + r
        xa, xb = extent[j, 0], extent[j, 1]
        orow = own[j]
        ns = 0
        npart = 0
        pcur = 0
        px = xa
        while px < xb:
            li = orow[px]
            if li < 0:  # a gap inside the extent gets zeros, so the shading reads no stale values
                for k in range(nout):
                    g_band[k, 0, px] = F0
                px += 1
                continue
            q = px
            while q + 1 < xb and orow[q + 1] == li:
                q += 1
            gi = i0 + li
            t = items[gi]
            rec = first[gi] + r - row0[gi]
            lo, hi = rlo[rec], rhi[rec]
            n = hi - lo + 1
            drawn[tri_face[t]] = 1
            if inputs == FACE:
                f = tri_face[t]
                for k in range(3):
                    sa0[ns, k] = face_color[f, k]
                    sda[ns, k] = 0.0
            else:
                a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
                ed = edge_tuple(edges[gi])
                inv_area = inv_areas[t]
                w0, d0 = bary_at(ed[0], lo, j, inv_area)
                w1, d1 = bary_at(ed[1], lo, j, inv_area)
                w2, d2 = bary_at(ed[2], lo, j, inv_area)
                _span_inputs(attr, a, b, c, w0, w1, w2, d0, d1, d2, c0, nin, sa0, sda, ns)
            sn[ns] = n
            if lo == px and hi == q:  # wholly visible: filled at its pixels
                sx[ns] = lo
            else:
                sx[ns] = gs + pcur
                run0[npart] = px
                run1[npart] = q
                shift[npart] = gs + pcur - lo
                npart += 1
                pcur += n + OVERSHOOT
            ns += 1
            px = q + 1
        g = _row_buffer(g_band, gs + pcur + OVERSHOOT)
        if g.shape[2] != g_band.shape[2]:  # a row buffer of its own: its gaps are zeroed again
            for x in range(xa, xb):
                if orow[x] < 0:
                    for k in range(nout):
                        g[k, 0, x] = F0
        if timed:
            t1 = ticks()
            c_spans += t1 - tk
        tf, tn, tl = shade_row(fill, kind, params, SpanBatch(ns, sn, sx, rows0, sa0, sda),
                               Runs(npart, run0, run1, shift), g, 0, xa, xb, light, scratch)
        c_fill += tf
        c_norm += tn
        c_light += tl
        if timed:
            tk = ticks()
        _write_row(kind, color[j], normal[j], mask[j], orow, g, scratch.acc, xa, xb, wr[r, 0], wr[r, 1],
                   background, normals)
        _copy_depth(depth[j], vdepth[j], wr[r, 0], wr[r, 1])
        extents[j, 0] = xa if xa < xb else 0
        extents[j, 1] = xb if xa < xb else 0
        if timed:
            t1 = ticks()
            c_write += t1 - tk
            tk = t1
    return 0, c_spans, c_fill, c_norm, c_light, c_write


@kernel
def run_bands(counter, passes, fill, shader, drawn_tris, light, bp, spans, out):
    """The frame's band loop, run by every worker thread at once (`schedule`): each takes the next
    band of `bp.order` (an atomic counter, so a thread another process slows takes fewer bands) and runs
    visibility (passes & 1) and the shading pass (passes & 2) on it. Each band's stage times go into its
    row of out.clocks."""
    geo, setup, bins = drawn_tris
    work = row_scratch(shader.kind, shader.inputs, light.nvec, bp.width, bp.scratch_pad, bp.timed)
    order = bp.order
    clocks = out.clocks
    nb = order.shape[0]
    while True:
        i = next_item(counter)
        if i >= nb:
            break
        band = order[i]
        tv = 0
        if passes & 1:
            tv = visibility_band(band, geo, setup, bins, bp.band_h, bp.width, bp.height, spans, bp.timed)
        if passes & 2:
            t = shade_band(band, fill, shader, drawn_tris, light, bp, spans, out, work)
            for k in range(1, NSTAGES):
                clocks[band, k] = t[k]
        clocks[band, 0] = tv


def example_arguments(threads_counter: bool = True) -> tuple:
    """Arguments of `run_bands` with the types of every real frame's (tiny arrays, nothing run): what its
    compiled signature is made of ahead of a frame (`compiling.warm_passes`)."""
    from ...raster.triangles import TriangleSetup
    from ...raster.visibility import BandSpans
    from ...scene import default_scene
    from ...shading.lighting import lighting_for
    from ...spans.dispatch import fill_function
    from ...spans.registry import MAX_PARAMS

    i64, f32, f64 = np.int64, np.float32, np.float64
    geo = ScreenGeometry(np.zeros(3, i64), np.zeros(3, i64), np.zeros(3, f64), np.zeros((3, 4), f32),
                         np.zeros((1, 3), i64), np.zeros(1, i64), np.zeros((1, 3), f32))
    drawn = Drawn(geo, TriangleSetup(np.zeros((1, 4), np.int32), np.zeros(1, f64)),
                  Bins(np.zeros(2, i64), np.zeros(1, i64)))
    bp = BandParams(8, 8, 8, np.zeros(3, f32), 0, np.zeros(1, i64), False, False)
    spans = BandSpans(np.zeros((1, 8), f32), np.zeros((1, 8), np.int32), np.zeros((1, 2), i64),
                      np.zeros((1, 3, 4), i64), np.zeros(1, f64), np.zeros(2, i64), np.zeros(1, i64),
                      np.zeros(1, i64), np.zeros(1, i64), np.zeros(1, f64))
    out = Targets(np.zeros((1, 8, 3), f32), np.zeros((1, 8, 3), f32), np.zeros((1, 8), f32),
                  np.zeros((1, 8), np.bool_), np.zeros((1, 2), i64), np.zeros(1, np.uint8), np.zeros((1, 6), i64))
    return (np.zeros(1, i64), 3, fill_function("flat"), Shader(2, 2, np.zeros(MAX_PARAMS, i64)), drawn,
            lighting_for(default_scene()), bp, spans, out)
