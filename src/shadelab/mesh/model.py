"""`Mesh`: triangles ready to draw, and `build_mesh`, the one place that checks geometry and picks normals.

Files (`mesh.loader`) and primitives (`mesh.primitives`) both end in `build_mesh`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import MeshError
from ..scene.values import FLOAT32_MAX
from .normals import degenerate_mask, fix_file_normals, flat_split, smooth_normals


@dataclass
class Mesh:
    """Triangles ready to draw, in file coordinates, with per-vertex unit normals.

    stats: faces_in (triangles read), degenerate_skipped, normals_recomputed (bad file normals
    replaced by smooth ones), normals_source ("file" | "smooth" | "flat" | "mixed": some vertices
    had file normals and some not), parts, smooth_fallback (positions whose area-weighted sum
    was zero and took their largest face's normal), unreferenced (vertices no face uses).
    """

    positions: np.ndarray
    normals: np.ndarray
    faces: np.ndarray
    name: str
    stats: dict = field(default_factory=dict)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) corners of the vertices the faces use (unreferenced ones are ignored)."""
        return bounds(self)


def bounds(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) xyz over the vertices referenced by the faces; for framing a camera."""
    used = mesh.positions[np.unique(mesh.faces)]
    return used.min(axis=0), used.max(axis=0)


def build_mesh(positions: np.ndarray, faces: np.ndarray, name: str, normals: str = "auto", *,
               file_normals: np.ndarray | None = None, file_normal_mask: np.ndarray | None = None,
               parts: int = 1, source: str | None = None) -> Mesh:
    """Check geometry, drop degenerate faces and pick normals by `normals` (auto|smooth|flat)."""
    where = source or name
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(faces).reshape(-1, 3)
    faces_in = len(faces)
    if faces_in == 0:
        raise MeshError(f"{where}: the mesh has no faces")
    bad = ~np.isfinite(positions).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MeshError(f"{where}: {int(bad.sum())} vertex position(s) are NaN or infinite "
                        f"(first: vertex {i} counting from 0, {positions[i].tolist()})")
    big = (np.abs(positions) > FLOAT32_MAX).any(axis=1)  # finite, but inf (then NaN) in float32 arithmetic
    if big.any():
        i = int(np.flatnonzero(big)[0])
        raise MeshError(f"{where}: {int(big.sum())} vertex position(s) are beyond float32 range (magnitude "
                        f"<= 3.4e38: the renderer computes in float32) "
                        f"(first: vertex {i} counting from 0, {positions[i].tolist()})")
    if faces.min() < 0 or faces.max() >= len(positions):
        raise MeshError(f"{where}: face indices out of range 0..{len(positions) - 1}")
    faces = faces.astype(np.int64)
    degenerate = degenerate_mask(positions, faces)
    skipped = int(degenerate.sum())
    if skipped == faces_in:
        raise MeshError(f"{where}: all {faces_in} faces are degenerate (zero area or repeated vertex)")
    faces = faces[~degenerate]
    stats = {"faces_in": faces_in, "degenerate_skipped": skipped, "normals_recomputed": 0,
             "normals_source": normals if normals != "auto" else "smooth", "parts": parts,
             "smooth_fallback": 0, "unreferenced": 0}
    if normals == "flat":
        p, n, f = flat_split(positions, faces)
        return Mesh(p, n, f, name, stats)
    smooth, fallback, unreferenced = smooth_normals(positions, faces)
    stats["smooth_fallback"], stats["unreferenced"] = fallback, unreferenced
    n = smooth
    if normals == "auto" and file_normals is not None:
        mask = np.ones(len(positions), bool) if file_normal_mask is None else np.asarray(file_normal_mask)
        n = smooth.copy()
        fixed, recomputed = fix_file_normals(file_normals[mask], smooth[mask])
        n[mask] = fixed
        stats["normals_recomputed"] = recomputed
        stats["normals_source"] = "file" if mask.all() else "mixed"
    return Mesh(positions, n, faces.astype(np.int32), name, stats)
