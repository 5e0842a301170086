"""`truth`: the exact normal of the analytic surface a primitive tessellates, at every pixel.

The rasterizer hands the method what it hands Phong (N, L per point light, V for a local viewer, each x q)
and, after them, the pixel's model-space position x q and q (`Inputs.POSITION`), interpolated by the same
perspective-correct barycentrics. Per pixel the method divides the position out (P = (P q) / q: the point
of the triangle the pixel sees) and takes it to the surface:

- sphere (centred on the origin): radially, so the normal's direction is P itself;
- torus (around the Y axis, centre circle of radius R in the XZ plane): through the tube's centre circle,
  n = P - R (Px, 0, Pz) / |(Px, 0, Pz)| (on the axis, where no closest circle point is unique, n = (0, Py, 0)).

The model-space normal is taken to world space by the inverse transpose of the model matrix (so a non-uniform
scale, which makes an ellipsoid of the sphere, gets that surface's normal), written unnormalised (Kind.RAW),
and lit by the shading stage as every other method's. L and V are interpolated as Phong does. So the truth
frame is one frame of the renderer's own pass: same coverage, same depth, same lighting.

The primitive (which surface, R) and the normal matrix come from the scene (`shadelab.analytic.surface_of`, packed by `scene_params`):
as float64 values behind the kernels' int64 parameters (`encode_surface`), read back with
`params.view(np.float64)`. Without a scene (the operation counter, the registry's bound checks) the bundle is
the unit sphere's. Only the built-in `sphere` and `torus` have an analytic surface: any other mesh is a
SceneError naming why. (The scene side lives in `shadelab.analytic`, outside the kernel modules, so that
editing it does not invalidate the compiled kernels' cache.)
"""
from __future__ import annotations

import numpy as np

from .._jit import ONE, ZERO, kernel
from ..analytic import surface_of
from .batch import load_span
from .counts import ops
from .registry import MAX_PARAMS, Inputs, Kind, Method, register
from .scalar import lerp_at, raw_at, span_vector, store3

SPHERE, TORUS = 0.0, 1.0  # the bundle's surface codes
#: float64 slots after the method's MAX_PARAMS integer parameters: surface, R, normal matrix (row-major)
BUNDLE = 2 + 9


def encode_surface(surface: str, major_radius: float, normal_matrix) -> np.ndarray:
    """The kernels' int64 parameters: MAX_PARAMS zeros (truth has no parameters of its own), then the
    float64 bundle [surface, R, normal matrix row-major] as int64 bit patterns."""
    f = np.zeros(MAX_PARAMS + BUNDLE, np.float64)
    f[MAX_PARAMS] = TORUS if surface == "torus" else SPHERE
    f[MAX_PARAMS + 1] = major_radius
    f[MAX_PARAMS + 2:] = np.asarray(normal_matrix, np.float64).reshape(9)
    return f.view(np.int64).copy()


def scene_params(scene, values: dict) -> np.ndarray:
    """The kernel parameters for `scene` (Method.scene_params); SceneError where it has no analytic surface.
    No scene: the unit sphere, untransformed."""
    if scene is None:
        return encode_surface("sphere", 0.0, np.eye(3))
    return encode_surface(*surface_of(scene))


@kernel(stage="normalize")
def _surface_normal(x, y, z, torus, R):
    """The model-space normal (unnormalised) at the triangle point (x, y, z): see the module doc."""
    if torus:
        rho = np.sqrt(x * x + z * z)
        s = R / rho if rho > ZERO else ONE
        return x - s * x, y, z - s * z
    return x, y, z


@kernel(stage="normalize", inline="always")
def truth_batch(b, nvec, out, scratch, params):
    count, ns, xs, rows, A0, DA = b
    tmp, a0, da = scratch
    f = params.view(np.float64)
    torus = f[MAX_PARAMS] != SPHERE
    R = np.float32(f[MAX_PARAMS + 1])
    m0, m1, m2 = np.float32(f[MAX_PARAMS + 2]), np.float32(f[MAX_PARAMS + 3]), np.float32(f[MAX_PARAMS + 4])
    m3, m4, m5 = np.float32(f[MAX_PARAMS + 5]), np.float32(f[MAX_PARAMS + 6]), np.float32(f[MAX_PARAMS + 7])
    m6, m7, m8 = np.float32(f[MAX_PARAMS + 8]), np.float32(f[MAX_PARAMS + 9]), np.float32(f[MAX_PARAMS + 10])
    cp = 3 * nvec  # the position x q, then q, after the vectors
    for s in range(count):
        load_span(A0, DA, s, a0, da)
        n, row, x0 = ns[s], rows[s], xs[s]
        px, py, pz, dx, dy, dz = span_vector(a0, da, cp)
        pq, dq = a0[cp + 3], da[cp + 3]
        for i in range(n):
            q = lerp_at(pq, dq, i)
            iq = ONE / q if q != ZERO else ZERO
            x, y, z = raw_at(px, py, pz, dx, dy, dz, i)
            nx, ny, nz = _surface_normal(x * iq, y * iq, z * iq, torus, R)
            store3(out, 0, row, x0 + i, m0 * nx + m1 * ny + m2 * nz, m3 * nx + m4 * ny + m5 * nz,
                   m6 * nx + m7 * ny + m8 * nz)
        for j in range(1, nvec):  # L and V as Phong interpolates them
            rx, ry, rz, ex, ey, ez = span_vector(a0, da, 3 * j)
            for i in range(n):
                vx, vy, vz = raw_at(rx, ry, rz, ex, ey, ez, i)
                store3(out, 3 * j, row, x0 + i, vx, vy, vz)


def counts(X, p):
    """For the normal N of the sphere (the bundle without a scene): per pixel the position and q
    interpolated (4 mul, 4 add), q != 0, 1/q, 3 mul, the normal matrix (9 mul, 6 add); then the shading
    stage's normalisation as Phong's (dot, d > 0, 1/sqrt, 3 mul). L and V, where they vary, are Phong's
    a + i d (3 mul, 3 add per pixel), which this per-vector form does not separate."""
    return ops(add=4 * X, mul=4 * X), ops(add=6 * X + 2 * X, mul=12 * X + 6 * X, div=2 * X, sqrt=X,
                                          cmp=2 * X)


METHOD = register(Method("truth", Kind.RAW, Inputs.POSITION,
                         "the analytic surface's exact normal (sphere, torus): the reference to measure the "
                         "others against",
                         batch=truth_batch, counts=counts, scene_params=scene_params))
