"""Binning of screen triangles into bands of rows, in submission order (so LESS ties resolve as in GL)."""
import numba
import numpy as np

from .._jit import kernel


CHUNK = 4096  # triangles per chunk of the parallel count and scatter


@kernel(inline="always")
def _band_of(j, band_h, inv_h):
    """j // band_h by a multiply (an integer division here measured 0.7 ms of 2.1 for 346K triangles)."""
    q = np.int64(j * inv_h)
    if q * band_h > j:
        q -= 1
    elif (q + 1) * band_h <= j:
        q += 1
    return q


@kernel(parallel=True)
def bin_triangles(box, height, band_h):
    """Returns (offsets (nb+1,), items): the triangles overlapping each band, in order.

    Triangles with an empty box (`raster.triangles`) are left out. A parallel counting sort: chunks of
    triangles count per band, a prefix sum over (band, chunk) gives each chunk its slots, and each chunk
    scatters its triangles there, so every band keeps submission order."""
    T = box.shape[0]
    nb = (height + band_h - 1) // band_h
    nchunk = (T + CHUNK - 1) // CHUNK
    inv_h = 1.0 / band_h
    first = np.empty(T, np.int64)
    last = np.empty(T, np.int64)
    counts = np.zeros((nchunk, nb), np.int64)
    for ch in numba.prange(nchunk):
        for t in range(ch * CHUNK, min(T, (ch + 1) * CHUNK)):
            if box[t, 2] > box[t, 3]:
                first[t], last[t] = 1, 0
                continue
            b0 = _band_of(box[t, 2], band_h, inv_h)
            b1 = _band_of(box[t, 3], band_h, inv_h)
            first[t] = b0
            last[t] = b1
            for b in range(b0, b1 + 1):
                counts[ch, b] += 1
    offsets = np.zeros(nb + 1, np.int64)
    start = np.empty((nchunk, nb), np.int64)
    pos = 0
    for b in range(nb):
        offsets[b] = pos
        for ch in range(nchunk):
            start[ch, b] = pos
            pos += counts[ch, b]
    offsets[nb] = pos
    items = np.empty(pos, np.int64)
    for ch in numba.prange(nchunk):
        fill = start[ch].copy()
        for t in range(ch * CHUNK, min(T, (ch + 1) * CHUNK)):
            for b in range(first[t], last[t] + 1):
                items[fill[b]] = t
                fill[b] += 1
    return offsets, items
