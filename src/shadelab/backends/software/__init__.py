"""The software backend: shadelab's own pipeline.

draw order (`mesh.order`) -> vertex stage (`geometry`) -> lighting at vertices or faces where the method
wants colours (`shading.lighting`) -> clip and project -> bin triangles into bands of rows (`raster.bins`)
-> per band, visibility (`raster.visibility`: a `BandSpans` record) then the shading pass (`band`: span
pass, the method's loop, normalise, light, write) -> Frame.

Visibility is compiled once, and so is the shading pass (the method's loop is a function value): a method
used for the first time compiles only its loop. The backend keeps the last frame's visibility: a frame
whose geometry (mesh, transform, camera, image size) is the last one's, in another method or light, is
only shaded again (`compare`, the viewer's method menu, `Renderer.render` in a loop).
"""
from __future__ import annotations

import time

import numba
import numpy as np

from ...errors import ShadelabError
from ... import clock
from ...frame import Frame, FrameStats, Redraw, StageSeconds, ThreadSeconds, check_outputs
from ...geometry.setup import screen_geometry, world_vertices
from ...geometry.vertex import face_points
from ...mesh.order import draw_mesh
from ...raster.bins import bin_triangles
from ...raster.triangles import setup_triangles
from ...raster.visibility import BandSpans, band_spans_for
from ...shading.lighting import light_points, lighting_for, point_light_positions
from ...spans.dispatch import fill_function
from ...spans.registry import METHODS, Inputs, parse_method
from ...threads import thread_count
from .band import BandParams, Bins, Drawn, ScreenGeometry, Shader, Targets, band_order, run_bands
from .schedule import run_on_threads

VISIBILITY, SHADING = 1, 2  # the passes of run_bands

_COMPILED: set[str] = set()  # methods this process has rendered (their kernels are compiled)
_PASSES_READY: list = []  # non-empty once this process has drawn a frame (the shared passes are compiled)
SERIAL_SETUP_FACES = 65536  # meshes with fewer faces are set up on one thread (see render)
BAND_H = 8  # rows per band (a thread takes one band at a time); its G-buffer is one row, reused row by row


def scratch_pad() -> int:
    """Pixels past a span's end the registered methods may use in their scratch (the largest)."""
    return max(m.scratch for m in METHODS.values())


def frame_geometry(scene, dm, inputs, light, width: int, height: int, tsetup=None):
    """(ScreenGeometry, TriangleSetup): the draw mesh `dm`'s window-space triangles, with Gouraud's vertex
    colours lit here when the method's inputs are colours, and flat's face colours for the faces of the
    triangles that survive triangle setup (a pixel centre in their box; the rest cannot be drawn).
    `tsetup`: the triangle setup of these same triangles, when the caller has it (a kept visibility)."""
    wv = world_vertices(scene, dm)
    vert_color = light_points(scene, light, wv.P, wv.N) if inputs == Inputs.VERTEX_COLOR else None
    if inputs == Inputs.POSITION:  # truth: the model-space position rides in the colour's place
        vert_color = np.ascontiguousarray(dm.positions, np.float32)
    geo = ScreenGeometry(*screen_geometry(scene, wv, point_light_positions(scene), vert_color),
                         np.zeros((wv.faces.shape[0], 3), np.float32))
    if tsetup is None:
        tsetup = setup_triangles(geo.X, geo.Y, geo.tris, width, height)
    if inputs == Inputs.FACE:
        live = np.unique(geo.tri_face[tsetup.box[:, 0] <= tsetup.box[:, 1]])
        if live.size:
            centroid, fn = face_points(wv.P, wv.faces[live])
            geo.face_color[live] = light_points(scene, light, centroid, fn)
    return geo, tsetup


class Visibility:
    """A frame's visibility as the backend keeps it: the triangle setup, the bins and the `BandSpans`
    record, with the geometry they were made for (`key`: the draw mesh, transform, camera, image size)."""

    def __init__(self, key, tsetup, bins: Bins, spans: BandSpans):
        self.key, self.tsetup, self.bins, self.spans = key, tsetup, bins, spans

    def matches(self, key) -> bool:
        return self.key[0] is key[0] and self.key[1:] == key[1:]


def visibility_key(scene, dm) -> tuple:
    """What a frame's visibility depends on: the mesh (the renderer's draw-order snapshot), its transform,
    the camera and the image size. Not the method, the lights, the material, the viewer or the
    interpolation."""
    return (dm, scene.transform, scene.camera, scene.image.width, scene.image.height)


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
    """shadelab's numba rasterizer. Keeps the last frame's visibility (see the module doc) and nothing
    else between frames but what `out=` hands back."""

    name = "software"

    def __init__(self, threads: int | None = None, timed: bool | None = None, reuse_visibility: bool = True):
        self.threads = threads
        self.timed = clock.AVAILABLE if timed is None else bool(timed) and clock.AVAILABLE
        #: shade a frame of the last frame's geometry without drawing visibility again (benchmarks of whole
        #: frames switch it off: every frame then draws everything)
        self.reuse_visibility = bool(reuse_visibility)
        self._visibility: Visibility | None = None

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
        warming = None
        if not _PASSES_READY:  # this process's first frame: the shared passes compile in a second process
            from ...compiling import start_warming_passes

            warming = start_warming_passes()
        fill = fill_function(spec)
        fill.compile()  # the method's own loop (compiled or loaded from the cache on first use)
        with thread_count(threads) as nthreads:
            t0 = time.perf_counter()
            light = lighting_for(scene)
            dm = draw_mesh(mesh)
            key = visibility_key(scene, dm)
            last = self._visibility
            vis = last if self.reuse_visibility and last is not None and last.matches(key) else None
            # the setup's small parallel kernels run on one thread for a small mesh: each parallel region
            # wakes every thread, and when another process holds a core that wake-up costs a time slice
            # (the default teapot's setup: 1.3 ms on one thread, 86-211 ms on two, one core busy); on one
            # thread they are the serial build (`_jit.SerialOrParallel`), which compiles in a fraction
            with thread_count(1 if mesh.faces.shape[0] < SERIAL_SETUP_FACES else nthreads):
                geo, tsetup = frame_geometry(scene, dm, info.inputs, light, W, H,
                                             None if vis is None else vis.tsetup)
                passes = SHADING
                if vis is None:
                    bins = Bins(*bin_triangles(tsetup.box, H, BAND_H))
                    vis = Visibility(key, tsetup, bins, band_spans_for(tsetup, bins, BAND_H, H, W,
                                                                        None if last is None else last.spans))
                    self._visibility = vis
                    passes = VISIBILITY | SHADING
            bg = tuple(float(v) for v in np.asarray(scene.image.background, np.float32))
            color, normal, depth, mask, ext = _frame_buffers(out, W, H, bg, normals)
            drawn = np.zeros(mesh.faces.shape[0], np.uint8)
            nb = vis.bins.offsets.shape[0] - 1
            bp = BandParams(W, H, BAND_H, np.asarray(bg, np.float32), scratch_pad(), band_order(nb, nthreads),
                            self.timed, normals)
            clocks = np.zeros((nb, len(clock.STAGES)), np.int64)
            if warming is not None:
                from ...compiling import await_passes

                await_passes(warming)
            if not _PASSES_READY:
                _PASSES_READY.append(True)
            t_setup = time.perf_counter() - t0
            t0 = time.perf_counter()
            run_on_threads(run_bands, nthreads, passes, fill, Shader(int(info.kind), int(info.inputs), iparams),
                           Drawn(geo, vis.tsetup, vis.bins), light, bp, vis.spans,
                           Targets(color, normal, depth, mask, ext, drawn, clocks))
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

    def visibility(self) -> "Visibility | None":
        """The last frame's visibility (its `spans` a `raster.visibility.BandSpans`), or None."""
        return self._visibility

    def close(self) -> None:
        self._visibility = None
