"""`gouraud` and `flat`: methods whose span output is a final colour."""
from .._jit import kernel
from .scalar import ONE, lerp_at


@kernel(stage="interpolate", inline="always")
def fill_gouraud(n, a0, da, out, row, x0):
    """Colour x q and q are linear along the span (q = 1/w, or 1 for affine); colour = (colour x q) / q."""
    for i in range(n):
        q = lerp_at(a0[3], da[3], i)
        inv = ONE / q
        for c in range(3):
            out[c, row, x0 + i] = lerp_at(a0[c], da[c], i) * inv


@kernel(stage="shade", inline="always")
def fill_flat(n, a0, out, row, x0):
    """The face's colour, computed once per face in the vertex stage."""
    for c in range(3):
        v = a0[c]
        for i in range(n):
            out[c, row, x0 + i] = v
