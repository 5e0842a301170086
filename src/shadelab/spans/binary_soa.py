"""`binary:layout=soa`: the paper's binary interpolation vectorised across the segments of a batch.

Once its ends are known, every segment of every span is independent, so the work is done in passes over
all the segments of a batch (or of a chunk of it) laid out as structure of arrays, each pass one loop that
LLVM vectorises (8 or 16 float32 lanes), instead of segment by segment in scalar code:

1. walk the spans (scalar): the DDA endpoints of every segment (N_A + S dN by repeated addition, and the
   exact tail's smaller segments, as `binary.fill_binary`), normalised, into row 0 of the point table;
2. level 1 for every segment in one loop: cos = A.B, d_1 = sqrt(2 + 2 cos) (|A + B| where that cancels),
   M = (A + B) / d_1;
3. level j = 2..k, one loop per point position: (left + right) / d_j with d_j = sqrt(2 + d_parent)
   (divisor=per-point: per point, as the paper counts it; divisor=shared: d_j and 1/d_j once per segment);
4. walk the spans again (scalar): copy each segment's points to its pixels; a segment with a zero end or
   ends antiparallel within ~0.06 deg takes the scalar method's Phong fallback instead.

The point table lives in the method's scratch `tmp` (planes 0, 1, 2 = x, y, z): point o (0..S-1) of segment
g at o * R + g, so the points of one offset are contiguous across segments (the vector loops' unit stride);
the right end of segment g is the left end of segment g + 1 (row 0 at g + 1). The consecutive endpoints of
two spans form a segment too, computed and never used: one per span, the price of branch-free passes.
Every segment is bisected to depth k: the extend rule's points past the span and the exact tail's smaller
segments (whose points are the first levels of a full one, at offsets scaled by 2^(k - kk)) cost their
full segment; `counts` says exactly what that costs. The outputs are the scalar method's within float32
rounding (`tests/test_binary_soa.py`).
"""
import numba
import numpy as np

from .._jit import ONE, TWO, ZERO, kernel
from .scalar import normalize3, phong_points, step3
from .segments import plan_segment, scale3, segment_size


@kernel(stage="normalize")
def _normalize_ends(ex, ey, ez, z, n):
    """Pass 1b, one vector loop: the raw endpoints in place to unit vectors (`normalize3`: sqrt and 3
    divisions), z[i] = 1 where the raw vector is zero (its segments take the fallback)."""
    for i in range(n):
        x, y, w = ex[i], ey[i], ez[i]
        z[i] = ONE if (x == ZERO) & (y == ZERO) & (w == ZERO) else ZERO
        ex[i], ey[i], ez[i] = normalize3(x, y, w)


@kernel(stage="normalize")
def _endpoints(count, ns, A0, DA, c, k, tail, s, L0, x, y, z, R, Px, Py, Pz):
    """Pass 1: the raw endpoints of the segments from span s, pixel L0 (raw vector x, y, z there), into
    row 0 until R are there or the batch ends. Returns (endpoints, s, L0, x, y, z): the cursor where the
    next chunk starts (mid-span when the table filled up inside a span)."""
    S = 1 << k
    fS = np.float32(S)
    e = 0
    while s < count and e < R:
        n = ns[s]
        dx, dy, dz = DA[s, c], DA[s, c + 1], DA[s, c + 2]
        if L0 == 0:
            x, y, z = A0[s, c], A0[s, c + 1], A0[s, c + 2]
        Px[e], Py[e], Pz[e] = x, y, z
        e += 1
        last = n - 1
        if L0 < last and e < R:
            Dx, Dy, Dz = scale3(dx, dy, dz, fS)
            while L0 < last and e < R:
                kk, size, ex, ey, ez = plan_segment(L0, last, S, k, tail, dx, dy, dz, Dx, Dy, Dz)
                x, y, z = step3(x, y, z, ex, ey, ez)
                Px[e], Py[e], Pz[e] = x, y, z
                e += 1
                L0 += size
        if L0 >= last:
            s += 1
            L0 = 0
    return e, s, L0, x, y, z


@kernel(stage="normalize")
def _level1(G, ax, ay, az, bx, by, bz, mx, my, mz, dd, f, za, zb, shared, stable, degen):
    """Level 1 of G segments (ends a, b; a[g + 1] is b[g]): cos = A.B, d_1 = sqrt(2 + 2 cos) (|A + B|
    where that cancels), midpoints m, d_1 into dd; f[g] = 1 where the segment takes the fallback (an end
    is zero (za, zb) or |A + B|^2 < degen: antiparallel ends), else 0."""
    for g in range(G):
        cs = ax[g] * bx[g] + ay[g] * by[g] + az[g] * bz[g]
        d0 = cs + cs
        d1sq = TWO + d0
        sx, sy, sz = ax[g] + bx[g], ay[g] + by[g], az[g] + bz[g]
        s2 = sx * sx + sy * sy + sz * sz
        f[g] = ONE if (s2 < degen) | (za[g] != ZERO) | (zb[g] != ZERO) else ZERO
        d1sq = s2 if d1sq < stable else d1sq  # 2 + 2 cos cancels (see `binary`): |A + B|^2 is what it equals
        d = np.sqrt(d1sq)
        dd[g] = d
        if shared:
            inv = ONE / d
            mx[g], my[g], mz[g] = sx * inv, sy * inv, sz * inv
        else:
            mx[g], my[g], mz[g] = sx / d, sy / d, sz / d


@kernel(stage="normalize")
def _divisors(G, dparent, d, inv):
    """divisor=shared, one level: d_j = sqrt(2 + d_(j-1)) and 1/d_j once per segment."""
    for g in range(G):
        v = np.sqrt(TWO + dparent[g])
        d[g] = v
        inv[g] = ONE / v


@kernel(stage="normalize")
def _points_shared(G, lx, ly, lz, rx, ry, rz, mx, my, mz, inv):
    for g in range(G):
        w = inv[g]
        mx[g], my[g], mz[g] = (lx[g] + rx[g]) * w, (ly[g] + ry[g]) * w, (lz[g] + rz[g]) * w


@kernel(stage="normalize")
def _points_per_point(G, lx, ly, lz, rx, ry, rz, mx, my, mz, dparent, dd):
    for g in range(G):
        d = np.sqrt(TWO + dparent[g])
        dd[g] = d
        mx[g], my[g], mz[g] = (lx[g] + rx[g]) / d, (ly[g] + ry[g]) / d, (lz[g] + rz[g]) / d


@kernel(stage="normalize")
def _levels(G, k, shared, R, Px, Py, Pz, D, Dinv, F, Z, stable, degen):
    """Passes 2 and 3: every point of the G segments whose ends are in row 0 (end g and g + 1), level by
    level, one vector loop per point position (each on views that start at 0: numba's wraparound of a
    possibly negative index would otherwise block vectorisation). D: divisors per point (per-point) or
    1/d_j per level (shared, with d_j in Dinv), in the rows of the points."""
    S = 1 << k
    m = (S >> 1) * R
    _level1(G, Px[:G], Py[:G], Pz[:G], Px[1:G + 1], Py[1:G + 1], Pz[1:G + 1], Px[m:m + G], Py[m:m + G],
            Pz[m:m + G], Dinv[m:m + G] if shared else D[m:m + G], F[:G], Z[:G], Z[1:G + 1], shared, stable, degen)
    for j in range(2, k + 1):
        h = S >> j
        q = h * R
        if shared:
            p = 2 * q
            _divisors(G, Dinv[p:p + G], Dinv[q:q + G], D[q:q + G])
        for t in range(1 << (j - 1)):
            o = (2 * t + 1) * h
            lb = (o - h) * R
            rb = (o + h) * R if o + h < S else 1  # the right end of segment g is row 0 at g + 1
            ob = o * R
            if shared:
                _points_shared(G, Px[lb:lb + G], Py[lb:lb + G], Pz[lb:lb + G], Px[rb:rb + G], Py[rb:rb + G],
                               Pz[rb:rb + G], Px[ob:ob + G], Py[ob:ob + G], Pz[ob:ob + G], D[q:q + G])
            else:
                pb = lb if t & 1 else (o + h) * R  # the parent at level j - 1 holds d_(j-1)
                _points_per_point(G, Px[lb:lb + G], Py[lb:lb + G], Pz[lb:lb + G], Px[rb:rb + G],
                                  Py[rb:rb + G], Pz[rb:rb + G], Px[ob:ob + G], Py[ob:ob + G], Pz[ob:ob + G],
                                  D[pb:pb + G], D[ob:ob + G])


@kernel(inline="always")
def _copy_points(out, c, row, xa, npx, i, step, Px, Py, Pz):
    """npx points of one segment from the table (i, i + step, ...) to pixels xa, xa + 1, ... of `row`
    (unsigned indices: no wraparound test per access; no row views: a view costs reference counts)."""
    u = numba.uint64
    i = u(i)
    step = u(step)
    cx, cy, cz, r0 = u(c), u(c + 1), u(c + 2), u(row)
    for r in range(npx):
        xo = u(xa + r)
        out[cx, r0, xo] = Px[i]
        out[cy, r0, xo] = Py[i]
        out[cz, r0, xo] = Pz[i]
        i += step


@kernel(inline="always")
def _copy_full(out, c, row, xa, e0, nseg, k, R, Px, Py, Pz):
    """The points of nseg consecutive full segments (table columns e0..) to pixels xa.. of `row`; the
    paper's k = 2 (and k = 1) with a constant trip count per segment, which LLVM unrolls (the copy alone
    measured 2.2 -> 1.0 ns/px)."""
    S = 1 << k
    if k == 2:
        for g in range(nseg):
            _copy_points(out, c, row, xa + 4 * g, 4, e0 + g, R, Px, Py, Pz)
    elif k == 1:
        for g in range(nseg):
            _copy_points(out, c, row, xa + 2 * g, 2, e0 + g, R, Px, Py, Pz)
    else:
        for g in range(nseg):
            _copy_points(out, c, row, xa + S * g, S, e0 + g, R, Px, Py, Pz)


@kernel(stage="normalize")
def _fallback_points(out, row, xa, L0, top, e, Px, Py, Pz, A0, DA, s, c):
    """A segment whose ends are zero or antiparallel: its left end, then its interior by Phong,
    normalize(a0 + i da), as the scalar method does."""
    out[c, row, xa], out[c + 1, row, xa], out[c + 2, row, xa] = Px[e], Py[e], Pz[e]
    rx, ry, rz = A0[s, c], A0[s, c + 1], A0[s, c + 2]
    dx, dy, dz = DA[s, c], DA[s, c + 1], DA[s, c + 2]
    phong_points(out, c, row, xa, L0, 1, top + 1, rx, ry, rz, dx, dy, dz)


@kernel(stage="normalize")
def _scatter(count, ns, xs, rows, A0, DA, c, out, k, tail, s, L0, E, R, Px, Py, Pz, F):
    """Pass 4: walk the same spans and segments as `_endpoints` from (s, L0) over E endpoints, writing every
    segment's points (its left end and interior) to its pixels, and a span's last endpoint when it is
    the span's last pixel; a segment flagged in F (zero or antiparallel ends) is filled by Phong."""
    S = 1 << k
    e = 0
    while e < E:
        n = ns[s]
        x0 = xs[s]
        row = rows[s]
        last = n - 1
        # the span's full segments (all but the tail) in one go, then the flagged ones again by Phong
        nfull = (last - L0) // S
        if nfull > E - 1 - e:
            nfull = E - 1 - e
        if nfull > 0:
            _copy_full(out, c, row, x0 + L0, e, nfull, k, R, Px, Py, Pz)
            for g in range(nfull):
                if F[e + g] != ZERO:
                    _fallback_points(out, row, x0 + L0 + g * S, L0 + g * S, S - 1, e + g, Px, Py, Pz, A0, DA,
                                     s, c)
            e += nfull
            L0 += nfull * S
        while L0 < last and e + 1 < E:
            kk, size = segment_size(L0, last, S, k, tail)
            top = last - L0
            if top > size - 1:
                top = size - 1
            if kk > 0 and F[e] != ZERO:
                _fallback_points(out, row, x0 + L0, L0, top, e, Px, Py, Pz, A0, DA, s, c)
            else:
                _copy_points(out, c, row, x0 + L0, top + 1, e, R << (k - kk), Px, Py, Pz)
            e += 1
            L0 += size
        if L0 < last:
            break  # the table filled up inside this span: endpoint e starts the next chunk
        if L0 == last:
            _copy_points(out, c, row, x0 + last, 1, e, 0, Px, Py, Pz)
        e += 1
        s += 1
        L0 = 0


@kernel(stage="normalize")
def soa_batch(b, nvec, out, tmp, k, tail, shared, stable, degen):
    """Fill vectors 0..nvec-1 of every span of batch `b` (a SpanBatch, or the same fields as a tuple) at
    segments of 2^k pixels (k >= 1; tail 1 = exact, `shared` divisor): chunks of up to R - 1 segments,
    R = len(tmp row) // 2^(k+1), through the passes of the module docstring."""
    count, ns, xs, rows, A0, DA = b
    S = 1 << k
    L = tmp.shape[2]
    R = L // (2 * S)
    Px, Py, Pz = tmp[0, 0], tmp[1, 0], tmp[2, 0]
    D = tmp[0, 0, S * R:]
    Dinv = tmp[1, 0, S * R:]
    Z = tmp[1, 0, S * R:S * R + R]  # row 0 of the upper half of plane 1 (Dinv uses rows >= 1)
    F = tmp[2, 0, S * R:]
    for j in range(nvec):
        c = 3 * j
        s = 0
        L0 = 0
        x = y = z = ZERO
        while s < count:
            s0, L00 = s, L0
            E, s, L0, x, y, z = _endpoints(count, ns, A0, DA, c, k, tail, s, L0, x, y, z, R, Px, Py, Pz)
            _normalize_ends(Px[:E], Py[:E], Pz[:E], Z, E)
            if E > 1:
                _levels(E - 1, k, shared, R, Px, Py, Pz, D, Dinv, F, Z, stable, degen)
            _scatter(count, ns, xs, rows, A0, DA, c, out, k, tail, s0, L00, E, R, Px, Py, Pz, F)
