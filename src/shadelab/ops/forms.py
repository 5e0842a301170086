"""Closed forms of the exact operation counts, per method, as functions of the span length X and the method's
parameters (see docs/ops.md). `tests/test_ops.py` holds them against the counting run for X in 1..300.

All interpolate/normalize counts are per vector and scale with nvec (1 for "N", 3 for "NLV"); the shade stage
does not depend on the method: per pixel 15 add, 25 mul, 1 div, 1 sqrt, 10 cmp (Blinn-Phong with one light,
H = normalize(L + V), integer shininess 32 by 5 squarings + 1 multiply, 3 colour channels).
"""
from __future__ import annotations

from ..spans.registry import parse_method

OPS = ("add", "mul", "div", "sqrt", "trig", "pow", "cmp", "neg")


def _z():
    return {op: 0 for op in OPS}


def _d(**kw):
    d = _z()
    d.update(kw)
    return d


def shade(X: int) -> dict:
    return _d(add=15 * X, mul=25 * X, div=X, sqrt=X, cmp=10 * X)


def _phong_scalar(X, p):
    # N += dN for pixels 1..X-1; every pixel: dot (3 mul, 2 add), d > 0, sqrt, 3 div
    return _d(add=3 * (X - 1)), _d(add=2 * X, mul=3 * X, div=3 * X, sqrt=X, cmp=X)


def _phong(X, p):
    # a + i*d per component: up to 32 pixels in whole 8-pixel chunks (8*ceil(X/8) pixels: the vector stores
    # write up to 7 past the span), longer spans exactly X; normalize_range over the X span pixels: dot,
    # d > 0, 1/sqrt (1 div), 3 mul
    W = 8 * -(-X // 8) if X <= 32 else X
    return _d(add=3 * W, mul=3 * W), _d(add=2 * X, mul=6 * X, div=X, sqrt=X, cmp=X)


def _add(a, b, times=1):
    for op in OPS:
        a[op] += times * b[op]
    return a


N3 = _d(add=2, mul=3, div=3, sqrt=1, cmp=1)  # normalize3 of a non-zero vector
STEP3 = _d(add=3)                             # N += D
SCALE3 = _d(mul=3)                            # D = S dN
LERP3 = _d(add=3, mul=3)                      # a + i d, 3 components


def bisect_points(m: int, kk: int) -> int:
    """Points that bisect_segment computes in a segment of 2^kk pixels whose last in-span offset is m:
    level j (1..kk) computes one point per interval of 2^(kk-j+1) pixels starting before m."""
    S = 1 << kk
    return sum(-(-m * (1 << (j - 1)) // S) for j in range(1, kk + 1))


def _bisect(m, kk, shared):
    """Counts of one bisect_segment call (non-degenerate ends)."""
    P = bisect_points(m, kk)
    # cos = A.B (3 mul, 2 add), d0 = cos + cos, d1^2 = 2 + d0; stability test + 2 zero-end tests
    c = _d(mul=3, add=4, cmp=3)
    if shared:
        # d_j: sqrt (+ 1 add for j >= 2) and 1/d_j once per level; each point 3 add + 3 mul
        return _add(c, _d(add=3 * P + (kk - 1), mul=3 * P, div=kk, sqrt=kk))
    # level 1: (A+B)/d_1: 3 add, 3 div, 1 sqrt; deeper points: d = sqrt(2 + d_parent) (+1 add)
    return _add(c, _d(add=4 * P - 1, div=3 * P, sqrt=P))


def _binary(X, p):
    k, exact, shared = int(p["k"]), p["tail"] == "exact", p["divisor"] == "shared"
    S = 1 << k
    ip, nm = _z(), dict(N3)
    if X == 1:
        return ip, nm
    last = X - 1
    _add(ip, SCALE3)
    nseg = last // S if exact else -(-last // S)
    for s in range(nseg):
        _add(ip, STEP3)
        _add(nm, N3)
        _add(nm, _bisect(min(S, last - s * S), k, shared))
    if exact:
        rem = last - nseg * S
        for b in range(k - 1, -1, -1):
            if rem & (1 << b):
                _add(ip, SCALE3)
                _add(ip, STEP3)
                _add(nm, N3)
                if b > 0:
                    _add(nm, _bisect(1 << b, b, shared))
    return ip, nm


def _slerp(X, p):
    """Ends at angle θ <= π/2 apart, and every pixel's angles <= π/2 (spans of the workload, ≤ 20°)."""
    ip, nm = _z(), dict(N3)
    if X == 1:
        return ip, nm
    _add(ip, LERP3)    # the far end a0 + (n-1) da
    _add(nm, N3)
    # cross (6 mul, 3 add), |cross|^2 (3 mul, 2 add), sqrt, dot (3 mul, 2 add), θ = atan2, 1/(n-1),
    # 2 zero-end tests, 2 angle tests, δ = atan2(sn, -cs) (1 neg), θ > π/2 test, 1/sin
    _add(nm, _d(mul=12, add=7, sqrt=1, trig=3, div=2, cmp=5, neg=1))
    # per pixel: xb = i/(n-1)·θ, xa = (n-1-i)/(n-1)·θ, 2 tests, 2 sin, 2 × ·s, 3 × (wa A + wb B)
    _add(nm, _d(mul=12, add=3, trig=2, cmp=2), X)
    return ip, nm


def _ea_segment(m):
    # cross, |cross|^2, sqrt, dot, atan2; 2 zero-end tests, antiparallel test
    c = _d(mul=12, add=7, sqrt=1, trig=1, cmp=3)
    _add(c, _d(add=3))                            # E = B - A
    _add(c, _d(mul=3, add=2))                     # p = E.A
    _add(c, _d(mul=3, add=3))                     # E - p A
    _add(c, N3)                                   # T
    _add(c, _d(div=1, mul=4, trig=2))             # phi = th/m, sin(phi/2), kappa = 4 sh sh, sin(phi), kappa/2
    _add(c, _d(mul=6, add=3))                     # u_0 = sin(phi) T + (kappa/2) A
    _add(c, _d(mul=3, add=6), m - 1)              # per interior pixel: u -= kappa v; v += u
    return c


def _equal_angle(X, p):
    k = int(p["k"])
    ip, nm = _z(), dict(N3)
    last = X - 1
    if last < 1:
        return ip, nm
    S = last if k == 0 else 1 << k
    L0 = 0
    while L0 < last:
        m = min(S, last - L0)
        _add(ip, LERP3)
        _add(nm, N3)
        if m > 1:
            _add(nm, _ea_segment(m))
        L0 += m
    return ip, nm


FORMS = {"phong-scalar": _phong_scalar, "phong": _phong, "binary": _binary, "slerp": _slerp,
         "equal-angle": _equal_angle}


def has_form(spec) -> bool:
    return parse_method(spec).name in FORMS


def closed_form(spec, X: int, vectors: str = "N") -> dict:
    """{stage: {op: count}} (interpolate, normalize, shade, total) predicted by the closed form."""
    ms = parse_method(spec)
    if ms.name not in FORMS:
        raise KeyError(f"no closed form for {ms.name}")
    nvec = 1 if vectors == "N" else 3
    ip, nm = FORMS[ms.name](int(X), ms.params)
    out = {"interpolate": {k: v * nvec for k, v in ip.items()},
           "normalize": {k: v * nvec for k, v in nm.items()},
           "shade": shade(int(X))}
    out["total"] = {op: sum(out[s][op] for s in ("interpolate", "normalize", "shade")) for op in OPS}
    return out
