"""Exact edge functions on 1/256-pixel fixed-point vertices, and the scanline span of a triangle row.

Pixel (i, j) has its centre at (i + 0.5, j + 0.5), i.e. (256 i + 128, 256 j + 128) in fixed point, so
every inside test is an exact integer comparison and shared edges are watertight. Ties (centre exactly on an
edge) follow the top-left rule in image terms (y down): an edge owns its centres when the triangle's
interior lies to its right (a left edge) or below it with the edge horizontal (a top edge).
"""
import numpy as np

from .._jit import kernel
from ..camera import SUBPIXEL

SUB = SUBPIXEL
HALF_PIXEL = SUBPIXEL // 2


@kernel(inline="always")
def triangle_edges(X, Y, i0, i1, i2, e):
    """Fill e (3, 4) int64 with A, B, C, t per edge (k opposite vertex k), return twice the signed area.

    Inside: A*x + B*y + C >= t for all three edges (t = 0 on owning edges, 1 otherwise)."""
    x0, y0, x1, y1, x2, y2 = X[i0], Y[i0], X[i1], Y[i1], X[i2], Y[i2]
    area2 = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    s = 1 if area2 > 0 else -1
    for k in range(3):
        if k == 0:
            xa, ya, xb, yb = x1, y1, x2, y2
        elif k == 1:
            xa, ya, xb, yb = x2, y2, x0, y0
        else:
            xa, ya, xb, yb = x0, y0, x1, y1
        A = -s * (yb - ya)
        B = s * (xb - xa)
        e[k, 0] = A
        e[k, 1] = B
        e[k, 2] = s * ((yb - ya) * xa - (xb - xa) * ya)
        e[k, 3] = 0 if (A > 0 or (A == 0 and B > 0)) else 1
    return area2


SCAN_MAX = 16  # rows of triangles at most this many pixels wide are found by testing each pixel


@kernel(inline="always")
def edge_tuple(e):
    """A triangle's edge functions (`triangle_edges`'s (3, 4) array) as a tuple of three (A, B, C, t):
    values, which the helpers below take so that they are plain calls LLVM inlines with no reference
    counting (numba's own inlining of them, several times per caller, was most of the visibility pass's
    compile time)."""
    return ((e[0, 0], e[0, 1], e[0, 2], e[0, 3]), (e[1, 0], e[1, 1], e[1, 2], e[1, 3]),
            (e[2, 0], e[2, 1], e[2, 2], e[2, 3]))


@kernel
def row_span(edges, j, width, px0, px1):
    """First and last covered pixel of row j within the triangle's pixel box px0..px1 (clamped to the
    image), from its three edges (`edge_tuple`); first > last when the row is empty.

    Each edge bounds px through 256*A*px + K >= t. Narrow triangles (most of a dense mesh) test each
    pixel of the box with three incremental integer edge values; wider ones estimate each bound in
    float64 (an integer division costs ~40 cycles) and make it exact with integer multiply-compares."""
    (A0, B0, C0, t0), (A1, B1, C1, t1), (A2, B2, C2, t2) = edges
    yc = SUB * j + HALF_PIXEL
    if px1 - px0 < SCAN_MAX:
        k0 = A0 * (SUB * px0 + HALF_PIXEL) + B0 * yc + C0 - t0
        k1 = A1 * (SUB * px0 + HALF_PIXEL) + B1 * yc + C1 - t1
        k2 = A2 * (SUB * px0 + HALF_PIXEL) + B2 * yc + C2 - t2
        s0, s1, s2 = SUB * A0, SUB * A1, SUB * A2
        lo = px1 + 1
        hi = px0 - 1
        for px in range(px0, px1 + 1):
            if k0 >= 0 and k1 >= 0 and k2 >= 0:
                if lo > px1:
                    lo = px
                hi = px
            k0 += s0
            k1 += s1
            k2 += s2
        return lo, hi
    lo, hi = px0, px1
    lo, hi = _edge_limit(edges[0], yc, width, lo, hi)
    lo, hi = _edge_limit(edges[1], yc, width, lo, hi)
    return _edge_limit(edges[2], yc, width, lo, hi)


@kernel
def _edge_limit(edge, yc, width, lo, hi):
    """lo..hi narrowed by one edge on the row at fixed-point y yc (see row_span); (1, 0) when empty."""
    A, B, C, t = edge
    if lo > hi:
        return lo, hi
    K = A * HALF_PIXEL + B * yc + C
    if A > 0:
        a = SUB * A
        est = (t - K) / a
        if est > width:
            return 1, 0
        v = -1 if est < -1.0 else np.int64(np.ceil(est))
        while a * v + K < t:
            v += 1
        while v > -1 and a * (v - 1) + K >= t:
            v -= 1
        return (v if v > lo else lo), hi
    if A < 0:
        a = -SUB * A
        est = (K - t) / a
        if est < -1.0:
            return 1, 0
        v = width if est > width else np.int64(np.floor(est))
        while K - a * v < t:
            v -= 1
        while v < width and K - a * (v + 1) >= t:
            v += 1
        return lo, (v if v < hi else hi)
    if K < t:
        return 1, 0
    return lo, hi


WALK_MIN_ROWS = 4  # triangles with at least this many rows in a band (and wider than SCAN_MAX) walk their edges


@kernel
def edge_walk(edge, j):
    """The start of an exact incremental walk down an edge ((A, B, C, t), `edge_tuple`) from row j.

    With P(j) = K(j) - t = 256*A*0 + ... the edge's value at pixel 0 of row j minus its tie offset and
    a = 256*|A|, the bound it puts on a row is floor(P/a) (the last pixel, for A < 0) or -floor(P/a) (the
    first, for A > 0). P grows by 256*B per row, so floor(P/a) grows by dq = floor(256*B/a) and the
    remainder by dr = 256*B - dq*a, with a carry: two integer divisions per edge and triangle, then
    additions and a compare per row, exactly the bounds `row_span` finds. A horizontal edge (A = 0) keeps
    P itself: the row is inside when P >= 0. Returns (f, rem, a, dq, dr) (for A = 0: (P, 0, 0, 256*B, 0))."""
    A, B, C, t = edge
    P = A * HALF_PIXEL + B * (SUB * j + HALF_PIXEL) + C - t
    d = SUB * B
    if A == 0:
        return P, np.int64(0), np.int64(0), d, np.int64(0)
    a = SUB * (A if A > 0 else -A)
    f = P // a
    dq = d // a
    return f, P - f * a, a, dq, d - dq * a


@kernel
def edge_bound(edge, f, lo, hi):
    """The row's bounds lo..hi narrowed by an edge at walk state f (see edge_walk); lo > hi: empty."""
    A = edge[0]
    if A > 0:
        return max(lo, -f), hi
    if A < 0:
        return lo, min(hi, f)
    return (lo, hi) if f >= 0 else (hi + 1, hi)


@kernel
def edge_step(f, rem, a, dq, dr):
    """One row down an edge's walk (see edge_walk)."""
    if a == 0:
        return f + dq, rem
    f += dq
    rem += dr
    if rem >= a:
        rem -= a
        f += 1
    return f, rem


@kernel(inline="always")
def pixel_range(V, i0, i1, i2, size):
    """Pixel indices whose centres lie within the triangle's extent along one axis (V = X for columns,
    Y for rows), clamped to 0..size-1."""
    vmin = min(V[i0], min(V[i1], V[i2]))
    vmax = max(V[i0], max(V[i1], V[i2]))
    p0 = -((HALF_PIXEL - vmin) // SUB)  # ceil((vmin - 128) / 256)
    p1 = (vmax - HALF_PIXEL) // SUB
    if p0 < 0:
        p0 = 0
    if p1 > size - 1:
        p1 = size - 1
    return p0, p1


@kernel
def bary_at(edge, px, j, inv_area):
    """Barycentric weight of the vertex opposite `edge` at the centre of pixel (px, j), and its change per
    pixel in x."""
    A, B, C, _ = edge
    num = A * (SUB * px + HALF_PIXEL) + B * (SUB * j + HALF_PIXEL) + C
    return num * inv_area, (SUB * A) * inv_area
