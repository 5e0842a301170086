"""`shadelab.render`: scene -> mesh -> camera/clip -> rasterize -> span method -> shade -> Frame."""
from __future__ import annotations

import time
from contextlib import contextmanager

import numba
import numpy as np

from .errors import ShadelabError
from .frame import Frame
from .geometry.setup import setup_geometry
from .mesh.order import draw_mesh
from .raster.bins import bin_triangles
from .raster.kernel import render_bands
from .spans.registry import parse_method

BAND_H = 8  # rows per band: a band's G-buffer (9 planes x 8 rows x 1024 px) stays in L2


@contextmanager
def _threads(n: int | None):
    old = numba.get_num_threads()
    want = numba.config.NUMBA_NUM_THREADS if n is None else int(n)
    if want < 1 or want > numba.config.NUMBA_NUM_THREADS:
        raise ShadelabError(f"threads: must be in 1..{numba.config.NUMBA_NUM_THREADS}, got {n}")
    numba.set_num_threads(want)
    try:
        yield want
    finally:
        numba.set_num_threads(old)


def _as_scene(scene):
    from .scene import Scene, default_scene, load_scene

    if scene is None:
        return default_scene()
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, dict):
        return Scene.from_dict(scene)
    return load_scene(scene)


def render(scene=None, method="phong", threads: int | None = None, mesh=None) -> Frame:
    """Render `scene` (a Scene, a dict, a path to a scene file, or None for the default scene).

    `method` is a spec string such as "binary:k=2,tail=exact"; `threads` defaults to all cores (the
    image does not depend on it); `mesh` may pass an already loaded Mesh to skip loading.
    """
    from .mesh import load_mesh

    t_start = time.perf_counter()
    spec = parse_method(method)
    scene = _as_scene(scene)
    t0 = time.perf_counter()
    if mesh is None:
        mesh = load_mesh(scene.mesh, scene.normals)
    t_load = time.perf_counter() - t0
    info = spec.info
    W, H = scene.image.width, scene.image.height

    with _threads(threads) as nthreads:  # the setup kernels are parallel too: one thread count for all
        t0 = time.perf_counter()
        geo = setup_geometry(scene, draw_mesh(mesh), info.attrs)
        offsets, items = bin_triangles(geo.X, geo.Y, geo.tris, W, H, BAND_H)
        color = np.empty((H, W, 3), np.float32)
        normal = np.empty((H, W, 3), np.float32)
        depth = np.empty((H, W), np.float32)
        owner = np.empty((H, W), np.int32)
        t_setup = time.perf_counter() - t0

        u = geo.uniforms
        t0 = time.perf_counter()
        render_bands(geo.X, geo.Y, geo.Z, geo.attr, geo.tris, geo.tri_face, geo.face_color, offsets, items,
                     W, H, BAND_H, info.method_id, spec.iparams, info.kind, info.attrs, u.nvec, u.lsrc,
                     u.lconst, u.lcol, u.vsrc, u.vconst, u.uni, u.ipow,
                     np.asarray(scene.image.background, np.float32), color, normal, depth, owner)
        t_raster = time.perf_counter() - t0

    mask = owner >= 0
    drawn = np.zeros(mesh.faces.shape[0], bool)
    drawn[geo.tri_face[items]] = True
    stats = {
        "method": str(spec),
        "width": W,
        "height": H,
        "triangles": int(mesh.stats.get("faces_in", mesh.faces.shape[0])),
        "triangles_drawn": int(np.count_nonzero(drawn)),
        "degenerate_skipped": int(mesh.stats.get("degenerate_skipped", 0)),
        "normals_recomputed": int(mesh.stats.get("normals_recomputed", 0)),
        "pixels_shaded": int(mask.sum()),
        "threads": nthreads,
        "seconds": {"load": t_load, "setup": t_setup, "raster_shade": t_raster,
                    "total": time.perf_counter() - t_start},
    }
    return Frame(color=color, depth=depth, mask=mask, normal=normal, method=str(spec), stats=stats)
