"""Degenerate-face removal and normals by the rules of SCENE.md (numpy only)."""
from __future__ import annotations

import numpy as np

#: Normal given to a vertex no face uses (it is never drawn; any unit vector would do).
UNREFERENCED_NORMAL = (0.0, 0.0, 1.0)


def face_cross(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(p1 - p0) x (p2 - p0) per face: the face normal with length 2 x area (the smooth-normal weight)."""
    p = positions[faces]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def degenerate_mask(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """True for faces with a repeated index or an exactly zero cross product (no area, no normal)."""
    f = faces
    rep = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])
    return rep | ~np.any(face_cross(positions, faces) != 0.0, axis=1)


def position_groups(positions: np.ndarray) -> np.ndarray:
    """Group id per vertex; vertices with exactly the same xyz share one (-0.0 counts as 0.0)."""
    _, inv = np.unique(positions + 0.0, axis=0, return_inverse=True)
    return inv.reshape(-1)


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=1, keepdims=True)
    return v / n


def smooth_normals(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, int, int]:
    """Area-weighted smooth normals over all corners at exactly the same position.

    Returns (normals (V, 3) unit, fallback, unreferenced). Fallback: a position whose weighted
    sum is exactly zero (e.g. two opposite faces) takes the normal of its largest adjacent face;
    `fallback` counts those vertices. `unreferenced` counts vertices no face uses; they share
    their position's normal, or get UNREFERENCED_NORMAL if no face touches that position.
    """
    v = len(positions)
    cross = face_cross(positions, faces)
    gid = position_groups(positions)
    ng = int(gid.max()) + 1 if v else 0
    corner_g = gid[faces].reshape(-1)
    w = np.repeat(cross, 3, axis=0)
    acc = np.stack([np.bincount(corner_g, weights=w[:, c], minlength=ng) for c in range(3)], axis=1)
    used = np.bincount(corner_g, minlength=ng) > 0
    zero = used & ~np.any(acc != 0.0, axis=1)
    if zero.any():
        # largest adjacent face per position group: sort corners by area, last write wins
        area = np.repeat(np.linalg.norm(cross, axis=1), 3)
        order = np.argsort(area, kind="stable")
        best = np.empty((ng, 3))
        best[corner_g[order]] = w[order]
        acc[zero] = best[zero]
    acc[~used] = UNREFERENCED_NORMAL
    n = _unit(acc)[gid]
    vert_used = np.zeros(v, bool)
    vert_used[faces.reshape(-1)] = True
    return n, int(np.count_nonzero(zero[gid] & vert_used)), int(np.count_nonzero(~vert_used))


def flat_split(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every face gets its own 3 vertices carrying the unit face normal (faceted shading)."""
    p = positions[faces].reshape(-1, 3)
    n = np.repeat(_unit(face_cross(positions, faces)), 3, axis=0)
    f = np.arange(len(p), dtype=np.int32).reshape(-1, 3)
    return p, n, f


def fix_file_normals(file_normals: np.ndarray, smooth: np.ndarray) -> tuple[np.ndarray, int]:
    """Normalize file normals; zero-length or non-finite ones take the smooth normal (counted)."""
    n = np.asarray(file_normals, dtype=np.float64)
    with np.errstate(invalid="ignore", over="ignore"):
        length = np.linalg.norm(n, axis=1)
    bad = ~np.isfinite(length) | (length == 0.0)
    out = np.empty_like(n)
    good = ~bad
    out[good] = n[good] / length[good, None]
    out[bad] = smooth[bad]
    return out, int(np.count_nonzero(bad))
