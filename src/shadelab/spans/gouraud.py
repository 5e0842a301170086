"""`gouraud`: lighting at the vertices (clamped there, as fixed-function GL does), colour interpolated."""
from .._jit import ONE, kernel
from .counts import zero
from .registry import Inputs, Kind, Method, register
from .scalar import lerp_at


@kernel(stage="interpolate", inline="always")
def fill_gouraud(n, a0, da, c, out, row, x0, tmp, params):
    """Colour x q and q are linear along the span (q = 1/w, or 1 for affine); colour = (colour x q) / q."""
    for i in range(n):
        q = lerp_at(a0[3], da[3], i)
        inv = ONE / q
        for k in range(3):
            out[k, row, x0 + i] = lerp_at(a0[k], da[k], i) * inv


def counts(X, p):
    """Per pixel: q = a + i d (1 mul, 1 add), 1/q, 3 x (a + i d) * inv; counted as colour, not vectors."""
    from .counts import ops

    return ops(add=4 * X, mul=7 * X, div=X), zero()


METHOD = register(Method("gouraud", Kind.COLOR, Inputs.VERTEX_COLOR,
                         "lighting at the vertices, clamped there, colour interpolated (fixed-function GL)",
                         span=fill_gouraud, counts=counts))
