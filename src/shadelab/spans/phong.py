"""`phong`: exact Phong along the span, its fastest layout.

The span's vectors are written unnormalised as a0 + i*da (independent per pixel, so no error accumulates
along long spans), in whole chunks of 8 pixels: with numba's SLP vectoriser on (see `shadelab._jit`) a
chunk is one vector multiply-add and one store per component, where a loop over a span of ~6 pixels would
run entirely in its scalar remainder. The up to 7 pixels written past the span are allowed by the span
contract (the next span in x order overwrites them). The shade stage then normalises a whole row of the
band in one vectorised rsqrt loop and lights it: the blocked two-pass layout of the span prototype.
"""
import numba

from .._jit import kernel
from .scalar import lerp_at

LANES = 8


@kernel(stage="interpolate", inline="always")
def fill_phong(n, A0, DA, s, c0, out, row, x0):
    """Write span s's vector whose components are c0..c0+2, from A0[s], DA[s] (one vector: its 3 component
    loops have a constant trip count, which measured 1.5x faster on 6-pixel spans than a loop over all
    3*nvec components; reading A0[s, c] directly, not through a row view, measured 10 % faster again).

    The first chunk is written unconditionally (a span has at least one pixel): the loop branch of spans of
    1..8 pixels, most of a 100-pixel triangle's, is then always predicted (1.7 -> 1.2 ns/px measured)."""
    for c3 in range(3):
        c = c0 + c3
        a = A0[s, c]
        d = DA[s, c]
        for lane in range(LANES):
            # unsigned index: no negative-index wraparound, so the 8 stores are adjacent
            out[c, row, numba.uint64(x0 + lane)] = lerp_at(a, d, lane)
        for b in range(LANES, n, LANES):
            for lane in range(LANES):
                i = b + lane
                out[c, row, numba.uint64(x0 + i)] = lerp_at(a, d, i)
