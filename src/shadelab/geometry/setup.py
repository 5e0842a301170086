"""From a scene and its mesh to screen-space vertices with the attributes the span methods need.

The varying vectors (what span methods interpolate and normalise) are N, then L for each point light,
then V when the viewer is local. Directional lights and an infinite viewer are constant and go to the
shade stage as uniforms. With perspective interpolation each vertex's vectors are multiplied by q = 1/w:
they then vary linearly in screen space and point the same way as the perspective-correct value, so the
normalised result is perspective-correct with no per-pixel division.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import camera as cam
from ..shading.lighting import normalize_range, shade_range
from .clip import clip_guard, clip_triangles
from .vertex import face_points, point_vectors, screen_vertices, transform_vertices

SUBPIXEL = 256  # vertex positions snap to 1/256 pixel, as GPUs and llvmpipe do


@dataclass
class Uniforms:
    """What the shade stage needs besides the G-buffer (see shading.lighting)."""

    nvec: int
    lsrc: np.ndarray    # (nl,) int64
    lconst: np.ndarray  # (nl, 3) float32
    lcol: np.ndarray    # (nl, 3) float32
    vsrc: int
    vconst: np.ndarray  # (3,) float32
    uni: np.ndarray     # (8,) float32
    ipow: int


@dataclass
class ScreenGeometry:
    X: np.ndarray         # (V',) int64 fixed-point window x (1/256 px)
    Y: np.ndarray         # (V',) int64
    Z: np.ndarray         # (V',) float64 window depth
    attr: np.ndarray      # (V', NA) float32: 3*nvec vector comps, then colour*q (3), q (1)
    tris: np.ndarray      # (T, 3) int64
    tri_face: np.ndarray  # (T,) int64
    face_color: np.ndarray  # (F, 3) float32 flat colour per face (zeros unless needed)
    uniforms: Uniforms
    faces_in: int


def make_uniforms(scene) -> Uniforms:
    m = scene.material
    color = np.asarray(m.color, np.float64)
    point = [l for l in scene.lights if l.type == "point"]
    nvec = 1 + len(point) + (1 if scene.viewer == "local" else 0)
    lsrc, lconst, lcol = [], [], []
    pi = 0
    for light in scene.lights:
        if light.type == "point":
            pi += 1
            lsrc.append(pi)
            lconst.append((0.0, 0.0, 0.0))
        else:
            d = -np.asarray(light.direction, np.float64)
            lsrc.append(-1)
            lconst.append(tuple(d / np.linalg.norm(d)))
        lcol.append(light.color)
    if scene.viewer == "local":
        vsrc, vconst = 1 + len(point), np.zeros(3)
    else:
        vsrc, vconst = -1, -cam.forward(scene.camera.eye, scene.camera.target)
    uni = np.zeros(8, np.float32)
    uni[0:3] = np.float32(m.ka) * np.asarray(scene.ambient, np.float32) * color.astype(np.float32)
    uni[3:6] = np.float32(m.kd) * color.astype(np.float32)
    uni[6] = m.ks
    uni[7] = m.shininess
    s = float(m.shininess)
    ipow = int(s) if s == int(s) and s <= 1 << 20 else -1
    return Uniforms(nvec, np.asarray(lsrc, np.int64), np.asarray(lconst, np.float32).reshape(-1, 3),
                    np.asarray(lcol, np.float32).reshape(-1, 3), int(vsrc), np.asarray(vconst, np.float32),
                    uni, ipow)


def point_light_positions(scene) -> np.ndarray:
    """(L, 3) float64 positions of the point lights, in scene order (the order of the L vectors)."""
    return np.asarray([l.position for l in scene.lights if l.type == "point"], np.float64).reshape(-1, 3)


def light_points(scene, u: Uniforms, P: np.ndarray, N: np.ndarray) -> np.ndarray:
    """Lighting at n points (vertices or face centroids), clamped to [0, 1]: (n, 3) float32.

    Runs the same normalise and shade kernels as the per-pixel path, on a one-row buffer."""
    n = P.shape[0]
    g = point_vectors(np.ascontiguousarray(P, np.float64), np.ascontiguousarray(N, np.float64),
                      point_light_positions(scene), np.asarray(scene.camera.eye, np.float64),
                      scene.viewer == "local")
    normalize_range(g, u.nvec, 0, 0, n)
    acc = np.empty((3, n), np.float32)
    work = np.empty((4, n), np.float32)
    shade_range(g, u.nvec, 0, 0, n, u.lsrc, u.lconst, u.lcol, u.vsrc, u.vconst, u.uni, u.ipow, acc, work)
    return np.clip(acc.T, 0.0, 1.0).astype(np.float32)


def setup_geometry(scene, mesh, attrs: int) -> ScreenGeometry:
    """Transform, light (Gouraud/flat), clip and project the mesh. `attrs`: the method's ATTR_* need."""
    from ..spans.registry import ATTR_COLOR, ATTR_FACE

    W, H = scene.image.width, scene.image.height
    c = scene.camera
    t = scene.transform
    model = cam.model_matrix(t.scale, t.rotate_deg, t.translate)
    nmat = cam.normal_matrix(model)
    view = cam.look_at(c.eye, c.target, c.up)
    proj = cam.perspective(c.fov_y_deg, W / H, c.near, c.far)
    P, N, clip = transform_vertices(np.ascontiguousarray(mesh.positions, dtype=np.float64),
                                    np.ascontiguousarray(mesh.normals, dtype=np.float64), model, nmat, proj @ view)
    faces = np.ascontiguousarray(mesh.faces, dtype=np.int64)
    u = make_uniforms(scene)

    vert_color = np.zeros((P.shape[0], 3), np.float32)
    if attrs == ATTR_COLOR:
        vert_color = light_points(scene, u, P, N)
    face_color = np.zeros((faces.shape[0], 3), np.float32)
    if attrs == ATTR_FACE:
        centroid, fn = face_points(P, faces)
        face_color = light_points(scene, u, centroid, fn)

    tris, tri_face, new_face, new_w = clip_triangles(np.ascontiguousarray(clip), faces, clip_guard(W, H))
    if new_face.shape[0]:
        corners = faces[new_face]  # (K, 3)

        def extend(a):
            return np.concatenate([a, np.einsum("km,kmj->kj", new_w, a[corners])], axis=0)

        P, N, clip = extend(P), extend(N), extend(clip)
        vert_color = extend(vert_color.astype(np.float64)).astype(np.float32)
    X, Y, Z, attr = screen_vertices(P, N, clip, np.ascontiguousarray(vert_color), point_light_positions(scene),
                                    np.asarray(c.eye, np.float64), scene.viewer == "local",
                                    scene.interpolation == "perspective", W, H, float(SUBPIXEL))
    return ScreenGeometry(X, Y, Z, attr, tris, tri_face,
                          face_color, u, int(faces.shape[0]))
