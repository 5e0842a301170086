"""Checks on a `Mesh` handed to the renderer through the API, so bad arrays raise `MeshError`, never crash.

A mesh from the loader is valid by construction; one built by hand may have a face index past the last
vertex (the kernels would read outside the arrays), a negative one (numpy would wrap it around
silently), NaN positions, or arrays of the wrong shape. `check_mesh` does the O(1) checks (types and
shapes); `check_mesh_arrays` reads the contents, and `mesh.order.draw_mesh` runs it whenever it sees
arrays it has not seen before (its fingerprint of their contents), so it is paid once per mesh version.
"""
from __future__ import annotations

import numpy as np

from ..errors import MeshError


def _name(mesh) -> str:
    return f"mesh {getattr(mesh, 'name', '?')!r}"


def check_mesh(mesh):
    """`mesh` itself, after checking it has positions (V, 3), normals (V, 3) and integer faces (F, 3), F > 0."""
    for attr in ("positions", "normals", "faces"):
        if not isinstance(getattr(mesh, attr, None), np.ndarray):
            raise MeshError(f"{_name(mesh)}: {attr} must be a numpy array, got {type(getattr(mesh, attr, None)).__name__}")
    p, n, f = mesh.positions, mesh.normals, mesh.faces
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] == 0:
        raise MeshError(f"{_name(mesh)}: positions must have shape (V, 3) with V > 0, got {p.shape}")
    if n.shape != p.shape:
        raise MeshError(f"{_name(mesh)}: normals must have the shape of positions {p.shape}, got {n.shape}")
    if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] == 0:
        raise MeshError(f"{_name(mesh)}: faces must have shape (F, 3) with F > 0, got {f.shape}")
    if not np.issubdtype(f.dtype, np.integer):
        raise MeshError(f"{_name(mesh)}: faces must be integers, got {f.dtype}")
    for a, what in ((p, "positions"), (n, "normals")):
        if not np.issubdtype(a.dtype, np.floating) and not np.issubdtype(a.dtype, np.integer):
            raise MeshError(f"{_name(mesh)}: {what} must be numbers, got {a.dtype}")
    return mesh


def check_mesh_arrays(mesh) -> None:
    """Contents: every face index in 0..V-1, every position and normal finite (MeshError naming the first)."""
    check_mesh(mesh)
    p, n, f = mesh.positions, mesh.normals, mesh.faces
    V = p.shape[0]
    lo, hi = int(f.min()), int(f.max())
    if lo < 0 or hi >= V:
        bad = np.flatnonzero(((f < 0) | (f >= V)).any(axis=1))[0]
        raise MeshError(f"{_name(mesh)}: face {bad} has vertex index {f[bad].tolist()} outside 0..{V - 1}")
    for a, what in ((p, "position"), (n, "normal")):
        ok = np.isfinite(a).all(axis=1)
        if not ok.all():
            i = int(np.flatnonzero(~ok)[0])
            raise MeshError(f"{_name(mesh)}: {int((~ok).sum())} vertex {what}(s) are NaN or infinite "
                            f"(first: {what}s[{i}] = {a[i].tolist()})")
