"""Clipping of triangles in clip space against near, far and a guard band (Sutherland-Hodgman).

Each output vertex is a set of weights over its face's three original vertices, so every attribute
(position, normal, Gouraud colour) is interpolated linearly in clip space exactly as OpenGL does. The guard
band (|x|, |y| <= guard·w) only keeps fixed-point window coordinates bounded: it is so wide (+-4M pixels)
that real scenes never hit it, so no clipped vertex moves an edge that passes through the image.
"""
import numba
import numpy as np

from .._jit import kernel

#: Window coordinates stay within +-2**22 pixels, so the int64 edge functions of raster/edges.py (products of
#: two 1/256-pixel coordinates) cannot overflow; clip_guard() turns that into a guard band in NDC units.
MAX_WINDOW_PX = float(1 << 22)
_MAXV = 12  # a triangle clipped by 6 planes has at most 9 vertices


@kernel(inline="always")
def _plane_dist(p, cx, cy, cz, cw, guard):
    if p == 0:
        return cw + cz  # near: z >= -w
    if p == 1:
        return cw - cz  # far: z <= w
    if p == 2:
        return guard * cw + cx
    if p == 3:
        return guard * cw - cx
    if p == 4:
        return guard * cw + cy
    return guard * cw - cy


@kernel
def _clip_face(clip, f, wts, guard):
    """Clip face f (3 vertex indices); wts (2, _MAXV, 3) double buffer. Returns vertex count and buffer."""
    cur = 0
    for k in range(3):
        for m in range(3):
            wts[cur, k, m] = 1.0 if k == m else 0.0
    n = 3
    for p in range(6):
        # distances of current polygon vertices
        nxt = 1 - cur
        m_out = 0
        if n == 0:
            break
        prev = n - 1
        cp = _dist_of(clip, f, wts[cur, prev], p, guard)
        for k in range(n):
            ck = _dist_of(clip, f, wts[cur, k], p, guard)
            if ck >= 0.0:
                if cp < 0.0:
                    t = cp / (cp - ck)
                    for m in range(3):
                        wts[nxt, m_out, m] = wts[cur, prev, m] + t * (wts[cur, k, m] - wts[cur, prev, m])
                    m_out += 1
                for m in range(3):
                    wts[nxt, m_out, m] = wts[cur, k, m]
                m_out += 1
            elif cp >= 0.0:
                t = cp / (cp - ck)
                for m in range(3):
                    wts[nxt, m_out, m] = wts[cur, prev, m] + t * (wts[cur, k, m] - wts[cur, prev, m])
                m_out += 1
            prev = k
            cp = ck
        n = m_out
        cur = nxt
    return n, cur


@kernel(inline="always")
def _dist_of(clip, f, w, p, guard):
    cx = w[0] * clip[f[0], 0] + w[1] * clip[f[1], 0] + w[2] * clip[f[2], 0]
    cy = w[0] * clip[f[0], 1] + w[1] * clip[f[1], 1] + w[2] * clip[f[2], 1]
    cz = w[0] * clip[f[0], 2] + w[1] * clip[f[1], 2] + w[2] * clip[f[2], 2]
    cw = w[0] * clip[f[0], 3] + w[1] * clip[f[1], 3] + w[2] * clip[f[2], 3]
    return _plane_dist(p, cx, cy, cz, cw, guard)


@kernel(inline="always")
def _outcode(clip, v, guard):
    """Bit p set when vertex v is outside plane p (the planes of `_plane_dist`), in straight-line code: a
    loop over the planes calling `_plane_dist` cost 3.6 ms for the armadillo's 346K faces on one thread."""
    cx, cy, cz, cw = clip[v, 0], clip[v, 1], clip[v, 2], clip[v, 3]
    gw = guard * cw
    return ((cw + cz < 0.0) * 1 | (cw - cz < 0.0) * 2 | (gw + cx < 0.0) * 4 | (gw - cx < 0.0) * 8
            | (gw + cy < 0.0) * 16 | (gw - cy < 0.0) * 32)


@kernel(parallel=True)
def _classify(clip, faces, guard):
    """Per face: output triangle count and new-vertex count (0 new: passes through unclipped); and how
    many faces are not passed through as they are."""
    nv = clip.shape[0]
    nf = faces.shape[0]
    codes = np.empty(nv, np.int64)
    for v in numba.prange(nv):
        codes[v] = _outcode(clip, v, guard)
    ntri = np.empty(nf, np.int64)  # every element written below (no zero-fill pass)
    nnew = np.empty(nf, np.int64)
    changed = 0
    for fi in numba.prange(nf):
        f = faces[fi]
        a, b, c = codes[f[0]], codes[f[1]], codes[f[2]]
        ntri[fi] = 0
        nnew[fi] = 0
        if (a | b | c) == 0:
            ntri[fi] = 1
        elif (a & b & c) == 0:
            wts = np.empty((2, _MAXV, 3))
            n, cur = _clip_face(clip, f, wts, guard)
            if n >= 3:
                ntri[fi] = n - 2
                nnew[fi] = n
        if ntri[fi] != 1 or nnew[fi] != 0:
            changed += 1
    return ntri, nnew, changed


@kernel
def _emit(clip, faces, guard, ntri, nnew):
    nv = clip.shape[0]
    nf = faces.shape[0]
    T = 0
    K = 0
    for fi in range(nf):
        T += ntri[fi]
        K += nnew[fi]
    tris = np.empty((T, 3), np.int64)
    tri_face = np.empty(T, np.int64)
    new_face = np.empty(K, np.int64)
    new_w = np.empty((K, 3))
    wts = np.empty((2, _MAXV, 3))
    t = 0
    k = 0
    for fi in range(nf):
        if ntri[fi] == 0:
            continue
        f = faces[fi]
        if nnew[fi] == 0:
            tris[t, 0] = f[0]
            tris[t, 1] = f[1]
            tris[t, 2] = f[2]
            tri_face[t] = fi
            t += 1
            continue
        n, cur = _clip_face(clip, f, wts, guard)
        for m in range(n):
            new_face[k + m] = fi
            for q in range(3):
                new_w[k + m, q] = wts[cur, m, q]
        for m in range(1, n - 1):
            tris[t, 0] = nv + k
            tris[t, 1] = nv + k + m
            tris[t, 2] = nv + k + m + 1
            tri_face[t] = fi
            t += 1
        k += n
    return tris, tri_face, new_face, new_w


def clip_triangles(clip, faces, guard):
    """Returns (tris (T,3) int64 into the extended vertex list, tri_face (T,), new_face (K,), new_w (K,3)).

    Vertices 0..V-1 are the originals; vertex V+k is sum_m new_w[k,m] * original vertex faces[new_face[k], m].
    """
    ntri, nnew, changed = _classify(clip, faces, guard)
    if changed == 0:  # nothing clipped or culled: the faces themselves
        return faces, np.arange(faces.shape[0], dtype=np.int64), np.zeros(0, np.int64), np.zeros((0, 3))
    return _emit(clip, faces, guard, ntri, nnew)


def clip_guard(width: int, height: int) -> float:
    """Guard band in NDC units that keeps window coordinates within +-MAX_WINDOW_PX."""
    return MAX_WINDOW_PX / max(width, height)
