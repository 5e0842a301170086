"""The software backend: shadelab's own pipeline.

draw order (`mesh.order`) -> vertex stage (`geometry`) -> lighting at vertices or faces where the method
wants colours (`shading.lighting`) -> clip and project -> bin triangles into bands of rows (`raster.bins`)
-> the band kernel (`band`: depth pass, span pass, the shading stage) -> Frame.
"""
from __future__ import annotations

import time

import numba
import numpy as np

from ..._jit import MethodTag
from ...errors import ShadelabError
from ... import clock
from ...frame import Frame, FrameStats, Redraw, StageSeconds, ThreadSeconds, check_outputs
from ...geometry.setup import screen_geometry, world_vertices
from ...geometry.vertex import face_points
from ...mesh.order import draw_mesh
from ...raster.bins import bin_triangles
from ...raster.triangles import setup_triangles
from ...shading.lighting import light_points, lighting_for, point_light_positions
from ...spans.registry import METHODS, Inputs, parse_method
from ...threads import thread_count
from .band import BandParams, Bins, ScreenGeometry, Targets, band_order, render_bands

_COMPILED: set[str] = set()  # methods this process has rendered (their kernels are compiled)
SERIAL_SETUP_FACES = 65536  # meshes with fewer faces are set up on one thread (see render)
BAND_H = 8  # rows per band (a thread takes one band at a time); its G-buffer is one row, reused row by row


def scratch_pad() -> int:
    """Pixels past a span's end the registered methods may use in their scratch (the largest)."""
    return max(m.scratch for m in METHODS.values())


def frame_geometry(scene, dm, inputs, light, width: int, height: int):
    """(ScreenGeometry, TriangleSetup): the draw mesh `dm`'s window-space triangles, with Gouraud's vertex
    colours lit here when the method's inputs are colours, and flat's face colours for the faces of the
    triangles that survive triangle setup (a pixel centre in their box; the rest cannot be drawn)."""
    wv = world_vertices(scene, dm)
    vert_color = light_points(scene, light, wv.P, wv.N) if inputs == Inputs.VERTEX_COLOR else None
    if inputs == Inputs.POSITION:  # truth: the model-space position rides in the colour's place
        vert_color = np.ascontiguousarray(dm.positions, np.float32)
    geo = ScreenGeometry(*screen_geometry(scene, wv, point_light_positions(scene), vert_color),
                         np.zeros((wv.faces.shape[0], 3), np.float32))
    tsetup = setup_triangles(geo.X, geo.Y, geo.tris, width, height)
    if inputs == Inputs.FACE:
        live = np.unique(geo.tri_face[tsetup.box[:, 0] <= tsetup.box[:, 1]])
        if live.size:
            centroid, fn = face_points(wv.P, wv.faces[live])
            geo.face_color[live] = light_points(scene, light, centroid, fn)
    return geo, tsetup


def _device() -> str:
    import llvmlite.binding as ll

    return f"numba {numba.__version__} on {ll.get_host_cpu_name()}"


def _frame_buffers(out: Frame | None, W: int, H: int, background: tuple, normals: bool = True):
    """(color, normal, depth, mask, extents) to draw into: `out`'s arrays, or new ones. `extents` says,
    per row, which pixels may differ from the background: the last frame's covered extent when `out` was
    drawn by this backend with the same background, else the whole row."""
    if out is not None:
        if out.width != W or out.height != H:
            raise ShadelabError(f"out: the frame is {out.width}x{out.height}, the scene draws {W}x{H}")
        ext = out.redraw.extents_for(background, normals) if out.redraw is not None else None
        if ext is None:
            ext = np.empty((H, 2), np.int64)
            ext[:, 0], ext[:, 1] = 0, W
        return out.color, out.normal, out.depth, out.mask, ext
    ext = np.empty((H, 2), np.int64)
    ext[:, 0], ext[:, 1] = 0, W
    # without normals the normal buffer is zeros that are never written (calloc'd pages: no memory traffic)
    nrm = np.empty((H, W, 3), np.float32) if normals else np.zeros((H, W, 3), np.float32)
    return (np.empty((H, W, 3), np.float32), nrm, np.empty((H, W), np.float32), np.empty((H, W), bool), ext)


class SoftwareBackend:
    """shadelab's numba rasterizer. Keeps nothing between frames but what `out=` hands back."""

    name = "software"

    def __init__(self, threads: int | None = None, timed: bool | None = None):
        self.threads = threads
        self.timed = clock.AVAILABLE if timed is None else bool(timed) and clock.AVAILABLE

    @property
    def methods(self) -> tuple[str, ...]:
        return tuple(METHODS)

    def render(self, scene, spec, mesh, threads: int | None = None, out: Frame | None = None,
               outputs=None) -> Frame:
        t_start = time.perf_counter()
        normals = "normal" in check_outputs(outputs)
        spec = parse_method(spec)
        info = spec.info
        W, H = scene.image.width, scene.image.height
        threads = self.threads if threads is None else threads
        iparams = spec.params_for(scene)  # SceneError first where the method cannot draw this scene
        with thread_count(threads) as nthreads:
            t0 = time.perf_counter()
            light = lighting_for(scene)
            # the setup's eight small parallel kernels run on one thread for a small mesh: each parallel
            # region wakes every thread, and when another process holds a core that wake-up costs a time
            # slice (the default teapot's setup: 1.3 ms on one thread, 86-211 ms on two, one core busy)
            with thread_count(1 if mesh.faces.shape[0] < SERIAL_SETUP_FACES else nthreads):
                geo, tsetup = frame_geometry(scene, draw_mesh(mesh), info.inputs, light, W, H)
                bins = Bins(*bin_triangles(tsetup.box, H, BAND_H))
            bg = tuple(float(v) for v in np.asarray(scene.image.background, np.float32))
            color, normal, depth, mask, ext = _frame_buffers(out, W, H, bg, normals)
            drawn = np.zeros(mesh.faces.shape[0], np.uint8)
            nb = bins.offsets.shape[0] - 1
            bp = BandParams(W, H, BAND_H, np.asarray(bg, np.float32), scratch_pad(), band_order(nb, nthreads),
                            self.timed, normals)
            clocks = np.zeros((nb, len(clock.STAGES)), np.int64)
            t_setup = time.perf_counter() - t0
            t0 = time.perf_counter()
            # bands are handed out one at a time (a thread that finishes early takes the next), so a core
            # another process holds slows the frame by its share of the bands, not by a fixed half of them.
            # The chunk size is set around this call only: render_bands' one parallel loop is the band loop
            # (set around the whole render, every per-pixel prange of the setup scheduled per iteration:
            # 2x slower). `with numba.parallel_chunksize` inside the kernel cannot be cached.
            old_chunk = numba.set_parallel_chunksize(1)
            try:
                render_bands(MethodTag(info.id), iparams, geo, tsetup, bins, light, bp,
                             Targets(color, normal, depth, mask, ext, drawn, clocks))
            finally:
                numba.set_parallel_chunksize(old_chunk)
            t_raster = time.perf_counter() - t0
        stats = FrameStats(
            backend=self.name, method=str(spec), width=W, height=H, triangles=int(mesh.faces.shape[0]),
            triangles_drawn=int(np.count_nonzero(drawn)), pixels_shaded=int(np.count_nonzero(mask)),
            threads=nthreads, degenerate_skipped=int(mesh.stats.get("degenerate_skipped", 0)),
            normals_recomputed=int(mesh.stats.get("normals_recomputed", 0)), device=_device(),
            seconds=StageSeconds(setup=t_setup, raster_shade=t_raster, total=time.perf_counter() - t_start),
            thread_seconds=ThreadSeconds(setup=t_setup, **clock.stage_seconds(clocks)) if self.timed else None)
        if info.name not in _COMPILED:  # this method's kernels are compiled and cached: say so, once
            from ...compiling import mark_compiled

            mark_compiled(info.name)
            _COMPILED.add(info.name)
        if out is None:
            out = Frame(color=color, depth=depth, mask=mask, normal=normal)
        out.method, out.stats, out.redraw = str(spec), stats, Redraw(ext, bg, normals)
        return out

    def close(self) -> None:
        pass
