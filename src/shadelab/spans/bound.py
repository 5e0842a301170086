"""`binary:k=auto`: the error bound of binary interpolation over one span, and the k it chooses per span.

Derivation (docs/methods.md, "k=auto"). A span's raw vectors lie on the line r(x) = a + x d (x in pixels),
so their directions lie on one great circle, at angle psi(x) along it. Binary interpolation's segment
ends are exact Phong (normalised DDA values) and its interior points are exact angle bisectors, i.e. slerp
between the ends: along the circle they linearly interpolate psi between the segment's ends. The error at a
pixel is therefore the linear-interpolation error of psi, and over a segment of S pixels

    |error| <= S^2 / 8 * max |psi''|,        psi'' = -2 |r x d| (r . d) / |r|^4

(psi' = |r x d| / |r|^2). With w = r . d (linear in x) and D = |a x d|^2 = |a|^2 |d|^2 - (a . d)^2,
|psi''| = 2 sqrt(D) |w| / |r|^4 is largest where |w| = sqrt(D / 3), at (3 sqrt 3 / 8) |d|^4 / D; on an
interval of x that does not hold that point, it is largest at an end. So the bound needs the span's two
end vectors and nothing else: no trigonometry, ~25 flops, 1 sqrt and 2 divisions per vector and span.

k per span (`choose_k`), in closed form: the largest k (0..10, and no larger than the span needs) with
4^k / 8 * M <= budget, M the largest |psi''| of the span's vectors (N, and L, V where they are interpolated:
the largest bound decides), i.e. k = floor(log4(8 B / M)), clamped. No loop over k and no square root:
squared, each vector's condition is F 16^k / lim^2 <= R (lim = 8 B), for the peak where it lies on the
span (a branch), else for each end (the smaller room kept). Multiplying a float32 by 16^k adds 4k to its
exponent, so the largest such k is (bits(R) - bits(F / lim^2)) >> 25 on the float32 bit patterns read as
integers: the float32 comparison a walk of the thresholds 8 B / 4^k makes, without the walk.
D = |a x d|^2 comes from the cross product (|a|^2 |d|^2 - (a . d)^2 cancels in float32 where d is nearly
parallel to a: the walk it replaced, `choose_k_walk`, chose k from rounding noise there), and the
quantities are in units of |a|^2 (one division), so the fourth powers neither under- nor overflow. The
kernels' k is the float64 choice (`chosen_k64`) on every recorded span of every shared mesh
(tests/test_kauto.py). k = 0 is Phong (every pixel a segment end): what the span gets when even 2-pixel
segments would exceed the budget. With tail=extend the last segment reaches up to S - 1 pixels past the
span, so M is taken over x in 0 .. 2 (n - 1) and k is at most ceil(log2(n - 1)) (a larger k only
extrapolates further).
"""
import math

import numba
import numpy as np

from .._jit import COUNTING, ONE, ZERO, kernel
from .counts import add, ops, zero

K_MAX = 10
#: max over u of 2|u| / (1 + u^2)^2 (at u = 1/sqrt(3)): 3 sqrt(3) / 8
PEAK = np.float32(3.0 * math.sqrt(3.0) / 8.0)
PEAK2 = np.float32(27.0 / 64.0)
THIRD = np.float32(1.0 / 3.0)
FOUR = np.float32(4.0)
#: a room no vector limits (a constant vector: d = 0, no curvature)
FREE = np.int32(1 << 30)
ONE_BITS = np.int32(0x3F800000)  # bits(1.0)

if COUNTING or numba.config.DISABLE_JIT:
    _F32, _I32 = np.float32, np.int32  # numpy's own (the counter gives the kernel modules a counting np)

    def f32_bits(x):
        """The bit pattern of float32 x as an int32 (uncompiled: plain Python, no float operation)."""
        return int(_F32(getattr(x, "v", x)).view(_I32))
else:
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def _bitcast_f32(typingctx, x):
        def codegen(context, builder, signature, args):
            return builder.bitcast(args[0], ir.IntType(32))
        return types.int32(types.float32), codegen

    @kernel(inline="always")
    def f32_bits(x):
        """The bit pattern of float32 x as an int32 (a register move, no arithmetic): for x >= 0 it orders
        as x does, and x * 2^m has the pattern + m << 23 while x * 2^m stays a normal number."""
        return _bitcast_f32(x)


@kernel(inline="always")
def log2_floor(m):
    """floor(log2(m)) of an integer 1 <= m < 2^24, from the exponent of float32(m) (exact there)."""
    return (f32_bits(np.float32(m)) >> 23) - 127


@kernel(stage="normalize", inline="always")
def curvature_max(ax, ay, az, dx, dy, dz, X):
    """max |psi''| (radians per pixel^2) of the directions of a + x d over x in [0, X] (module doc);
    inf where the line passes through the zero vector. The reference evaluation of the bound (tests and
    the old choice's timing in benchmarks/kauto_choice_cost.py); `curvature_room` is what the kernels run."""
    p = ax * dx + ay * dy + az * dz
    q = dx * dx + dy * dy + dz * dz
    s = ax * ax + ay * ay + az * az
    D = s * q - p * p
    D = D if D > ZERO else ZERO  # rounding: the line is radial
    w1 = p + q * X
    t = np.sqrt(D * THIRD)
    nt = ZERO - t
    inside = ((p <= t) & (w1 >= t)) | ((p <= nt) & (w1 >= nt))
    peak = PEAK * (q * q) / D  # D = 0 with the peak inside: the line crosses the origin, inf (d = 0: NaN)
    s1 = s + X * (p + w1)
    e0 = p / (s * s)
    e1 = w1 / (s1 * s1)
    e0 = e0 * e0
    e1 = e1 * e1
    ee = e0 if e0 > e1 else e1
    rD = np.sqrt(D)
    ends = (rD + rD) * np.sqrt(ee)
    return peak if inside else ends


@kernel(stage="normalize", inline="always")
def _room_setup(ax, ay, az, dx, dy, dz, X):
    """What both cases of `curvature_room` need, in units of |a|^2: u = |d|^2, p = a . d, D = |a x d|^2
    (from the cross product: no cancellation where d is nearly parallel to a), w1 = r(X) . d, p^2, w1^2,
    and whether the peak of |psi''| (|w| = sqrt(D / 3)) lies on [0, X]: the range of |w| over the span
    holds sqrt(D / 3), tested squared (|w| ranges from 0 where w changes sign on the span)."""
    s = ax * ax + ay * ay + az * az
    p = ax * dx + ay * dy + az * dz
    q = dx * dx + dy * dy + dz * dz
    cx = ay * dz - az * dy
    cy = az * dx - ax * dz
    cz = ax * dy - ay * dx
    inv = ONE / s
    u = q * inv
    p = p * inv
    D = (cx * cx + cy * cy + cz * cz) * (inv * inv)
    w1 = p + u * X
    p2 = p * p
    w2 = w1 * w1
    t2 = D * THIRD
    hi = p2 if p2 > w2 else w2
    lo = p2 if p2 < w2 else w2
    lo = lo if p * w1 > ZERO else ZERO
    return (hi >= t2) & (lo <= t2), q, u, p, D, w1, p2, w2


@kernel(stage="normalize", inline="always")
def curvature_room(ax, ay, az, dx, dy, dz, X, ilim2):
    """The room of one vector's bound: the largest k with 4^k max|psi''| <= lim over x in [0, X] is
    room >> 25 (module doc), ilim2 = 1 / lim^2. Squared, in units of |a|^2 (`_room_setup`): the peak
    (3 sqrt3 / 8) u^2 / D where it lies on the span, else the larger end value 2 sqrt(D) |w| / |r|^4, each
    end's room taken and the smaller kept. The two cases are a branch (computing both and selecting measured
    twice as slow), so the count has two forms (`CHOICE_PEAK`, `CHOICE_ENDS`). a = 0 gives NaN (room < 0:
    k = 0, the line starts at the origin), d = 0 the room `FREE`."""
    inside, q, u, p, D, w1, p2, w2 = _room_setup(ax, ay, az, dx, dy, dz, X)
    if inside:  # PEAK^2 u^4 16^k / lim^2 <= D^2
        u2 = u * u
        room = f32_bits(D * D) - f32_bits(PEAK2 * u2 * u2 * ilim2)
        return room if q > ZERO else FREE
    # 4 D w^2 16^k / lim^2 <= |r|^8, at x = 0 (|r|^8 = 1) and at x = X
    s1 = ONE + X * (p + w1)
    s14 = s1 * s1
    s14 = s14 * s14
    c = FOUR * D * ilim2
    r0 = ONE_BITS - f32_bits(c * p2)
    r1 = f32_bits(s14) - f32_bits(c * w2)
    return r0 if r0 < r1 else r1


@kernel
def peaks_all(count, ns, A0, DA, nvec, exact, peaks):
    """How many of each span's nvec vectors take `curvature_room`'s peak case (the same test): which of the
    choice's two count forms each vector runs (`choice_counts`), for the tests."""
    for s in range(count):
        n = ns[s]
        X = np.float32(n - 1) if exact else np.float32(2 * (n - 1))
        m = 0
        for j in range(nvec):
            c = 3 * j
            inside = _room_setup(A0[s, c], A0[s, c + 1], A0[s, c + 2], DA[s, c], DA[s, c + 1], DA[s, c + 2], X)[0]
            m += 1 if inside else 0
        peaks[s] = m


@kernel(inline="always")
def k_cap(n, exact):
    """The largest k a span of n >= 3 pixels uses: floor(log2(n - 1)) with tail=exact (a larger segment
    is cut to those anyway), ceil(log2(n - 1)) with tail=extend; at most K_MAX. From the exponent bits."""
    k = log2_floor(n - 1) if exact else log2_floor(n - 2) + 1
    return k if k < K_MAX else K_MAX


@kernel(stage="normalize", inline="always")
def choose_in(n, a0, da, c0, nvec, X, kmax, lim):
    """The largest k <= kmax with 4^k M / 8 <= budget (lim = 8 budget, radians), M the largest max |psi''|
    over x in [0, X] of the nvec vectors whose components start at c0: the smallest room of the vectors
    (`curvature_room`), shifted, clamped. n >= 3."""
    ilim2 = ONE / (lim * lim)
    r = curvature_room(a0[c0], a0[c0 + 1], a0[c0 + 2], da[c0], da[c0 + 1], da[c0 + 2], X, ilim2)
    for j in range(1, nvec):
        c = c0 + 3 * j
        rj = curvature_room(a0[c], a0[c + 1], a0[c + 2], da[c], da[c + 1], da[c + 2], X, ilim2)
        r = r if r < rj else rj
    k = r >> 25
    k = k if k < kmax else kmax
    return k if k > 0 else 0


@kernel(stage="normalize", inline="always")
def choose_k(n, a0, da, nvec, exact, lim):
    """binary's k for one span (module doc): the largest k <= k_cap whose bound 4^k M / 8 <= budget, lim =
    8 budget (radians); M the largest max |psi''| of the span's nvec vectors. Closed form (`choose_in`)."""
    if n <= 2:
        return 0
    X = np.float32(n - 1) if exact else np.float32(2 * (n - 1))
    return choose_in(n, a0, da, 0, nvec, X, k_cap(n, exact), lim)


@kernel(stage="normalize", inline="always")
def choose_period(n, ax, ay, az, dx, dy, dz, lim):
    """equal-angle:k=auto's re-anchor period 2^k for one vector a + x d of a span: the same bound, over the
    span only (every segment, the last and shorter one too, lies in it), k at most ceil(log2(n - 1)) (a
    period of n - 1 or more is the whole span). 0 for n <= 2 (nothing between the ends). Scalars, no array:
    an inlined function that takes an array and branches keeps its reference count per call."""
    if n <= 2:
        return 0
    k = curvature_room(ax, ay, az, dx, dy, dz, np.float32(n - 1), ONE / (lim * lim)) >> 25
    kmax = k_cap(n, False)
    k = k if k < kmax else kmax
    return k if k > 0 else 0


@kernel(inline="always")
def choose_k_walk(n, a0, da, nvec, exact, lim):
    """The choice as issue 22 made it, kept as the reference the closed form is tested and timed against:
    M by `curvature_max` (3 sqrt, 3 div per vector), then the thresholds 8 B / 4^k walked."""
    if n <= 2:
        return 0
    kmax = k_cap(n, exact)
    X = np.float32(n - 1) if exact else np.float32(2 * (n - 1))
    M = ZERO
    for j in range(nvec):
        c = 3 * j
        m = curvature_max(a0[c], a0[c + 1], a0[c + 2], da[c], da[c + 1], da[c + 2], X)
        if m > M:
            M = m
    k = 0
    M = M * FOUR
    while k < kmax and M <= lim:
        k += 1
        M = M * FOUR
    return k


@kernel
def choose_all(count, ns, A0, DA, nvec, exact, lim, a0, da, ks):
    """choose_k for every span of a batch into ks (the histogram of `shadelab ops` and the study), with
    the copy of each span's inputs that the batch loops make anyway (`batch.load_span`)."""
    for s in range(count):
        for c in range(A0.shape[1]):
            a0[c] = A0[s, c]
            da[c] = DA[s, c]
        ks[s] = choose_k(ns[s], a0, da, nvec, exact, lim)


@kernel
def choose_all_periods(count, ns, A0, DA, nvec, lim, a0, da, ks):
    """choose_period for every vector of every span of a batch into ks (count, nvec): equal-angle:k=auto."""
    for s in range(count):
        for c in range(A0.shape[1]):
            a0[c] = A0[s, c]
            da[c] = DA[s, c]
        for j in range(nvec):
            c = 3 * j
            ks[s, j] = choose_period(ns[s], a0[c], a0[c + 1], a0[c + 2], da[c], da[c + 1], da[c + 2], lim)


@kernel
def choose_all_walk(count, ns, A0, DA, nvec, exact, lim, a0, da, ks):
    """`choose_all` by the reference walk (`choose_k_walk`): the old choice, for its tests and its timing."""
    for s in range(count):
        for c in range(A0.shape[1]):
            a0[c] = A0[s, c]
            da[c] = DA[s, c]
        ks[s] = choose_k_walk(ns[s], a0, da, nvec, exact, lim)


@kernel
def copy_all(count, ns, A0, DA, nvec, exact, lim, a0, da, ks):
    """`choose_all`'s loop and copies without the choice (ks[s] = 0): what the choice adds is the
    difference (benchmarks/kauto_choice_cost.py)."""
    for s in range(count):
        for c in range(A0.shape[1]):
            a0[c] = A0[s, c]
            da[c] = DA[s, c]
        ks[s] = ns[s] & 0


#: `_room_setup`'s operations: |a|^2, a . d, |d|^2 (9 mul 6 add), a x d (6 mul 3 add), 1/|a|^2 (1 div), u, p
#: (2 mul), D (5 mul 2 add), w1 (1 mul 1 add), p^2, w1^2, D/3 (3 mul), the peak test (1 mul, 5 cmp); then the
#: peak case: u^4 PEAK^2 / lim^2 and D^2 (5 mul), d = 0 (1 cmp); or the ends: |r(X)|^2 and its square
#: squared (3 mul 2 add), 4 D / lim^2 (2 mul), times p^2 and w1^2 (2 mul)
CHOICE_PEAK = ops(mul=32, add=12, div=1, cmp=6)
CHOICE_ENDS = ops(mul=34, add=14, div=1, cmp=5)


def choice_counts(nvec: int, peaks: int = 0) -> dict:
    """Counts of choose_k on a span of > 2 pixels: curvature_room per vector, `peaks` of them in the peak
    case (`peaks_all`). 1 / lim^2 is of the batch's constant (hoisted out of the span loop by the compiler;
    the counter sees a plain number there); the smallest room, the shift and the clamp to k_cap are integer
    arithmetic on the bit patterns, which the counter, like every kernel's index arithmetic, does not count.
    The same whatever k comes out."""
    c = zero()
    add(c, CHOICE_PEAK, peaks)
    add(c, CHOICE_ENDS, nvec - peaks)
    return c


def budget_limit(budget_deg: float) -> np.float32:
    """8 * budget in radians, the threshold `choose_k` compares 4^k M against."""
    return np.float32(8.0 * math.radians(budget_deg))


def curvature_max64_rows(a, d, X) -> np.ndarray:
    """curvature_max in float64 for rows of end vectors a, d (m, 3) over x in [0, X] (m,): the same
    formula, D from the cross product; 0 where d = 0 (the kernels' room `FREE`), inf where the line
    crosses the origin. The reference of the tests."""
    a, d = np.asarray(a, np.float64), np.asarray(d, np.float64)
    X = np.broadcast_to(np.asarray(X, np.float64), (len(a),))
    p, q, s = np.einsum("ij,ij->i", a, d), np.einsum("ij,ij->i", d, d), np.einsum("ij,ij->i", a, a)
    c = np.cross(a, d)
    D = np.einsum("ij,ij->i", c, c)
    w1 = p + q * X
    t = np.sqrt(D / 3)
    inside = ((p <= t) & (t <= w1)) | ((p <= -t) & (-t <= w1))
    with np.errstate(all="ignore"):
        peak = np.where(D == 0, np.inf, float(PEAK) * q * q / D)
        s1 = s + X * (p + w1)
        ends = np.where(D == 0, 0.0, 2 * np.sqrt(D) * np.maximum(np.abs(p) / (s * s), np.abs(w1) / (s1 * s1)))
    return np.where(q == 0, 0.0, np.where(inside, peak, ends))


def curvature_max64(a, d, X: float) -> float:
    """`curvature_max64_rows` of one span."""
    return float(curvature_max64_rows(np.reshape(a, (1, 3)), np.reshape(d, (1, 3)), [X])[0])


def chosen_k64(ns, A0, DA, nvec: int, exact: bool, lim: float) -> tuple[np.ndarray, np.ndarray]:
    """The choice in float64 for every span: (k, M), M = the largest `curvature_max64_rows` of the span's
    vectors and k the largest k <= k_cap with 4^k M <= lim. The reference the kernels' closed form is held
    to over the recorded spans of every shared mesh (tests/test_kauto.py)."""
    ns = np.asarray(ns, np.int64)
    X = (ns - 1) if exact else 2 * (ns - 1)
    M = np.zeros(len(ns))
    for j in range(nvec):
        M = np.maximum(M, curvature_max64_rows(A0[:, 3 * j:3 * j + 3], DA[:, 3 * j:3 * j + 3], X))
    last = np.maximum(ns - 1, 1)
    cap = np.floor(np.log2(last)) if exact else np.ceil(np.log2(last))  # exact for integers < 2^50
    cap = np.minimum(cap, K_MAX).astype(np.int64)
    lim = float(lim)
    with np.errstate(all="ignore"):
        k = np.floor(np.log(lim / M) / np.log(4.0))
    k = np.clip(np.nan_to_num(k, nan=0.0, posinf=K_MAX, neginf=0.0), 0, K_MAX).astype(np.int64)
    k += (M * 4.0 ** (k + 1) <= lim) & (k < K_MAX)  # the logarithm's rounding, either way
    k -= (M * 4.0 ** k > lim) & (k > 0)
    k = np.minimum(k, cap)
    k[ns <= 2] = 0
    return k, M


def segment_bound(S: int, M: float) -> float:
    """The bound in radians on a segment of S pixels where max |psi''| is M: S^2 M / 8."""
    return S * S * M / 8.0


def chosen_k(spec, ns, A0, DA, nvec: int = 1) -> np.ndarray:
    """The k that `spec` (binary:k=auto,... or equal-angle:k=auto,...) chooses for each span of (ns, A0, DA):
    what its kernels use (the same `choose_k`, `choose_period`), for histograms and the study. binary: one
    k per span (spans,); equal-angle chooses per vector: (spans, nvec)."""
    from .registry import parse_method

    ms = parse_method(spec)
    if ms.params.get("k") != "auto":
        raise ValueError(f"{ms}: k is fixed, nothing is chosen")
    ns = np.ascontiguousarray(ns, np.int64)
    A0 = np.ascontiguousarray(A0, np.float32)
    DA = np.ascontiguousarray(DA, np.float32)
    C = A0.shape[1]
    lim = budget_limit(ms.params["budget"])
    if ms.name == "equal-angle":
        ks = np.zeros((len(ns), nvec), np.int64)
        choose_all_periods(len(ns), ns, A0, DA, nvec, lim, np.zeros(C, np.float32), np.zeros(C, np.float32), ks)
        return ks
    ks = np.zeros(len(ns), np.int64)
    choose_all(len(ns), ns, A0, DA, nvec, ms.params["tail"] == "exact", lim,
               np.zeros(C, np.float32), np.zeros(C, np.float32), ks)
    return ks


def segment_ends(ns: np.ndarray, ks: np.ndarray, exact: bool) -> int:
    """Normalised segment ends (normalize3 calls) per vector over spans of ns pixels at k = ks: what
    `binary` normalises, the ends of its segments (the span's first pixel included)."""
    total = 0
    for n, k in zip(np.asarray(ns).tolist(), np.asarray(ks).tolist()):
        last, S = n - 1, 1 << k
        if last < 1:
            total += 1
        elif exact:
            total += 1 + last // S + bin(last % S).count("1")
        else:
            total += 1 + -(-last // S)
    return total


def span_error_deg(spec, lengths, a0, da) -> float:
    """The largest angle (degrees) between `spec`'s compiled output (the first vector, N) and float64
    Phong over spans of `lengths` with inputs a0, da (placed side by side in one row)."""
    from .batch import Scratch, SpanBatch
    from .dispatch import fill_spans
    from .registry import METHODS, parse_method

    ms = parse_method(spec)
    n = np.asarray(lengths, np.int64)
    xs = np.concatenate([[0], np.cumsum(n)[:-1]]).astype(np.int64)
    total = int(n.sum())
    out = np.zeros((3, 1, total + 8), np.float32)
    pad = max(m.scratch for m in METHODS.values())
    tmp = np.zeros((3, 1, int(n.max()) + pad + 2), np.float32)
    A0 = np.ascontiguousarray(a0[:, :3], np.float32)
    DA = np.ascontiguousarray(da[:, :3], np.float32)
    fill_spans(ms, ms.iparams, SpanBatch(len(n), n, xs, np.zeros(len(n), np.int64), A0, DA),
               1, out, Scratch(tmp, np.zeros(3, np.float32), np.zeros(3, np.float32)))
    i = np.arange(total) - np.repeat(xs, n)
    s = np.repeat(np.arange(len(n)), n)
    ref = A0[s].astype(np.float64) + i[:, None] * DA[s].astype(np.float64)
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    got = out[:, 0, :total].T.astype(np.float64)
    ang = np.arctan2(np.linalg.norm(np.cross(got, ref), axis=1), np.sum(got * ref, axis=1))
    return float(np.degrees(ang.max()))
