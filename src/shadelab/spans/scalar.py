"""Scalar building blocks shared by span methods, each tagged with the pipeline stage it belongs to.

They are plain scalar code so that numba inlines them when compiled and a counting number type can run
through them uncompiled (see `shadelab._jit`).
"""
import numpy as np

from .._jit import ZERO, kernel


@kernel(stage="normalize", inline="always")
def normalize3(x, y, z):
    """Unit vector by sqrt and 3 divisions (the paper's count); a zero vector stays zero."""
    d = x * x + y * y + z * z
    if d > ZERO:
        length = np.sqrt(d)
        return x / length, y / length, z / length
    return ZERO * x, ZERO * y, ZERO * z


@kernel(stage="interpolate", inline="always")
def step3(x, y, z, dx, dy, dz):
    """One DDA step of an incrementally interpolated vector: 3 additions."""
    return x + dx, y + dy, z + dz


@kernel(stage="interpolate", inline="always")
def lerp_at(a, d, i):
    """Value at pixel i of a span from its start and increment, without accumulation: 1 mul + 1 add.

    i goes through int32 because AVX2 converts int32 (not int64) lanes to float32."""
    return a + np.float32(np.int32(i)) * d


@kernel(inline="always")
def store3(out, c, row, x, vx, vy, vz):
    """Write one vector into planes c..c+2 of `out` at pixel x of `row`."""
    out[c, row, x] = vx
    out[c + 1, row, x] = vy
    out[c + 2, row, x] = vz


@kernel(inline="always")
def span_vector(a0, da, c):
    """Start value and per-pixel increment of the span's vector whose components begin at c."""
    return a0[c], a0[c + 1], a0[c + 2], da[c], da[c + 1], da[c + 2]


@kernel(stage="interpolate")
def raw_at(rx, ry, rz, dx, dy, dz, i):
    """The raw (interpolated, unnormalised) vector at pixel i of a span: a + i d per component."""
    return lerp_at(rx, dx, i), lerp_at(ry, dy, i), lerp_at(rz, dz, i)


@kernel(stage="normalize", inline="always")
def phong_points(out, c, row, xs, L0, i0, i1, rx, ry, rz, dx, dy, dz):
    """Pixels xs + i, i0 <= i < i1, of a segment that starts at span pixel L0, by Phong: normalize(a0 +
    (L0 + i) da), zero where the raw vector is. The fallback of the angular methods (binary, equal-angle)
    for a segment whose ends are zero or antiparallel; only ever run in that rare branch."""
    for i in range(i0, i1):
        px, py, pz = raw_at(rx, ry, rz, dx, dy, dz, L0 + i)
        ux, uy, uz = normalize3(px, py, pz)
        store3(out, c, row, xs + i, ux, uy, uz)
