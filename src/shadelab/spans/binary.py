"""`binary`: the paper's combined linear + binary (bisection) interpolation along a span.

The span is cut into segments of S = 2^k pixels starting at its first pixel. The unnormalised vector at the
end of segment s is N_A + (s + 1) S dN, accumulated by repeated addition of S dN (`step3`, the DDA part), and
only these segment ends are normalised (`normalize3`: sqrt + 3 divisions). Every interior pixel is a midpoint
by the paper's formula (1), computed level by level (breadth first) straight into `out`:

    midpoint = (left + right) / d_j,   d_1 = sqrt(2 + 2 cos θ),   d_j = sqrt(2 + d_(j-1))

with cos θ = left . right of the segment's unit ends.

Parameters (`params`, int64, read by name: `K_AT`, ... from the declaration at the end): k (1..10, or
auto: k per span from an error bound, `spans.bound`), tail (extend | exact), divisor (per-point | shared),
layout (scalar | soa), budget (k=auto's error budget in degrees).
- divisor=per-point: every interior point computes its own d = sqrt(2 + d_parent), reading d_parent from its
  parent point (stored in `tmp`, as a recursive implementation passes it down), then (left + right) / d:
  4 additions, 1 sqrt, 3 divisions, no multiplication per point (the paper's count).
- divisor=shared: d_j and 1/d_j once per level per segment; a point costs 3 additions and 3 multiplications.
- tail=extend (the paper's rule): the last segment reaches past the span end; its endpoint is extrapolated by
  the same DDA step. Pixels past the span are not written, and points past the span that are no parent of an
  in-span pixel are not computed; the (at most one per level) needed ones are kept in registers.
- tail=exact: after the full segments, the remainder r = (n - 1) mod S is covered by segments of 2^b pixels,
  one per set bit b of r from the highest down, each ending on the span, so nothing is extrapolated.

Fallbacks (docs/methods.md):
- d_1^2 = 2 + 2 cos θ < STABLE_D1SQ (θ > ~165.6°): 2 + 2 cos θ cancels in float32 (the unit ends are only unit
  to within rounding), so d_1 is recomputed as |left + right| (what 2 + 2 cos θ equals for exact unit vectors).
- |left + right|^2 < DEGEN_D1SQ (ends antiparallel within ~0.06°, no unique arc), or an end is the zero vector
  (its raw DDA value was 0): that segment's interior pixels are Phong, normalize(a0 + i da), and a zero raw
  vector gives the zero vector (as `normalize3` does for the ends).
"""
import numpy as np

from .._jit import ONE, TWO, ZERO, kernel
from ..errors import MethodSpecError
from .counts import NORMALIZE3, SCALE3, STEP3, add, ops, zero
from .batch import load_span
from .binary_soa import soa_batch
from .bound import K_MAX, budget_limit, choose_k
from .budget import DEFAULT_BUDGET
from .registry import FLOAT_UNIT, Inputs, Kind, Method, Param, register, slots
from .scalar import normalize3, phong_points, span_vector, step3, store3
from .segments import plan_segment, scale3

STABLE_D1SQ = np.float32(0.0625)  # d_1 < 0.25
DEGEN_D1SQ = np.float32(1e-6)     # |A + B| < 1e-3


@kernel(stage="normalize")
def _midpoint(ax, ay, az, bx, by, bz, d1sq, shared):
    """Level 1 of a segment: d_1 = sqrt(d1sq) and the midpoint (A + B) / d_1 (one reciprocal and 3
    multiplications with a shared divisor, 3 divisions per point otherwise)."""
    d = np.sqrt(d1sq)
    if shared:
        inv = ONE / d
        return d, (ax + bx) * inv, (ay + by) * inv, (az + bz) * inv
    return d, (ax + bx) / d, (ay + by) / d, (az + bz) / d


@kernel(stage="normalize", inline="always")
def bisect_small(out, c, row, xs, kk, mlast, ax, ay, az, bx, by, bz, d1sq, shared):
    """Segments of 2 and 4 pixels (k <= 2, the paper's setting) in straight-line code: the same points,
    formulas and pruning as the level loop of `bisect_segment`, with every value kept in registers."""
    d, mx, my, mz = _midpoint(ax, ay, az, bx, by, bz, d1sq, shared)
    h = 1 << (kk - 1)  # the midpoint's offset
    if h <= mlast:
        store3(out, c, row, xs + h, mx, my, mz)
    if kk == 1:
        return
    # level 2: quarter points at offsets 1 and 3 (3 only when it lies in the span)
    if shared:
        d2 = np.sqrt(TWO + d)
        inv = ONE / d2
        px, py, pz = (ax + mx) * inv, (ay + my) * inv, (az + mz) * inv
        if mlast >= 3:
            sx, sy, sz = (mx + bx) * inv, (my + by) * inv, (mz + bz) * inv
    else:
        dq = np.sqrt(TWO + d)
        px, py, pz = (ax + mx) / dq, (ay + my) / dq, (az + mz) / dq
        if mlast >= 3:
            dr = np.sqrt(TWO + d)
            sx, sy, sz = (mx + bx) / dr, (my + by) / dr, (mz + bz) / dr
    store3(out, c, row, xs + 1, px, py, pz)
    if mlast >= 3:
        store3(out, c, row, xs + 3, sx, sy, sz)


@kernel(stage="normalize", inline="always")
def _fallback(out, c, row, xs, L0, S, mlast, ax, ay, az, bx, by, bz, zero_end, rx, ry, rz, dx, dy, dz):
    """A segment whose d1^2 = 2 + 2 cos θ is too small to trust, or with a zero end (module docstring):
    returns (True, _) after filling its interior by Phong when the ends are antiparallel or zero, else
    (False, d1^2 recomputed as |A + B|^2)."""
    sx, sy, sz = ax + bx, ay + by, az + bz
    d1sq = sx * sx + sy * sy + sz * sz
    if d1sq < DEGEN_D1SQ or zero_end:
        top = S - 1 if mlast >= S else mlast
        phong_points(out, c, row, xs, L0, 1, top + 1, rx, ry, rz, dx, dy, dz)
        return True, d1sq
    return False, d1sq


@kernel(stage="normalize")
def bisect_segment(out, c, row, x0, L0, kk, mlast, ax, ay, az, bx, by, bz, d1sq, zero_end, fallback, tmp,
                   shared, rx, ry, rz, dx, dy, dz):
    """Fill the interior pixels of one segment of S = 2^kk pixels by level-order bisection.

    The general path (k >= 3, and the fallbacks at any k); segments of k <= 2 take `bisect_small`. It is
    called, not inlined: inlined, it made the paper's k = 2 setting ~20 % slower on 6-pixel spans (17.6
    against 14.9 ns/px), at a cost of ~15 % for k = 5 on long spans (4.5 against 3.9 ns/px).

    The segment starts at span pixel L0 (out x = x0 + L0); its unit ends A (offset 0) and B (offset S) are
    given, and A is already in `out`, as is B when mlast == S; d1sq = 2 + 2 A.B, `fallback` whether it is
    too small to trust or an end is zero. mlast is the segment's last offset inside the span (1..S);
    offsets past it are not written, and of those only the parents of in-span pixels are computed.
    Per-point divisors are kept in tmp[c, 0, L0 + offset]. (rx.., dx..): the span's raw start and
    increment, for the antiparallel fallback.
    """
    S = 1 << kk
    xs = x0 + L0
    if fallback:
        done, d1sq = _fallback(out, c, row, xs, L0, S, mlast, ax, ay, az, bx, by, bz, zero_end,
                               rx, ry, rz, dx, dy, dz)
        if done:
            return
    # beyond-the-span point needed as the right parent of the straddling interval (registers)
    qx, qy, qz = bx, by, bz
    # level 1
    h = S >> 1
    d, mx, my, mz = _midpoint(ax, ay, az, bx, by, bz, d1sq, shared)
    qd = d
    if h <= mlast:
        store3(out, c, row, xs + h, mx, my, mz)
        tmp[c, 0, L0 + h] = d
    else:
        qx, qy, qz = mx, my, mz
    dl = d
    j0 = 2
    if mlast == S and kk >= 2:
        # full segment: level 2 straight from registers (the same formula; saves the loop and the reloads)
        h2 = h >> 1
        if shared:
            dl = np.sqrt(TWO + dl)
            inv = ONE / dl
            px, py, pz = (ax + mx) * inv, (ay + my) * inv, (az + mz) * inv
            sx, sy, sz = (mx + bx) * inv, (my + by) * inv, (mz + bz) * inv
        else:
            dq = np.sqrt(TWO + d)
            px, py, pz = (ax + mx) / dq, (ay + my) / dq, (az + mz) / dq
            dr = np.sqrt(TWO + d)
            sx, sy, sz = (mx + bx) / dr, (my + by) / dr, (mz + bz) / dr
            if kk > 2:
                tmp[c, 0, L0 + h2] = dq
                tmp[c, 0, L0 + h + h2] = dr
        store3(out, c, row, xs + h2, px, py, pz)
        store3(out, c, row, xs + h + h2, sx, sy, sz)
        j0 = 3
    for j in range(j0, kk + 1):
        h = S >> j
        step = h + h
        sh = kk - j + 1  # l >> sh = index of the interval at this level
        if shared:
            dl = np.sqrt(TWO + dl)
            inv = ONE / dl
        for l in range(0, mlast, step):
            r = l + step
            m = l + h
            lx, ly, lz = out[c, row, xs + l], out[c + 1, row, xs + l], out[c + 2, row, xs + l]
            if r <= mlast:
                vx, vy, vz = out[c, row, xs + r], out[c + 1, row, xs + r], out[c + 2, row, xs + r]
            else:
                vx, vy, vz = qx, qy, qz
            if shared:
                mx, my, mz = (lx + vx) * inv, (ly + vy) * inv, (lz + vz) * inv
                d = dl
            else:
                if (l >> sh) & 1:
                    dp = tmp[c, 0, L0 + l]
                elif r <= mlast:
                    dp = tmp[c, 0, L0 + r]
                else:
                    dp = qd
                d = np.sqrt(TWO + dp)
                mx, my, mz = (lx + vx) / d, (ly + vy) / d, (lz + vz) / d
            if m <= mlast:
                store3(out, c, row, xs + m, mx, my, mz)
                if not shared:
                    tmp[c, 0, L0 + m] = d
            else:
                qx, qy, qz = mx, my, mz
                qd = d


@kernel(stage="normalize")
def _next_end(L0, last, S, k, tail, x, y, z, dx, dy, dz, Dx, Dy, Dz):
    """The next segment from span pixel L0: its depth and size, its last in-span offset mlast (= size
    when its end lies in the span), its raw end by the DDA step and that end normalised. No array goes
    in: an inlined function that takes one and branches keeps its reference count per call (measured
    here: 6.3 -> 9.3 ns/px)."""
    kk, size, ex, ey, ez = plan_segment(L0, last, S, k, tail, dx, dy, dz, Dx, Dy, Dz)
    x, y, z = step3(x, y, z, ex, ey, ez)
    bx, by, bz = normalize3(x, y, z)
    mlast = last - L0
    if mlast > size:
        mlast = size
    return kk, size, mlast, x, y, z, bx, by, bz


@kernel(stage="normalize")
def _segment_d1sq(ax, ay, az, bx, by, bz):
    """2 + 2 cos theta of a segment's unit ends, and whether either end is the zero vector."""
    cs = ax * bx + ay * by + az * bz
    d0 = cs + cs
    zero_end = (ax == ZERO and ay == ZERO and az == ZERO) or (bx == ZERO and by == ZERO and bz == ZERO)
    return TWO + d0, zero_end


@kernel(stage="normalize", inline="always")
def _fill(n, a0, da, c, out, row, x0, tmp, k, tail, shared, general):
    """The vector whose components start at c of one span (module docstring), segments of 2^k pixels
    (k = 0: every pixel an end, i.e. Phong). `general` (a constant in each caller, so the other branch
    compiles away): every k and the fallbacks, or k <= 2 only, returning True where a segment needs a
    fallback (having written part of the span)."""
    S = 1 << k
    rx, ry, rz, dx, dy, dz = span_vector(a0, da, c)
    ax, ay, az = normalize3(rx, ry, rz)
    store3(out, c, row, x0, ax, ay, az)
    if n == 1:
        return False
    Dx, Dy, Dz = scale3(dx, dy, dz, np.float32(S))
    x, y, z = rx, ry, rz
    last = n - 1
    L0 = 0
    while L0 < last:
        kk, size, mlast, x, y, z, bx, by, bz = _next_end(L0, last, S, k, tail, x, y, z, dx, dy, dz, Dx, Dy, Dz)
        if mlast == size:
            store3(out, c, row, x0 + L0 + size, bx, by, bz)
        if kk > 0:
            d1sq, zero_end = _segment_d1sq(ax, ay, az, bx, by, bz)
            fallback = d1sq < STABLE_D1SQ or zero_end
            if kk <= 2 and not fallback:
                bisect_small(out, c, row, x0 + L0, kk, mlast, ax, ay, az, bx, by, bz, d1sq, shared)
            elif general:
                bisect_segment(out, c, row, x0, L0, kk, mlast, ax, ay, az, bx, by, bz, d1sq, zero_end,
                               fallback, tmp, shared, rx, ry, rz, dx, dy, dz)
            else:
                return True
        ax, ay, az = bx, by, bz
        L0 += size
    return False


@kernel(stage="normalize")
def fill_binary(n, a0, da, c, out, row, x0, tmp, params):
    """The vector whose components start at c of one span, by combined linear + binary interpolation, any
    fixed k, with the fallbacks; see the module docstring (k=auto: `_auto_batch`, which chooses k from all
    of a span's vectors)."""
    _fill(n, a0, da, c, out, row, x0, tmp, params[K_AT], params[TAIL_AT] == EXACT, params[DIVISOR_AT] == SHARED, True)


@kernel(stage="normalize", inline="always")
def fill_binary_small(n, a0, da, c, out, row, x0, params):
    """`fill_binary` for k <= 2 (the paper's setting) without its general path and its fallbacks: the same
    points by the same formulas. Returns True, having written part of the span, where a segment needs a
    fallback (zero or nearly antiparallel ends): the caller fills that span again with `fill_binary`."""
    return _fill(n, a0, da, c, out, row, x0, a0, params[K_AT], params[TAIL_AT] == EXACT, params[DIVISOR_AT] == SHARED,
                 False)


@kernel(stage="normalize")
def _small_batch(count, ns, xs, rows, A0, DA, nvec, out, a0, da, params, redo):
    """k <= 2: the span loop around `fill_binary_small`, in a function of its own with no call in it; the
    spans that need a fallback are listed in `redo` (as float32: span indices < 2^24). Returns how many.
    The list is written without a branch: a store under an `if` in the loop cost 0.7 ns/px (7.45 against
    6.76 on 6-pixel spans)."""
    m = 0
    if nvec == 1:  # no vector loop of one trip (as spans.batch.generic_batch)
        for s in range(count):
            load_span(A0, DA, s, a0, da)
            bad = fill_binary_small(ns[s], a0, da, 0, out, rows[s], xs[s], params)
            redo[m] = np.float32(s)  # branch-free: kept only where bad
            m += 1 if bad else 0
        return m
    for s in range(count):
        load_span(A0, DA, s, a0, da)
        bad = False
        for j in range(nvec):
            bad |= fill_binary_small(ns[s], a0, da, 3 * j, out, rows[s], xs[s], params)
        redo[m] = np.float32(s)
        m += 1 if bad else 0
    return m


@kernel(stage="normalize")
def _general_batch(count, ns, xs, rows, A0, DA, nvec, out, tmp, a0, da, params):
    for s in range(count):
        load_span(A0, DA, s, a0, da)
        for j in range(nvec):
            fill_binary(ns[s], a0, da, 3 * j, out, rows[s], xs[s], tmp, params)


@kernel(stage="normalize")
def _fill_k(n, a0, da, c, out, row, x0, tmp, k, tail, shared):
    """`fill_binary` at a k chosen for the span (k=auto), called: one copy of the general path."""
    _fill(n, a0, da, c, out, row, x0, tmp, k, tail, shared, True)


@kernel(stage="normalize")
def _auto_batch(count, ns, xs, rows, A0, DA, nvec, out, tmp, a0, da, tail, shared, lim, redo):
    """k=auto, layout=scalar: per span, k from the error bound of all its vectors (`bound.choose_k`), then
    every vector filled at that k: k <= 2 by the straight-line path of `_small_batch` (inlined), a larger
    k by the general path (called). The spans of k <= 2 that need a fallback are listed in `redo` (as
    `_small_batch` does); returns how many."""
    m = 0
    for s in range(count):
        load_span(A0, DA, s, a0, da)
        n = ns[s]
        kk = choose_k(n, a0, da, nvec, tail, lim)
        bad = False
        if kk <= 2:
            for j in range(nvec):
                bad |= _fill(n, a0, da, 3 * j, out, rows[s], xs[s], a0, kk, tail, shared, False)
        else:
            for j in range(nvec):
                _fill_k(n, a0, da, 3 * j, out, rows[s], xs[s], tmp, kk, tail, shared)
        redo[m] = np.float32(s)  # branch-free: kept only where bad
        m += 1 if bad else 0
    return m


@kernel(stage="normalize")
def _auto_soa(b, nvec, out, tmp, tail, shared, lim):
    """k=auto, layout=soa: k per span as `_auto_batch`; the spans of each k then go through the vectorised
    passes together (a gathered sub-batch per k), those of k = 0 (Phong) through the scalar fill."""
    count, ns, xs, rows, A0, DA = b
    a0 = np.empty(A0.shape[1], A0.dtype)
    da = np.empty(A0.shape[1], A0.dtype)
    ks = np.empty(count, np.int64)
    for s in range(count):
        load_span(A0, DA, s, a0, da)
        ks[s] = choose_k(ns[s], a0, da, nvec, tail, lim)
        if ks[s] == 0:
            for j in range(nvec):
                _fill_k(ns[s], a0, da, 3 * j, out, rows[s], xs[s], tmp, 0, tail, shared)
    for k in range(1, K_MAX + 1):
        idx = np.nonzero(ks[:count] == k)[0]
        if len(idx) == 0:
            continue
        sub = (len(idx), ns[idx], xs[idx], rows[idx], A0[idx], DA[idx])
        soa_batch(sub, nvec, out, tmp, k, tail, shared, STABLE_D1SQ, DEGEN_D1SQ)


# The batch loops, one per branch of the parameters (`variant` picks one from a spec, and only that one is
# compiled: `spans.dispatch`). Each is the span loop found fastest by elimination on the 6-pixel spans of
# 100-px triangles (docs/design.md): code for a rare case in the span loop, even never run, costs every span
# (6.5 ns/px without it; 8.6 with the general path's call, 10.0 with the fallback inlined).


@kernel(inline="always")
def small_batch(b, nvec, out, scratch, params):
    """layout=scalar, k <= 2: `fill_binary_small` in a loop of its own; the rare spans with a zero or
    antiparallel segment are filled again afterwards by `fill_binary`."""
    count, ns, xs, rows, A0, DA = b
    tmp, a0, da = scratch
    redo = tmp[tmp.shape[0] - 1, 0]  # the last plane: fill_binary's per-point divisors use plane c only
    m = _small_batch(count, ns, xs, rows, A0, DA, nvec, out, a0, da, params, redo)
    for i in range(m):
        s = int(redo[i])
        load_span(A0, DA, s, a0, da)
        for j in range(nvec):
            fill_binary(ns[s], a0, da, 3 * j, out, rows[s], xs[s], tmp, params)


@kernel(inline="always")
def general_batch(b, nvec, out, scratch, params):
    """layout=scalar, k >= 3: every span by the general path."""
    count, ns, xs, rows, A0, DA = b
    tmp, a0, da = scratch
    _general_batch(count, ns, xs, rows, A0, DA, nvec, out, tmp, a0, da, params)


@kernel(inline="always")
def soa_layout_batch(b, nvec, out, scratch, params):
    """layout=soa, fixed k: `binary_soa.soa_batch`."""
    soa_batch(b, nvec, out, scratch.tmp, params[K_AT], params[TAIL_AT] == EXACT, params[DIVISOR_AT] == SHARED,
              STABLE_D1SQ, DEGEN_D1SQ)


@kernel(inline="always")
def auto_batch(b, nvec, out, scratch, params):
    """k=auto, layout=scalar: `_auto_batch`, then the spans of k <= 2 that need a fallback again."""
    count, ns, xs, rows, A0, DA = b
    tmp, a0, da = scratch
    lim = np.float32(params[BUDGET_AT] * BUDGET_TO_LIMIT)
    tail, shared = params[TAIL_AT] == EXACT, params[DIVISOR_AT] == SHARED
    redo = tmp[tmp.shape[0] - 1, 0]
    m = _auto_batch(count, ns, xs, rows, A0, DA, nvec, out, tmp, a0, da, tail, shared, lim, redo)
    for i in range(m):
        s = int(redo[i])
        load_span(A0, DA, s, a0, da)
        kk = choose_k(ns[s], a0, da, nvec, tail, lim)
        for j in range(nvec):
            _fill_k(ns[s], a0, da, 3 * j, out, rows[s], xs[s], tmp, kk, tail, shared)


@kernel(inline="always")
def auto_soa_batch(b, nvec, out, scratch, params):
    """k=auto, layout=soa: `_auto_soa`."""
    lim = np.float32(params[BUDGET_AT] * BUDGET_TO_LIMIT)
    _auto_soa(b, nvec, out, scratch.tmp, params[TAIL_AT] == EXACT, params[DIVISOR_AT] == SHARED, lim)


VARIANTS = {"small": small_batch, "general": general_batch, "soa": soa_layout_batch, "auto": auto_batch,
            "auto-soa": auto_soa_batch}


def variant(values: dict) -> str:
    """The batch loop a spec's parameters select (a key of VARIANTS)."""
    soa = values.get("layout") == "soa"
    if values["k"] == "auto":
        return "auto-soa" if soa else "auto"
    if soa:
        return "soa"
    return "small" if int(values["k"]) <= 2 else "general"


# ------------------------------------------------------------------------------------- closed forms


def bisect_points(m: int, kk: int) -> int:
    """Points that bisect_segment computes in a segment of 2^kk pixels whose last in-span offset is m:
    level j (1..kk) computes one point per interval of 2^(kk-j+1) pixels starting before m."""
    S = 1 << kk
    return sum(-(-m * (1 << (j - 1)) // S) for j in range(1, kk + 1))


def _bisect_counts(m, kk, shared):
    """Counts of one segment's bisection (non-degenerate ends)."""
    P = bisect_points(m, kk)
    # cos = A.B (3 mul, 2 add), d0 = cos + cos, d1^2 = 2 + d0; stability test + 2 zero-end tests
    c = ops(mul=3, add=4, cmp=3)
    if shared:
        # d_j: sqrt (+ 1 add for j >= 2) and 1/d_j once per level; each point 3 add + 3 mul
        return add(c, ops(add=3 * P + (kk - 1), mul=3 * P, div=kk, sqrt=kk))
    # level 1: (A+B)/d_1: 3 add, 3 div, 1 sqrt; deeper points: d = sqrt(2 + d_parent) (+1 add)
    return add(c, ops(add=4 * P - 1, div=3 * P, sqrt=P))


def _segment_sizes(X, k, exact):
    """The depths kk of a span's segments, in order (the walk of `fill_binary` and `segment_size`)."""
    S, last, L0, out = 1 << k, X - 1, 0, []
    while L0 < last:
        if L0 + S > last and exact:
            kk = (last - L0).bit_length() - 1
        else:
            kk = k
        out.append(kk)
        L0 += 1 << kk
    return out


def soa_counts(X, k, exact, shared):
    """layout=soa: every endpoint normalised and tested for zero; every segment bisected to depth k
    whatever its size (binary_soa's docstring)."""
    sizes = _segment_sizes(X, k, exact)
    ip, nm = zero(), zero()
    for _ in range(len(sizes) + 1):
        add(nm, NORMALIZE3)
        add(nm, ops(cmp=3))  # x == 0, y == 0, z == 0
    if X == 1:
        return ip, nm
    add(ip, SCALE3)
    for kk in sizes:
        add(ip, STEP3)
        if kk != k:
            add(ip, SCALE3)
        # level 1: A.B, 2 + 2 cos, A + B, |A + B|^2, d_1, M; the stability test and the fallback flag
        # (antiparallel, either end zero: 3 tests), tested again when the points are copied (kk > 0)
        add(nm, ops(add=9, mul=6 + 3 * shared, cmp=4 + (kk > 0), sqrt=1, div=1 if shared else 3))
        for j in range(2, k + 1):
            pts = 1 << (j - 1)
            if shared:
                add(nm, ops(add=1 + 3 * pts, sqrt=1, div=1, mul=3 * pts))
            else:
                add(nm, ops(add=4 * pts, sqrt=pts, div=3 * pts))
    return ip, nm


def auto_counts(X, p, kk, peaks=0):
    """k=auto, one vector (N): the counts of the k chosen for the span (kk; k = 0: every pixel a segment end)
    and of the choice (`bound.choice_counts`: the same for every k; `peaks`: 1 where the vector's bound is
    at its peak, `bound.peaks_all`)."""
    from .bound import choice_counts

    ip, nm = counts(X, {**p, "k": kk}) if kk > 0 else _phong_dda_counts(X)
    if X > 2:
        add(nm, choice_counts(1, peaks))
    return ip, nm


def _phong_dda_counts(X):
    """k = 0: segments of one pixel, every end normalised (Phong by DDA)."""
    ip, nm = zero(), dict(NORMALIZE3)
    if X > 1:
        add(ip, ops(mul=3))
        add(ip, STEP3, X - 1)
        add(nm, NORMALIZE3, X - 1)
    return ip, nm


def counts(X, p):
    """Segment ends by DDA (3 add) and normalize3; each segment's bisection; the exact tail's segments.
    k=auto depends on the span's vectors: `auto_counts` with the k chosen."""
    if p["k"] == "auto":
        raise MethodSpecError("binary:k=auto: its counts depend on the span's vectors (k is chosen per span); "
                              "they are counted from the run (shadelab ops -m binary:k=auto)")
    k, exact, shared = int(p["k"]), p["tail"] == "exact", p["divisor"] == "shared"
    if p.get("layout") == "soa":
        return soa_counts(X, k, exact, shared)
    S = 1 << k
    ip, nm = zero(), dict(NORMALIZE3)
    if X == 1:
        return ip, nm
    last = X - 1
    add(ip, SCALE3)
    nseg = last // S if exact else -(-last // S)
    for s in range(nseg):
        add(ip, STEP3)
        add(nm, NORMALIZE3)
        add(nm, _bisect_counts(min(S, last - s * S), k, shared))
    if exact:
        rem = last - nseg * S
        for b in range(k - 1, -1, -1):
            if rem & (1 << b):
                add(ip, SCALE3)
                add(ip, STEP3)
                add(nm, NORMALIZE3)
                if b > 0:
                    add(nm, _bisect_counts(1 << b, b, shared))
    return ip, nm


K = Param("k", 2, "int", "segments of 2^k pixels; auto: k per span from the error bound and `budget`",
          lo=1, hi=10, words=(("auto", 0),))
TAIL = Param("tail", "extend", "choice",
             "extend: the last segment reaches past the span end (extrapolated endpoint, the paper's rule); "
             "exact: the remainder is covered by smaller power-of-two segments ending on the span",
             choices=("extend", "exact"))
DIVISOR = Param("divisor", "per-point", "choice",
                "per-point: every interior point computes d = sqrt(2 + d_parent) and 3 divisions (the paper's "
                "count); shared: d_j and 1/d_j once per level per segment, 3 multiplications per point",
                choices=("per-point", "shared"))
LAYOUT = Param("layout", "scalar", "choice",
               "scalar: span by span in registers (pruned at the span's end); soa: every segment of a batch "
               "at once, level by level in vector loops (spans/binary_soa.py)",
               choices=("scalar", "soa"))
BUDGET = Param("budget", DEFAULT_BUDGET, "float",
               "k=auto: the largest error allowed against exact Phong, in degrees of normal angle (each span "
               "gets the largest k whose bound stays within it; docs/methods.md)", lo=0.0, hi=90.0,
               only_with=("k", "auto"))
PARAMS = (K, TAIL, DIVISOR, LAYOUT, BUDGET)

# what the kernels read, by name (registry.slots): positions and codes from the declaration above
K_AT, TAIL_AT, DIVISOR_AT, LAYOUT_AT, BUDGET_AT = slots(PARAMS, "k", "tail", "divisor", "layout", "budget")
AUTO = dict(K.words)["auto"]
EXACT = TAIL.choices.index("exact")
SHARED = DIVISOR.choices.index("shared")
SOA = LAYOUT.choices.index("soa")
BUDGET_TO_LIMIT = FLOAT_UNIT * budget_limit(1.0)  # the encoded budget -> 8 budget in radians (bound.choose_k)

METHOD = register(Method("binary", Kind.UNIT, Inputs.VECTORS,
                         "the paper: DDA to 2^k-pixel segment ends, normalise those, bisect the interior by (1)",
                         params=PARAMS, variants=VARIANTS, variant=variant, counts=counts,
                         scratch=4 << K.hi))  # soa: a point table of >= 2 segments of 2^k points, x 2
