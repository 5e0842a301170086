"""`phong-scalar`: classic Phong as the paper's baseline counts it, one pixel at a time.

Per vector and pixel: N += dN (3 additions), then sqrt and 3 divisions (plus the dot product's 3
multiplications and 2 additions). Kept beside the fast `phong` so comparisons with the paper are like for like.
"""
from .._jit import kernel
from .counts import ops
from .registry import Inputs, Kind, Method, register
from .scalar import normalize3, span_vector, step3, store3


@kernel(stage="normalize", inline="always")
def fill_phong_scalar(n, a0, da, c, out, row, x0, tmp, params):
    x, y, z, dx, dy, dz = span_vector(a0, da, c)
    for i in range(n):
        if i > 0:
            x, y, z = step3(x, y, z, dx, dy, dz)
        ux, uy, uz = normalize3(x, y, z)
        store3(out, c, row, x0 + i, ux, uy, uz)


def counts(X, p):
    """N += dN for pixels 1..X-1; every pixel: dot (3 mul, 2 add), d > 0, sqrt, 3 div."""
    return ops(add=3 * (X - 1)), ops(add=2 * X, mul=3 * X, div=3 * X, sqrt=X, cmp=X)


METHOD = register(Method("phong-scalar", Kind.UNIT, Inputs.VECTORS,
                         "classic Phong as the paper counts it: per pixel N += dN, sqrt, 3 divisions per vector",
                         span=fill_phong_scalar, counts=counts))
