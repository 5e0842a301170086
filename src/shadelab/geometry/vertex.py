"""Per-vertex kernels of the vertex stage (parallel over vertices): transforms and screen attributes."""
import numba
import numpy as np

from .._jit import kernel


@kernel(parallel=True)
def transform_vertices(pos, nrm, model, nmat, viewproj):
    """World positions P, unit world normals N (inverse-transpose, a zero normal stays zero), clip coords."""
    V = pos.shape[0]
    P = np.empty((V, 3))
    N = np.empty((V, 3))
    clip = np.empty((V, 4))
    for v in numba.prange(V):
        x, y, z = pos[v, 0], pos[v, 1], pos[v, 2]
        for k in range(3):
            P[v, k] = model[k, 0] * x + model[k, 1] * y + model[k, 2] * z + model[k, 3]
        nx, ny, nz = nrm[v, 0], nrm[v, 1], nrm[v, 2]
        a = nmat[0, 0] * nx + nmat[0, 1] * ny + nmat[0, 2] * nz
        b = nmat[1, 0] * nx + nmat[1, 1] * ny + nmat[1, 2] * nz
        c = nmat[2, 0] * nx + nmat[2, 1] * ny + nmat[2, 2] * nz
        ln = np.sqrt(a * a + b * b + c * c)
        inv = 1.0 / ln if ln > 0.0 else 0.0
        N[v, 0] = a * inv
        N[v, 1] = b * inv
        N[v, 2] = c * inv
        for k in range(4):
            clip[v, k] = (viewproj[k, 0] * P[v, 0] + viewproj[k, 1] * P[v, 1] + viewproj[k, 2] * P[v, 2]
                          + viewproj[k, 3])
    return P, N, clip


@kernel(parallel=True)
def screen_vertices(P, N, clip, vert_color, light_pos, eye, local_viewer, perspective, width, height, subpixel):
    """Fixed-point window x, y, window depth, and the span attributes of each vertex.

    attr row: N, L per point light, V (local viewer), each x q; then colour x q and q, where q = 1/w
    with perspective interpolation and 1 with affine. Vertices behind the eye (w <= 0) are used by no
    triangle after clipping and get zeros."""
    V = P.shape[0]
    nl = light_pos.shape[0]
    nvec = 1 + nl + (1 if local_viewer else 0)
    na = 3 * nvec + 4
    # np.empty, every element written below: zero-filling 9 MB first cost ~1 ms on the armadillo
    X = np.empty(V, np.int64)
    Y = np.empty(V, np.int64)
    Z = np.empty(V)
    attr = np.empty((V, na), np.float32)
    hw = width / 2.0
    hh = height / 2.0
    for v in numba.prange(V):
        w = clip[v, 3]
        if w <= 0.0:
            X[v] = 0
            Y[v] = 0
            Z[v] = 0.0
            for k in range(na):
                attr[v, k] = 0.0
            continue
        iw = 1.0 / w
        X[v] = np.int64(np.rint((clip[v, 0] * iw + 1.0) * hw * subpixel))
        Y[v] = np.int64(np.rint((1.0 - clip[v, 1] * iw) * hh * subpixel))
        Z[v] = (clip[v, 2] * iw + 1.0) * 0.5
        q = iw if perspective else 1.0
        for k in range(3):
            attr[v, k] = N[v, k] * q
        for li in range(nl):
            for k in range(3):
                attr[v, 3 + 3 * li + k] = (light_pos[li, k] - P[v, k]) * q
        if local_viewer:
            for k in range(3):
                attr[v, 3 + 3 * nl + k] = (eye[k] - P[v, k]) * q
        for k in range(3):
            attr[v, 3 * nvec + k] = vert_color[v, k] * q
        attr[v, 3 * nvec + 3] = q
    return X, Y, Z, attr


@kernel(parallel=True)
def point_vectors(P, N, light_pos, eye, local_viewer):
    """The shade stage's vectors at n points as a one-row G-buffer (3*nvec, 1, n) float32: N, then
    L = light - P per point light, then V = eye - P with a local viewer (unnormalised; the order of
    `geometry.setup.make_uniforms`). For lighting vertices (Gouraud) and face centroids (flat)."""
    n = P.shape[0]
    nl = light_pos.shape[0]
    nvec = 1 + nl + (1 if local_viewer else 0)
    g = np.empty((3 * nvec, 1, n), np.float32)
    for v in numba.prange(n):
        for k in range(3):
            g[k, 0, v] = N[v, k]
        for li in range(nl):
            for k in range(3):
                g[3 + 3 * li + k, 0, v] = light_pos[li, k] - P[v, k]
        if local_viewer:
            for k in range(3):
                g[3 + 3 * nl + k, 0, v] = eye[k] - P[v, k]
    return g


@kernel(parallel=True)
def face_points(P, faces):
    """Centroid and (unnormalised, area-weighted) normal (P1 - P0) x (P2 - P0) of each face: where `flat`
    lights a face."""
    F = faces.shape[0]
    cen = np.empty((F, 3))
    nrm = np.empty((F, 3))
    for f in numba.prange(F):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        ux, uy, uz = P[b, 0] - P[a, 0], P[b, 1] - P[a, 1], P[b, 2] - P[a, 2]
        vx, vy, vz = P[c, 0] - P[a, 0], P[c, 1] - P[a, 1], P[c, 2] - P[a, 2]
        nrm[f, 0] = uy * vz - uz * vy
        nrm[f, 1] = uz * vx - ux * vz
        nrm[f, 2] = ux * vy - uy * vx
        for k in range(3):
            cen[f, k] = (P[a, k] + P[b, k] + P[c, k]) / 3.0
    return cen, nrm
