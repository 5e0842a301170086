"""The viewer's frames: one `Renderer` for the server's fixed scene, each view drawn into reused buffers.

A view request (`viewer.request`) turns into the scene's camera orbited about its target, an image size,
and one or two methods; the error views render the request's reference (phong, or truth where the scene is
an analytic sphere or torus) at the same camera and colour
`metrics.level_map` / `metrics.angle_map_deg` (the one comparison) like the report's heat maps. Frames are
drawn with `out=` into one buffer per image size and role (the method's frame, the reference), so an
orbit allocates nothing per frame; the two most recent sizes are kept (the page's drag and full sizes).
Rendering is serialised by a lock (the numba kernels already use every core), and the server renders in
one thread of its own (`executor`), so the kernels' OpenMP thread team is made once, not once per worker
thread of the web framework.
"""
from __future__ import annotations

import threading
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..frame import Frame, FrameStats, to_rgb8
from ..metrics import angle_map_deg, level_map
from ..renderer import Renderer
from ..scene.framing import orbit_over_pole
from .encode import CMAPS, UNITS, colorize
from .request import ViewRequest

REFERENCE = "phong"
#: `scale=auto` uses the frame's largest error, but at least this (as the report's heat maps do), so an
#: error-free frame stays the colour bar's lowest colour.
AUTO_MIN_SCALE = {"error": 1.0, "angle": 0.01}
KEEP_SIZES = 2


def rgb8_covered(frame: Frame, background) -> np.ndarray:
    """`frame.rgb8()`, with the 8-bit rule applied only inside the covered pixels' bounding box: the rest
    of a frame is its background (a mesh seen whole covers a fraction of the image)."""
    rows = np.flatnonzero(frame.mask.any(axis=1))
    out = np.empty(frame.color.shape, np.uint8)
    out[...] = to_rgb8(np.asarray(background, np.float32))
    if rows.size:
        cols = np.flatnonzero(frame.mask.any(axis=0))
        box = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
        out[box] = to_rgb8(frame.color[box])
    return out


@dataclass
class ViewFrame:
    """One image of a view, ready to encode, and what the stats line shows about it."""

    slot: str               # "a" (the method) or "b" (the split method)
    method: str
    image: np.ndarray | None  # (H, W, 3) uint8, a copy (the render buffers are reused)
    stats: FrameStats       # the method's frame
    reference_ms: float | None = None  # the reference frame (phong or truth), for the error views
    scale: dict | None = None          # {"vmax", "unit", "cmap"} for the error views
    note: str | None = None
    server_ms: float | None = None     # the request's render, colouring and encoding, all its frames

    @property
    def render_ms(self) -> float:
        return self.stats.seconds.total * 1e3


class FrameSource:
    """Frames of one scene for view requests; `render(request)` is safe to call from any thread."""

    def __init__(self, scene, *, threads: int | None = None, mesh=None):
        self.renderer = Renderer(scene, threads=threads, mesh=mesh)
        self.scene = self.renderer.scene
        sm = self.scene.mesh
        self.mesh_name = mesh.name if mesh is not None else sm.primitive or (sm.path.name if sm.path else "")
        cam = self.scene.camera
        self.distance = float(np.linalg.norm(np.subtract(cam.eye, cam.target)))
        self._buffers: OrderedDict[tuple[int, int], dict[str, Frame]] = OrderedDict()
        self._lock = threading.Lock()
        #: the one thread the server renders (and encodes) in
        self.executor = ThreadPoolExecutor(1, thread_name_prefix="shadelab-render")

    def close(self) -> None:
        self.executor.shutdown(wait=False, cancel_futures=True)
        self.renderer.close()

    @property
    def references(self) -> list[str]:
        """The references the error views may use: phong, and truth where the scene is a sphere or torus."""
        from ..analytic import ANALYTIC

        return [REFERENCE] + (["truth"] if self.scene.mesh.primitive in ANALYTIC else [])

    def references_check(self, reference: str) -> None:
        """RequestError naming why the scene cannot have `reference` (truth on a mesh that is no primitive)."""
        from ..errors import SceneError
        from ..analytic import analytic_surface
        from .request import RequestError

        try:
            analytic_surface(self.scene)
        except SceneError as exc:
            raise RequestError("reference", str(exc).removeprefix("reference truth: ")) from None

    @property
    def far(self) -> float:
        return self.scene.camera.far

    def info(self) -> dict:
        """The scene's own view, as the page starts from it."""
        sc = self.scene
        return {"width": sc.image.width, "height": sc.image.height, "distance": self.distance,
                "far": sc.camera.far, "triangles": int(self.renderer.mesh.faces.shape[0]),
                "mesh": self.mesh_name}

    def scene_for(self, req: ViewRequest):
        """The server's scene with the request's camera (orbited from the scene's own) and size."""
        cam = self.scene.camera
        sc = self.scene
        if req.azimuth or req.elevation or req.distance is not None:
            eye, up = orbit_over_pole(cam.eye, cam.target, req.azimuth, req.elevation, up=cam.up)
            if req.distance is not None:
                target = np.asarray(cam.target, np.float64)
                eye = target + (eye - target) * (req.distance / self.distance)
            sc = sc.with_camera(eye=eye, up=up)
        if req.width is not None or req.height is not None:
            sc = sc.with_image_size(req.width, req.height)
        return sc

    def render(self, req: ViewRequest) -> list[ViewFrame]:
        """The request's frames: one per method (two in split mode), in the request's view."""
        sc = self.scene_for(req)
        with self._lock:
            buffers = self._buffers_for(sc.image.width, sc.image.height)
            ref = None
            if req.view != "shaded":
                if req.reference not in self.references:
                    self.references_check(req.reference)
                ref = buffers["reference"] = self.renderer.render(req.reference, scene=sc,
                                                                  out=buffers.get("reference"))
            frames = []
            for slot, spec in zip("ab", req.methods):
                if ref is not None and str(spec) == req.reference:
                    frame = ref
                else:
                    # the shaded view shows the image alone: no normal buffer is written for it
                    outputs = ("color", "depth") if req.view == "shaded" else None
                    frame = buffers["frame"] = self.renderer.render(spec, scene=sc, out=buffers.get("frame"),
                                                                    outputs=outputs)
                frames.append(self._view(slot, frame, ref, req))
        return frames

    def frame(self, req: ViewRequest) -> Frame:
        """The request's first method as a Frame of its own (not drawn into the reused buffers)."""
        sc = self.scene_for(req)
        with self._lock:
            return self.renderer.render(req.method, scene=sc)

    def _buffers_for(self, w: int, h: int) -> dict[str, Frame]:
        key = (w, h)
        if key in self._buffers:
            self._buffers.move_to_end(key)
        else:
            self._buffers[key] = {}
            while len(self._buffers) > KEEP_SIZES:
                self._buffers.popitem(last=False)
        return self._buffers[key]

    def _view(self, slot: str, frame: Frame, ref: Frame | None, req: ViewRequest) -> ViewFrame:
        out = ViewFrame(slot=slot, method=frame.method, stats=frame.stats,
                        image=rgb8_covered(frame, self.scene.image.background) if ref is None else None)
        if ref is None:
            return out
        out.reference_ms = ref.stats.seconds.total * 1e3
        if req.view == "error":
            values = level_map(frame, ref).astype(np.float32)
            values[~(frame.mask | ref.mask)] = np.nan
        else:
            values = angle_map_deg(frame, ref)
            if values is None:
                values = np.full(frame.mask.shape, np.nan, np.float32)
                out.note = f"{frame.method} interpolates no normals: no angle error to show"
        vmax = req.scale
        if vmax is None:
            finite = values[np.isfinite(values)]
            vmax = max(float(finite.max()) if finite.size else 0.0, AUTO_MIN_SCALE[req.view])
        out.image = colorize(values, vmax, CMAPS[req.view])
        out.scale = {"vmax": vmax, "unit": UNITS[req.view], "cmap": CMAPS[req.view], "auto": req.scale is None}
        return out
