"""`slerp`: angular (spherical linear) interpolation per pixel between the span's normalised end vectors.

    N(w) = (Na sin((1 - w) θ) + Nb sin(w θ)) / sin θ,   w = i / (n - 1),   θ = atan2(|Na x Nb|, Na . Nb)

Near θ = π the weights grow like 1/sin θ, so each sine is evaluated at its angle's distance from 0 or from π,
whichever is smaller (sin x = sin(π - x), with π - θ = atan2(|Na x Nb|, -Na . Nb) exact to rounding): at 179°
this keeps the output unit to ~5e-6 instead of ~1.5e-5.

with Na = normalize(a0) and Nb = normalize(a0 + (n - 1) da). A span of one pixel is normalize(a0).

Fallbacks (docs/methods.md):
- θ < TINY_ANGLE (ends equal to float32 precision, including θ = 0 exactly): normalised lerp between Na and Nb
  (slerp and nlerp differ by O(θ^3) there, far below float32 rounding).
- θ > π - ANTI_MARGIN (ends antiparallel: no unique arc, and the 1/sin θ weights blow up): normalised lerp of the
  raw vectors a0 + i da (that is, Phong for this span); where the raw lerp passes through 0 the output is the
  zero vector (the zero-vector rule of `normalize3`). The same fallback applies when an end is the zero vector.
"""
import numpy as np

from .._jit import ONE, ZERO, kernel
from .counts import LERP3, NORMALIZE3, add, ops, zero
from .registry import Inputs, Kind, Method, register
from .scalar import lerp_at, normalize3, span_vector, store3

TINY_ANGLE = np.float32(1e-9)
ANTI_MARGIN = 1e-3
ANTI_ANGLE = np.float32(np.pi - ANTI_MARGIN)
HALF_PI = np.float32(np.pi / 2)


@kernel(stage="normalize", inline="always")
def fill_slerp(n, a0, da, c, out, row, x0, tmp, params):
    rx, ry, rz, dx, dy, dz = span_vector(a0, da, c)
    ax, ay, az = normalize3(rx, ry, rz)
    if n == 1:
        store3(out, c, row, x0, ax, ay, az)
        return
    m = n - 1
    bx, by, bz = normalize3(lerp_at(rx, dx, m), lerp_at(ry, dy, m), lerp_at(rz, dz, m))
    cx = ay * bz - az * by
    cy = az * bx - ax * bz
    cz = ax * by - ay * bx
    sn = np.sqrt(cx * cx + cy * cy + cz * cz)
    cs = ax * bx + ay * by + az * bz
    th = np.arctan2(sn, cs)
    inv_m = ONE / np.float32(m)
    zero_end = (ax == ZERO and ay == ZERO and az == ZERO) or (bx == ZERO and by == ZERO and bz == ZERO)
    if th > ANTI_ANGLE or zero_end:
        for i in range(n):
            ux, uy, uz = normalize3(lerp_at(rx, dx, i), lerp_at(ry, dy, i), lerp_at(rz, dz, i))
            store3(out, c, row, x0 + i, ux, uy, uz)
    elif th < TINY_ANGLE:
        ex, ey, ez = bx - ax, by - ay, bz - az
        for i in range(n):
            w = np.float32(i) * inv_m
            ux, uy, uz = normalize3(ax + w * ex, ay + w * ey, az + w * ez)
            store3(out, c, row, x0 + i, ux, uy, uz)
    else:
        # sin of an angle near π loses its small value to the rounding of the angle; so an angle
        # x > π/2 is taken as π - x, built from δ = π - θ (accurate from atan2) and the other weight's angle
        dl = np.arctan2(sn, -cs)
        s = ONE / np.sin(dl if th > HALF_PI else th)
        for i in range(n):
            xb = np.float32(i) * inv_m * th
            xa = np.float32(m - i) * inv_m * th
            wa = np.sin(xa if xa <= HALF_PI else dl + xb) * s
            wb = np.sin(xb if xb <= HALF_PI else dl + xa) * s
            store3(out, c, row, x0 + i, wa * ax + wb * bx, wa * ay + wb * by, wa * az + wb * bz)


def counts(X, p):
    """Ends at angle θ <= π/2 apart, and every pixel's angles <= π/2 (spans of the workload, <= 20°)."""
    ip, nm = zero(), dict(NORMALIZE3)
    if X == 1:
        return ip, nm
    add(ip, LERP3)    # the far end a0 + (n-1) da
    add(nm, NORMALIZE3)
    # cross (6 mul, 3 add), |cross|^2 (3 mul, 2 add), sqrt, dot (3 mul, 2 add), θ = atan2, 1/(n-1),
    # 2 zero-end tests, 2 angle tests, δ = atan2(sn, -cs) (1 neg), θ > π/2 test, 1/sin
    add(nm, ops(mul=12, add=7, sqrt=1, trig=3, div=2, cmp=5, neg=1))
    # per pixel: xb = i/(n-1)·θ, xa = (n-1-i)/(n-1)·θ, 2 tests, 2 sin, 2 × ·s, 3 × (wa A + wb B)
    add(nm, ops(mul=12, add=3, trig=2, cmp=2), X)
    return ip, nm


METHOD = register(Method("slerp", Kind.UNIT, Inputs.VECTORS,
                         "angular interpolation per pixel between the span's normalised ends (2 sines per pixel)",
                         span=fill_slerp, counts=counts))
