"""Routes a span to its method's kernel by id: the only place that knows every method's signature.

This function is inlined into its callers (the band kernel, the benchmark's span batch), the method
kernels are not: inlining them all as well measured 2.5 instead of 8.9 ns/px for `phong` on 6-pixel
spans, but made the band kernel take 245 s instead of 49 s to compile. A call per span that passes arrays
is a fixed cost (tens of ns) that every method pays alike; docs/design.md has the measurements.
"""
from .._jit import kernel
from .gouraud import fill_flat, fill_gouraud
from .phong import fill_phong
from .phong_scalar import fill_phong_scalar
from .binary import fill_binary
from .equal_angle import fill_equal_angle
from .registry import BINARY, EQUAL_ANGLE, FLAT, GOURAUD, PHONG, PHONG_SCALAR, SLERP
from .slerp import fill_slerp


@kernel(inline="always")
def fill_span(method_id, ip, n, a0, da, nvec, out, row, x0, tmp):
    """Fill pixels x0..x0+n-1 of `out[:, row]` for one span. `ip`: the method's int parameters,
    `tmp`: per-thread scratch of shape (C, 1, >= n + 2**10 + 2) a method may use freely."""
    if method_id == PHONG:
        fill_phong(n, a0, da, nvec, out, row, x0)
    elif method_id == PHONG_SCALAR:
        fill_phong_scalar(n, a0, da, nvec, out, row, x0)
    elif method_id == GOURAUD:
        fill_gouraud(n, a0, da, out, row, x0)
    elif method_id == FLAT:
        fill_flat(n, a0, out, row, x0)
    elif method_id == SLERP:
        fill_slerp(n, a0, da, nvec, out, row, x0)
    elif method_id == BINARY:
        fill_binary(n, a0, da, nvec, out, row, x0, tmp, ip[0], ip[1], ip[2])
    elif method_id == EQUAL_ANGLE:
        fill_equal_angle(n, a0, da, nvec, out, row, x0, ip[0])
