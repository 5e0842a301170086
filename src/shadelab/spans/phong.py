"""`phong`: exact Phong along the span, its fastest layout.

The span's vectors are written unnormalised as a0 + i*da (independent per pixel, so no error accumulates
along long spans). Spans of up to LONG pixels (nearly all of a 100-pixel triangle's) are written in whole
chunks of 8 pixels: with numba's SLP vectoriser on (see `shadelab._jit`) a chunk is one vector multiply-add
and one store per component, where a loop over a span of ~6 pixels would run entirely in its scalar
remainder. The up to 7 pixels written past the span are allowed by the span contract (the next span in x
order overwrites them). Longer spans take a plain loop that LLVM's loop vectoriser unrolls. The shading
stage then normalises a whole row in one vectorised rsqrt loop and lights it: the blocked two-pass layout
of the span prototype.

Its batch loop is its own: vectors one by one (or three at a time) over the whole batch, not a span's
vectors together, because its component loops of constant trip count measured 1.5x faster than one loop
over 3*nvec components (docs/design.md).
"""
import numba

from .._jit import kernel
from .counts import ops
from .registry import Inputs, Kind, Method, register
from .scalar import lerp_at

LANES = 8
LONG = 32  # spans longer than this take the plain loop of `fill_phong_long`


@kernel(stage="interpolate")
def fill_phong_long(n, A0, DA, s, c0, out, row, x0):
    """A plain loop over exactly n pixels, which LLVM's loop vectoriser unrolls: on 64..512-pixel spans
    0.86 -> 0.44 ns/px against the chunk loop (its chunks kept spilling registers). Called, not inlined:
    inlined it made the short path 20 % slower."""
    for c3 in range(3):
        c = c0 + c3
        a = A0[s, c]
        d = DA[s, c]
        o = out[c, row, x0:x0 + n]
        for i in range(n):
            o[i] = lerp_at(a, d, i)


@kernel(stage="interpolate", inline="always")
def fill_phong(n, A0, DA, s, c0, nc, out, row, x0):
    """Write components c0..c0+nc-1 of span s (nc = 3: one vector; 9: three) from A0[s], DA[s], for spans of
    up to LONG pixels (longer ones: `fill_phong_long`; the batch loop picks, because numba does not inline
    a function that calls another, and a call per short span cost 5x).

    Callers pass nc as a literal, so the component loop has a constant trip count once inlined: 1.5x faster
    on 6-pixel spans than a loop over a run-time 3*nvec components; reading A0[s, c] directly, not through a
    row view, 10 % faster again. Whole 8-pixel chunks; the first is written unconditionally (a span has at
    least one pixel), so the loop branch of spans of 1..8 pixels, most of a 100-pixel triangle's, is always
    predicted (1.7 -> 1.2 ns/px measured)."""
    for cc in range(nc):
        c = c0 + cc
        a = A0[s, c]
        d = DA[s, c]
        for lane in range(LANES):
            # unsigned index: no negative-index wraparound, so the 8 stores are adjacent
            out[c, row, numba.uint64(x0 + lane)] = lerp_at(a, d, lane)
        for b in range(LANES, n, LANES):
            for lane in range(LANES):
                i = b + lane
                out[c, row, numba.uint64(x0 + i)] = lerp_at(a, d, i)


@kernel(inline="always")
def _phong_vectors(b, j0, nvec, out):
    # vectors j0..nvec-1 one by one over the whole batch, so the span loop handles one vector. The batch's
    # arrays are taken out of their bundle first: a field read in the loop costs a reference count per
    # access (measured: 4.4 against 0.6 ns/px on 6-pixel spans)
    count, ns, xs, rows, A0, DA = b
    for j in range(j0, nvec):
        for s in range(count):
            if ns[s] <= LONG:
                fill_phong(ns[s], A0, DA, s, 3 * j, 3, out, rows[s], xs[s])
            else:
                fill_phong_long(ns[s], A0, DA, s, 3 * j, out, rows[s], xs[s])


@kernel
def _phong_three(b, nvec, out):
    # nvec >= 3: three vectors (9 components) per pass over the batch, then the rest one by one. A function
    # of its own: in `_phong_vectors` the extra loop made the single-vector case 10 % slower
    count, ns, xs, rows, A0, DA = b
    j = 0
    while j + 3 <= nvec:
        for s in range(count):
            if ns[s] <= LONG:
                fill_phong(ns[s], A0, DA, s, 3 * j, 9, out, rows[s], xs[s])
            else:
                for q in range(3):
                    fill_phong_long(ns[s], A0, DA, s, 3 * (j + q), out, rows[s], xs[s])
        j += 3
    if j < nvec:
        _phong_vectors(b, j, nvec, out)


@kernel(inline="always")
def phong_batch(b, nvec, out, scratch, params):
    if nvec >= 3:
        _phong_three(b, nvec, out)
    else:
        _phong_vectors(b, 0, nvec, out)


def counts(X, p):
    """a + i*d per component: up to 32 pixels in whole 8-pixel chunks (8*ceil(X/8) pixels: the vector
    stores write up to 7 past the span), longer spans exactly X; the shading stage's normalisation over the
    X span pixels: dot, d > 0, 1/sqrt (1 div), 3 mul."""
    W = 8 * -(-X // 8) if X <= LONG else X
    return ops(add=3 * W, mul=3 * W), ops(add=2 * X, mul=6 * X, div=X, sqrt=X, cmp=X)


METHOD = register(Method("phong", Kind.RAW, Inputs.VECTORS,
                         "exact Phong, fastest path: lerp into a block, then vectorised rsqrt normalise + shade",
                         batch=phong_batch, counts=counts))
