"""Built-in primitives (sphere, torus, teapot), all closed, outward-wound, Y-up, centred on the origin."""
from __future__ import annotations

import functools
from importlib import resources

import numpy as np

from ..errors import MeshError, SceneError
from ..scene.values import primitive_params
from .model import Mesh, build_mesh


def make_primitive(name: str, params: dict | None = None, normals: str = "auto") -> Mesh:
    """Build a primitive; params are checked and defaulted as in a scene file (SCENE.md).

    Primitives have no file normals, so "auto" means smooth (area-weighted, SCENE.md rule).
    """
    try:
        p = primitive_params(name, dict(params or {}), key="mesh")
    except SceneError as e:
        raise MeshError(f"primitive {name!r}: {e}") from None
    mode = "smooth" if normals == "auto" else normals
    if name == "sphere":
        import trimesh

        s = trimesh.creation.icosphere(subdivisions=p["subdivisions"], radius=p["radius"])
        mesh = build_mesh(s.vertices, s.faces, "sphere", mode)
    elif name == "torus":
        pos, faces = torus_grid(p["major_radius"], p["minor_radius"], p["segments"], p["minor_segments"])
        mesh = build_mesh(pos, faces, "torus", mode)
    else:
        pos, faces = _teapot_arrays()
        # normals are computed in the archive's coordinates, then the positions are scaled
        # uniformly (which leaves unit normals unchanged)
        mesh = build_mesh(pos, faces, "teapot", mode)
        lo, hi = pos.min(axis=0), pos.max(axis=0)
        mesh.positions = (mesh.positions - (lo + hi) / 2.0) * (2.0 * p["size"] / float((hi - lo).max()))
    mesh.stats["normals_source"] = mode
    return mesh


def torus_grid(major: float, minor: float, segments: int, minor_segments: int) -> tuple[np.ndarray, np.ndarray]:
    """Parametric torus around the Y axis, one vertex per grid point (no seam duplicates), outward."""
    u = np.arange(segments) * (2.0 * np.pi / segments)
    v = np.arange(minor_segments) * (2.0 * np.pi / minor_segments)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    ring = major + minor * np.cos(vv)
    pos = np.stack([ring * np.cos(uu), minor * np.sin(vv), ring * np.sin(uu)], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(segments), np.arange(minor_segments), indexing="ij")
    a = i * minor_segments + j
    b = ((i + 1) % segments) * minor_segments + j
    c = ((i + 1) % segments) * minor_segments + (j + 1) % minor_segments
    d = i * minor_segments + (j + 1) % minor_segments
    faces = np.concatenate([np.stack([a, d, c], -1).reshape(-1, 3), np.stack([a, c, b], -1).reshape(-1, 3)])
    return pos, faces.astype(np.int32)


@functools.lru_cache(maxsize=1)
def _teapot_arrays() -> tuple[np.ndarray, np.ndarray]:
    """The shipped teapot (float32 positions as float64, int32 faces); see data/TEAPOT-LICENSE.txt."""
    ref = resources.files("shadelab").joinpath("data/teapot.npz")
    with resources.as_file(ref) as f, np.load(f) as d:
        pos, faces = d["positions"].astype(np.float64), d["faces"].astype(np.int32)
    pos.setflags(write=False)
    faces.setflags(write=False)
    return pos, faces
