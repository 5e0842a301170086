"""`flat`: one colour per face, lit once at its centroid with the face normal (in the vertex stage)."""
from .._jit import kernel
from .counts import zero
from .registry import Inputs, Kind, Method, register


@kernel(stage="shade", inline="always")
def fill_flat(n, a0, da, c, out, row, x0, tmp, params):
    """The face's colour, computed once per face before rasterizing."""
    for k in range(3):
        v = a0[k]
        for i in range(n):
            out[k, row, x0 + i] = v


def counts(X, p):
    """No arithmetic per pixel: the colour is copied."""
    return zero(), zero()


METHOD = register(Method("flat", Kind.COLOR, Inputs.FACE,
                         "one colour per face: lighting at the centroid with the face normal, clamped",
                         span=fill_flat, counts=counts))
