"""The analytic surfaces behind the `sphere` and `torus` primitives: what the `truth` method needs from a scene.

`analytic_surface(scene)` says which surface the scene's mesh tessellates (SceneError naming why for any
other mesh: the teapot, a mesh file), `surface_of` adds the model's normal matrix (what `spans.truth`
packs into its kernels' parameters), `true_normals` is the kernel's formula in float64 (for tests and checks) and
`turns_into_itself` says when the object motion leaves the surface in place (the temporal error against
truth is then defined under object motion). Kept out of `spans/` so that editing it recompiles nothing.
"""
from __future__ import annotations

import numpy as np

from .errors import SceneError

ANALYTIC = ("sphere", "torus")


def analytic_surface(scene) -> tuple[str, float]:
    """(surface, R) of the scene's mesh: ("sphere", 0) or ("torus", major_radius); SceneError otherwise."""
    mesh = scene.mesh
    if mesh.primitive not in ANALYTIC:
        what = f"the primitive {mesh.primitive!r}" if mesh.primitive else f"the mesh file {mesh.path.name}"
        raise SceneError(f"reference truth: {what} is not an analytic primitive (truth needs mesh "
                         f"{{\"primitive\": \"sphere\"}} or {{\"primitive\": \"torus\"}})")
    return mesh.primitive, float(mesh.params.get("major_radius") or 0.0) if mesh.primitive == "torus" else 0.0


def surface_of(scene) -> tuple[str, float, np.ndarray]:
    """(surface, R, model normal matrix) of the scene's analytic mesh (SceneError otherwise): what `truth`'s
    kernel parameters are made of (`spans.truth.scene_params`, which imports this module, never the reverse)."""
    from . import camera as cam

    surface, R = analytic_surface(scene)
    t = scene.transform
    return surface, R, cam.normal_matrix(cam.model_matrix(t.scale, t.rotate_deg, t.translate))


def check_scene(scene) -> None:
    """SceneError naming why `scene` has no truth reference (its mesh is not an analytic primitive)."""
    analytic_surface(scene)


def turns_into_itself(scene) -> bool:
    """Whether the scene's analytic surface maps onto itself as the object motion turns it
    (`animation.motion`: rotate_deg[1] grows, M = T Rz Ry Rx S): the sphere under a scale equal in x and z
    with no x rotation, the torus likewise (its axis is the model's Y). Then every pixel shows the same
    surface point in every frame and the temporal error against truth is defined under object motion.
    (Any scale equal in x and z and an x rotation of 0 or 180 degrees keep the Y axis the surface's axis; a
    sphere under a uniform scale turns into itself whatever the rotation.)"""
    sx, sy, sz = scene.transform.scale
    if scene.mesh.primitive not in ANALYTIC:
        return False
    if scene.mesh.primitive == "sphere" and sx == sy == sz:
        return True
    return sx == sz and scene.transform.rotate_deg[0] % 180.0 == 0.0


def true_normals(surface: str, major_radius: float, P: np.ndarray) -> np.ndarray:
    """(n, 3) unit model-space normals of the analytic surface at points P (n, 3), in float64: the kernel's
    formula, for tests and checks (a point on the torus's axis gets (0, ±1, 0))."""
    P = np.asarray(P, np.float64)
    d = P.copy()
    if surface == "torus":
        rho = np.hypot(P[:, 0], P[:, 2])
        s = np.divide(major_radius, rho, out=np.zeros_like(rho), where=rho > 0)
        d[:, 0] -= s * P[:, 0]
        d[:, 2] -= s * P[:, 2]
        d[rho == 0, 0] = d[rho == 0, 2] = 0.0
    return d / np.linalg.norm(d, axis=1, keepdims=True)
