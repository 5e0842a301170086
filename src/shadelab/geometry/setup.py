"""From a scene and its mesh to window-space vertices with the attributes the span methods need.

`world_vertices` transforms the mesh (world positions and normals, clip coordinates); `screen_geometry`
clips the triangles and projects the vertices with their span attributes. The varying vectors (what span
methods interpolate and normalise) are N, then L for each point light, then V when the viewer is local.
Directional lights and an infinite viewer are constant and go to the shading stage instead. With
perspective interpolation each vertex's vectors are multiplied by q = 1/w: they then vary linearly in
screen space and point the same way as the perspective-correct value, so the normalised result is
perspective-correct with no per-pixel division.

This stage knows nothing of span methods: the caller says whether it wants per-vertex colours (Gouraud)
and hands them in.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import camera as cam
from .clip import clip_guard, clip_triangles
from .vertex import screen_vertices, transform_vertices


class WorldVertices(NamedTuple):
    P: np.ndarray      # (V, 3) float64 world positions
    N: np.ndarray      # (V, 3) float64 unit world normals (a zero normal stays zero)
    clip: np.ndarray   # (V, 4) float64 clip coordinates
    faces: np.ndarray  # (F, 3) int64


def world_vertices(scene, mesh) -> WorldVertices:
    """Model, normal and view-projection transforms of SCENE.md applied to `mesh` (a DrawMesh or Mesh)."""
    W, H = scene.image.width, scene.image.height
    c = scene.camera
    t = scene.transform
    model = cam.model_matrix(t.scale, t.rotate_deg, t.translate)
    view = cam.look_at(c.eye, c.target, c.up)
    proj = cam.perspective(c.fov_y_deg, W / H, c.near, c.far)
    P, N, clip = transform_vertices(np.ascontiguousarray(mesh.positions, dtype=np.float64),
                                    np.ascontiguousarray(mesh.normals, dtype=np.float64),
                                    model, cam.normal_matrix(model), proj @ view)
    return WorldVertices(P, N, clip, np.ascontiguousarray(mesh.faces, dtype=np.int64))


def screen_geometry(scene, wv: WorldVertices, light_positions: np.ndarray, vert_color: np.ndarray | None):
    """Clip against near, far and the guard band, then window coordinates (fixed point), depth and span
    attributes of every vertex: (X, Y, Z, attr, tris, tri_face) as `backends.software.band.ScreenGeometry`
    wants them (the caller adds the face colours). `vert_color`: (V, 3) float32 Gouraud colours or None."""
    W, H = scene.image.width, scene.image.height
    P, N, clip, faces = wv
    vc = np.zeros((P.shape[0], 3), np.float32) if vert_color is None else vert_color
    tris, tri_face, new_face, new_w = clip_triangles(np.ascontiguousarray(clip), faces, clip_guard(W, H))
    if new_face.shape[0]:
        corners = faces[new_face]  # (K, 3)

        def extend(a):
            return np.concatenate([a, np.einsum("km,kmj->kj", new_w, a[corners])], axis=0)

        P, N, clip = extend(P), extend(N), extend(clip)
        vc = extend(vc.astype(np.float64)).astype(np.float32)
    X, Y, Z, attr = screen_vertices(P, N, clip, np.ascontiguousarray(vc), light_positions,
                                    np.asarray(scene.camera.eye, np.float64), scene.viewer == "local",
                                    scene.interpolation == "perspective", W, H, float(cam.SUBPIXEL))
    return X, Y, Z, attr, tris, tri_face
