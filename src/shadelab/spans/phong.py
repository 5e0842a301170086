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
def fill_phong(n, a0, da, nvec, out, row, x0):
    for c in range(3 * nvec):
        a = a0[c]
        d = da[c]
        for b in range(0, n, LANES):
            for lane in range(LANES):
                i = b + lane
                # unsigned index: no negative-index wraparound, so the 8 stores are adjacent
                out[c, row, numba.uint64(x0 + i)] = lerp_at(a, d, i)
