"""`phong`: exact Phong along the span, its fastest layout.

The span's vectors are written unnormalised as a0 + i*da (independent per pixel, so the loop vectorises and
no error accumulates along long spans). The shade stage then normalises a whole row of the band in one
vectorised rsqrt loop and lights it. That is the blocked two-pass layout of the span prototype.
"""
from .._jit import kernel
from .scalar import lerp_at


@kernel(stage="interpolate")
def fill_phong(n, a0, da, nvec, out, row, x0):
    for c in range(3 * nvec):
        a = a0[c]
        d = da[c]
        o = out[c, row, x0:x0 + n]  # a view from index 0 vectorises (see shading.lighting)
        for i in range(n):
            o[i] = lerp_at(a, d, i)
