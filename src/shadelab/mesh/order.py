"""Draw order: a mesh's faces sorted along a Z-order (Morton) curve of their centroids, vertices
renumbered by first use.

Why: the band kernel visits each band's triangles in submission order and gathers their corners. In file
order, triangles that land in one band of the image come from all over the vertex arrays, so nearly
every gather misses the caches; in Z-order they come from a few compact runs. Measured on the armadillo
(346K faces, 1024x1024, 2 threads, `phong`): raster + shade 42 -> 32 ms, setup 13 -> 11 ms; a random
face order costs 57 ms.

The order depends only on the mesh (not on the view), so it is computed once per mesh and kept on the
`Mesh` object with a fingerprint of its arrays: editing the arrays in place, or assigning new ones, makes
the next render compute a new order instead of drawing a stale one. Both backends draw this order, so
depth ties (LESS: the first triangle drawn wins) resolve alike in both.
"""
from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .._jit import kernel
from .validate import check_mesh, check_mesh_arrays

MORTON_BITS = 10  # cells per axis: 1024 (a 30-bit code; _spread3 handles 10 bits)


@dataclass(frozen=True)
class DrawMesh:
    """What the renderer draws: positions/normals (V', 3) float64 of the referenced vertices, faces (F, 3)
    int64 into them in draw order, face_ids (F,) the index of each face in the source Mesh, and the source
    mesh's stats. A DrawMesh is drawn as it is: `draw_mesh` returns it unchanged (a `Renderer` keeps one,
    so its frames do not hash the mesh again)."""

    positions: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    face_ids: np.ndarray
    fingerprint: tuple
    stats: dict


@kernel(parallel=True)
def _digest(words):
    """Order-sensitive 64-bit sum of a uint32 array: each word times an odd multiplier of its index."""
    n = words.shape[0]
    h = numba.uint64(0)
    for i in numba.prange(n):
        m = numba.uint64(2 * i + 1) * numba.uint64(0x9E3779B97F4A7C15)
        h += (numba.uint64(words[i]) + numba.uint64(1)) * m
    return h


def fingerprint(*arrays: np.ndarray) -> tuple:
    """Identity, shape, dtype and a content digest of each array (about 1 ms for 12 MB on 2 cores)."""
    out = []
    for a in arrays:
        c = np.ascontiguousarray(a)
        words = c.reshape(-1).view(np.uint8)
        pad = (-words.shape[0]) % 4
        if pad:
            words = np.concatenate([words, np.zeros(pad, np.uint8)])
        out.append((a.shape, a.dtype.str, int(_digest(words.view(np.uint32)))))
    return tuple(out)


@kernel(inline="always")
def _spread3(q):
    """Bits 0..9 of q moved to bits 0, 3, 6, ..., 27."""
    q &= 0x3FF
    q = (q | (q << 16)) & 0x30000FF
    q = (q | (q << 8)) & 0x300F00F
    q = (q | (q << 4)) & 0x30C30C3
    q = (q | (q << 2)) & 0x9249249
    return q


@kernel(parallel=True)
def morton_codes(pos, faces):
    """30-bit Z-order code of each face's centroid, in 1024 cells per axis of the centroids' bounding cube."""
    F = faces.shape[0]
    cent = np.empty((F, 3))
    for f in numba.prange(F):
        for k in range(3):
            cent[f, k] = (pos[faces[f, 0], k] + pos[faces[f, 1], k] + pos[faces[f, 2], k]) / 3.0
    lo = np.empty(3)
    extent = 0.0
    for k in range(3):
        lo[k] = cent[:, k].min()
        extent = max(extent, cent[:, k].max() - lo[k])
    top = (1 << MORTON_BITS) - 1
    scale = top / extent if extent > 0.0 else 0.0
    codes = np.empty(F, np.int64)
    for f in numba.prange(F):
        code = 0
        for k in range(3):
            q = min(max(np.int64((cent[f, k] - lo[k]) * scale), 0), top)
            code |= _spread3(q) << k
        codes[f] = code
    return codes


@kernel
def _renumber(faces, nverts):
    """New vertex index by first use along `faces` (F, 3); returns (new faces, old index of each new one)."""
    new_id = np.full(nverts, -1, np.int64)
    old_of = np.empty(nverts, np.int64)
    out = np.empty(faces.shape, np.int64)
    count = 0
    for f in range(faces.shape[0]):
        for k in range(3):
            v = faces[f, k]
            if new_id[v] < 0:
                new_id[v] = count
                old_of[count] = v
                count += 1
            out[f, k] = new_id[v]
    return out, old_of[:count].copy()


def draw_mesh(mesh) -> DrawMesh:
    """The mesh in draw order, computed once per mesh and its array contents (see the module docstring)."""
    if isinstance(mesh, DrawMesh):
        return mesh
    check_mesh(mesh)
    fp = (id(mesh.positions), id(mesh.normals), id(mesh.faces)) + fingerprint(mesh.positions, mesh.normals,
                                                                              mesh.faces)
    cached = getattr(mesh, "_draw_mesh", None)
    if cached is not None and cached.fingerprint == fp:
        return cached
    check_mesh_arrays(mesh)  # arrays not seen before: no index outside them, nothing non-finite
    pos = np.ascontiguousarray(mesh.positions, dtype=np.float64)
    faces = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    codes = morton_codes(pos, faces)
    order = np.argsort(codes, kind="stable")
    new_faces, old_of = _renumber(faces[order], pos.shape[0])
    nrm = np.ascontiguousarray(mesh.normals, dtype=np.float64)
    d = DrawMesh(pos[old_of], nrm[old_of], new_faces, order.astype(np.int64), fp, dict(mesh.stats))
    object.__setattr__(mesh, "_draw_mesh", d)
    return d
