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

k per span: the largest k (0..10, and no larger than the span needs) with 4^k / 8 * M <= budget, M the
largest |psi''| of the span's vectors (N, and L, V where they are interpolated: the largest bound
decides), found by multiplying M by 4 against the threshold 8 * budget (the table 8 B / 4^k, walked).
k = 0 is Phong (every pixel a segment end): what the span gets when even 2-pixel segments would exceed
the budget. With tail=extend the last segment reaches up to S - 1 pixels past the span, so M is taken
over x in 0 .. 2 (n - 1) and k is at most ceil(log2(n - 1)) (a larger k only extrapolates further).
"""
import math

import numpy as np

from .._jit import ZERO, kernel
from .counts import add, ops, zero

K_MAX = 10
#: max over u of 2|u| / (1 + u^2)^2 (at u = 1/sqrt(3)): 3 sqrt(3) / 8
PEAK = np.float32(3.0 * math.sqrt(3.0) / 8.0)
THIRD = np.float32(1.0 / 3.0)
FOUR = np.float32(4.0)


@kernel(stage="normalize")
def curvature_max(ax, ay, az, dx, dy, dz, X):
    """max |psi''| (radians per pixel^2) of the directions of a + x d over x in [0, X] (module doc);
    inf where the line passes through the zero vector. The same operations whatever the data (selections,
    no branches of arithmetic), so its count is one closed form (`CHOICE_PER_VECTOR`)."""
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


@kernel
def k_cap(n, exact):
    """The largest k a span of n pixels uses: floor(log2(n - 1)) with tail=exact (a larger segment is cut
    to those anyway), ceil(log2(n - 1)) with tail=extend; at most K_MAX. Integers only."""
    last = n - 1
    k = 0
    if exact:
        while (2 << k) <= last and k < K_MAX:
            k += 1
    else:
        while (1 << k) < last and k < K_MAX:
            k += 1
    return k


@kernel(stage="normalize", inline="always")
def choose_k(n, a0, da, nvec, exact, lim):
    """k for one span (module doc): the largest k <= k_cap whose bound 4^k M / 8 <= budget, lim = 8 budget
    (radians); M the largest max |psi''| of the span's nvec vectors."""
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
    while k < kmax and M <= lim:  # the thresholds 8 B / 4^k, walked: M 4^(k+1) <= 8 B
        k += 1
        M = M * FOUR
    return k


@kernel
def choose_all(count, ns, A0, DA, nvec, exact, lim, a0, da, ks):
    """choose_k for every span of a batch into ks (the histogram of `shadelab ops` and the study)."""
    for s in range(count):
        for c in range(A0.shape[1]):
            a0[c] = A0[s, c]
            da[c] = DA[s, c]
        ks[s] = choose_k(ns[s], a0, da, nvec, exact, lim)


#: curvature_max's operations, the same for every span: p, q, s (9 mul 6 add), D (2 mul 1 add, 1 cmp),
#: w1 (1 mul 1 add), t and -t (1 mul 1 sqrt 1 add), the peak test (4 cmp), the peak (2 mul 1 div), s1
#: (1 mul 2 add), e0, e1 and their squares (4 mul 2 div), the larger (1 cmp), 2 sqrt(D) sqrt(ee) (2 sqrt 1 mul 1 add)
CHOICE_PER_VECTOR = ops(mul=21, add=12, div=3, sqrt=3, cmp=6)


def choice_counts(nvec: int, k: int, kmax: int) -> dict:
    """Counts of choose_k on a span of > 2 pixels: curvature_max and the running maximum per vector, then
    the walk of the thresholds to k (one x4 and one test per step, the test skipped at kmax)."""
    c = zero()
    add(c, CHOICE_PER_VECTOR, nvec)
    add(c, ops(cmp=nvec + k + (1 if k < kmax else 0), mul=1 + k))
    return c


def budget_limit(budget_deg: float) -> np.float32:
    """8 * budget in radians, the threshold `choose_k` compares 4^k M against."""
    return np.float32(8.0 * math.radians(budget_deg))


def curvature_max64(a, d, X: float) -> float:
    """curvature_max in float64, for the tests (the same formula)."""
    a, d = np.asarray(a, np.float64), np.asarray(d, np.float64)
    p, q, s = a @ d, d @ d, a @ a
    if q == 0:
        return 0.0  # constant (the kernel's 0/0 is NaN there, which the span's maximum passes over)
    D = max(s * q - p * p, 0.0)
    w1 = p + q * X
    t = math.sqrt(D / 3)
    if (p <= t <= w1) or (p <= -t <= w1):
        return math.inf if D == 0 else float(PEAK) * q * q / D
    if D == 0:
        return 0.0
    s1 = s + X * (p + w1)
    return 2 * math.sqrt(D) * max(abs(p) / (s * s), abs(w1) / (s1 * s1))


def segment_bound(S: int, M: float) -> float:
    """The bound in radians on a segment of S pixels where max |psi''| is M: S^2 M / 8."""
    return S * S * M / 8.0


def chosen_k(spec, ns, A0, DA, nvec: int = 1) -> np.ndarray:
    """The k that `spec` (binary:k=auto,...) chooses for each span of (ns, A0, DA): what its kernels use
    (the same `choose_k`), for histograms and the study."""
    from .registry import parse_method

    ms = parse_method(spec)
    if ms.params.get("k") != "auto":
        raise ValueError(f"{ms}: k is fixed, nothing is chosen")
    ns = np.ascontiguousarray(ns, np.int64)
    A0 = np.ascontiguousarray(A0, np.float32)
    DA = np.ascontiguousarray(DA, np.float32)
    ks = np.zeros(len(ns), np.int64)
    C = A0.shape[1]
    choose_all(len(ns), ns, A0, DA, nvec, ms.params["tail"] == "exact", budget_limit(ms.params["budget"]),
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
