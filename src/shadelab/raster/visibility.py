"""Visibility: which triangle wins each pixel, and each winner's row span, per band of rows.

The rasterizer's first pass, compiled once for every span method (no method is in its signature). Per band
(`visibility_band`), in three steps, each a flat loop (`raster.depth`): every binned triangle's row spans
and their depth at the first pixel, with its edge functions set up once; the band's owner rows and depth
reset; every span depth-tested in submission order (float32, LESS), the winner recorded in `own`.

What it hands to the shading pass is one named record, `BandSpans` (PyTorch3D's `Fragments` plays this
part there): per pixel the winning band item, per row the covered extent, per band item its edge functions
and depth step, per row record its span ends and depth. The shading pass reads it to find, along each row,
the visible runs and for each the triangle's whole row span; a renderer whose next frame differs only in
the method shades the same record again (`backends.software.SoftwareBackend`).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import kernel
from ..clock import ticks
from .depth import band_spans, depth_test, reset_rows


class BandSpans(NamedTuple):
    """The hand-off from visibility to shading, for the whole frame (each band writes its own rows and
    its own band items' entries, so bands run in parallel)."""

    depth: np.ndarray   # (H, W) float32: the winners' depth, 1.0 where none (everywhere outside `extent`);
                        # the visibility's own buffer (the frame's depth is written from it, row by row)
    own: np.ndarray     # (H, W) int32: the winning band item of each pixel, as an index within its band
                        # (item i0 + own of band bins.offsets[band] = i0); -1 where none (valid only
                        # inside the row's extent)
    extent: np.ndarray  # (H, 2) int64: each row's covered extent [x0, x1) (x0 >= x1: nothing covered)
    edges: np.ndarray   # (I, 3, 4) int64: each band item's edge functions (raster.edges.triangle_edges)
    dz: np.ndarray      # (I,) float64: each band item's depth step per pixel in x
    first: np.ndarray   # (I + 1,) int64: band item i's row records are first[i] .. first[i + 1] - 1
    row0: np.ndarray    # (I,) int64: the band row (0 .. band_h - 1) of each band item's first record
    lo: np.ndarray      # (R,) int64: each row record's first covered pixel (lo > hi: the row is empty)
    hi: np.ndarray      # (R,) int64: its last covered pixel
    z0: np.ndarray      # (R,) float64: its depth at pixel lo


@kernel
def count_records(box, offsets, items, band_h, height, first, row0):
    """first[i] (prefix sums) and row0[i] of every band item i (bins.items[i] in band b when
    offsets[b] <= i < offsets[b + 1]): one record per row of the triangle's box inside its band."""
    k = 0
    for b in range(offsets.shape[0] - 1):
        y0 = b * band_h
        y1 = min(y0 + band_h, height)
        for i in range(offsets[b], offsets[b + 1]):
            t = items[i]
            j0 = max(box[t, 2], y0)
            j1 = min(box[t, 3], y1 - 1)
            first[i] = k
            row0[i] = j0 - y0
            k += j1 - j0 + 1
    first[items.shape[0]] = k
    return k


def whole_rows(height: int, width: int) -> np.ndarray:
    """(H, 2) extents of whole rows: what a new buffer "may differ from its clear value" over."""
    ext = np.empty((height, 2), np.int64)
    ext[:, 0], ext[:, 1] = 0, width
    return ext


def _room(last, n: int, dtype, tail=()) -> np.ndarray:
    """An array of n rows (shape (n, *tail)): a view of `last`'s buffer where it has room, else a new buffer
    with a quarter to spare. Fresh memory for the records every frame cost ~5 ms of page faults on the
    1600x1200 teapot (11 MB of records), so a backend's records grow and are reused."""
    if last is not None:
        buf = last if last.base is None else last.base
        if buf.shape[0] >= n and buf.shape[1:] == tuple(tail):
            return buf[:n]
    return np.empty((n + n // 4 + 16, *tail), dtype)[:n]


def band_spans_for(setup, bins, band_h: int, height: int, width: int, last: BandSpans | None = None) -> BandSpans:
    """A BandSpans record sized for a frame's bins (`raster.bins`), its per-item offsets filled in; its
    buffers taken over from `last` (the backend's previous record, which is then no longer valid) where they
    are large enough: the pixel buffers (depth, own, extent) when of the same size (its depth is 1.0 outside
    its extent, which is all the next frame needs of it), the records when they have room."""
    ni = bins.items.shape[0]
    first = _room(None if last is None else last.first, ni + 1, np.int64)
    row0 = _room(None if last is None else last.row0, ni, np.int64)
    nrec = count_records(setup.box, bins.offsets, bins.items, band_h, height, first, row0)
    keep = last is not None and last.depth.shape == (height, width)
    rec = [_room(None if last is None else getattr(last, f), nrec, t) for f, t in
           (("lo", np.int64), ("hi", np.int64), ("z0", np.float64))]
    edges = _room(None if last is None else last.edges, max(ni, 1), np.int64, (3, 4))
    dz = _room(None if last is None else last.dz, ni, np.float64)
    if keep:
        return BandSpans(last.depth, last.own, last.extent, edges, dz, first, row0, *rec)
    return BandSpans(np.empty((height, width), np.float32), np.empty((height, width), np.int32),
                     whole_rows(height, width), edges, dz, first, row0, *rec)


@kernel
def write_range(prev, ext, r0, r1, wr):
    """wr[r] = the pixels of row r0 + r that a frame writes: this frame's extent `ext` and the last
    frame's `prev` together (both (H, 2); an empty range is x0 >= x1). Returns whether any row has one."""
    busy = False
    for r in range(r1 - r0):
        j = r0 + r
        p0, p1 = prev[j, 0], prev[j, 1]
        x0, x1 = ext[j, 0], ext[j, 1]
        if x0 >= x1:
            wr[r, 0], wr[r, 1] = p0, p1
        elif p0 >= p1:
            wr[r, 0], wr[r, 1] = x0, x1
        else:
            wr[r, 0], wr[r, 1] = min(p0, x0), max(p1, x1)
        busy = busy or wr[r, 0] < wr[r, 1]
    return busy


@kernel
def visibility_band(band, geo, setup, bins, band_h, width, height, spans, timed):
    """One band of rows (see the module doc): `spans` (BandSpans) filled for the band, its depth tested
    in place over the band's rows (cleared to 1.0 where this frame or the last covered). Returns the
    band's thread time in counter ticks (0 unless `timed`)."""
    t_start = ticks() if timed else 0
    offsets = bins.offsets
    depth, own, extent, _, dz, first, row0, rlo, rhi, rz0 = spans
    y0 = band * band_h
    y1 = min(y0 + band_h, height)
    i0, i1 = offsets[band], offsets[band + 1]
    ext = extent[y0:y1]
    prev = ext.copy()  # the last frame's extent: its depth is cleared again where this one does not cover
    for r in range(y1 - y0):
        ext[r, 0] = width
        ext[r, 1] = 0
    band_spans(geo, setup, bins, band, y0, width, spans, ext)
    wr = np.empty((y1 - y0, 2), np.int64)
    if write_range(prev, ext, 0, y1 - y0, wr):
        orows = own[y0:y1]
        reset_rows(orows, depth, y0, y1, ext, wr)
        depth_test(i1 - i0, y0, first[i0:i1 + 1], row0[i0:i1], dz[i0:i1], rlo, rhi, rz0, depth, orows)
    return (ticks() - t_start) if timed else 0


@kernel
def visibility_frame(geo, setup, bins, band_h, width, height, spans, timed):
    """Every band's visibility on this thread (`raster.coverage`; the renderer runs `visibility_band`
    on its workers)."""
    for band in range(bins.offsets.shape[0] - 1):
        visibility_band(band, geo, setup, bins, band_h, width, height, spans, timed)


@kernel
def winners(spans, bins, band_h, ids):
    """ids[j, x] = the triangle that won pixel (x, j), -1 where none (from a filled BandSpans)."""
    own, extent, items, offsets = spans.own, spans.extent, bins.items, bins.offsets
    for j in range(ids.shape[0]):
        i0 = offsets[j // band_h]
        for x in range(ids.shape[1]):
            ids[j, x] = -1
        for x in range(extent[j, 0], extent[j, 1]):
            li = own[j, x]
            if li >= 0:
                ids[j, x] = items[i0 + li]
