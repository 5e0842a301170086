"""`shadelab.render` and `shadelab.Renderer`: a scene and a method in, a `Frame` out, on any backend.

    frame = shadelab.render("examples/bunny.json", "binary:k=2,tail=exact")

    with shadelab.Renderer("examples/bunny.json") as r:      # the mesh loaded once, buffers reused
        a = r.render("phong")
        b = r.render("gouraud", scene=other_view)          # same mesh, another camera or light
        r.render("phong", out=a)                           # redraws into a's arrays

`render` is a one-frame `Renderer`. The pipeline itself is the backend's (see `shadelab.backends`).
"""
from __future__ import annotations

import os
import time
import warnings
from pathlib import Path

from .errors import MeshError, MethodSpecError, SceneError, SceneWarning, ShadelabError
from .frame import Frame, check_outputs


#: the warning for a frame with nothing in it (one line, the same every time: Python shows it once)
NOTHING_VISIBLE = ("camera: nothing is visible, 0 pixels shaded: the mesh lies behind the camera, outside its "
                   "field of view or beyond camera.near / camera.far")

#: what a command adds to its line when it was given a mesh file instead of a scene
FRAMED_NOTE = "a mesh file, framed automatically: the camera on its bounding box, default light and material"


def is_mesh_path(path) -> bool:
    """Whether `path` (a str or os.PathLike) names a mesh file rather than a scene, by its extension
    (.obj .ply .stl .off .gltf .glb; a scene is JSON, whatever its extension)."""
    from .scene import MESH_EXTENSIONS

    return isinstance(path, (str, os.PathLike)) and Path(path).suffix.lower() in MESH_EXTENSIONS


def framed_mesh(path, width: int | None = None, height: int | None = None, normals: str = "auto"):
    """(Scene, Mesh) for a bare mesh file: the sweep's framing (`scene.framing`: the camera on the mesh's
    bounding box, a light fixed to the camera, the default material), at `width` x `height` (default: the
    default scene's size)."""
    from .mesh import load_mesh_file
    from .scene import Scene, default_scene_dict
    from .scene.framing import framed_scene_dict

    mesh = load_mesh_file(path, normals)
    image = default_scene_dict()["image"]
    w = image["width"] if width is None else width
    h = image["height"] if height is None else height
    d = framed_scene_dict(str(Path(path).expanduser().resolve()), w, h, mesh.bounds())
    return Scene.from_dict(d), mesh


def as_scene(scene):
    """A Scene from a Scene, a dict (version-1 scene), a path to a scene file or to a mesh file (framed by
    `framed_mesh`), or None (the default). Anything else is a SceneError naming the argument."""
    from .scene import Scene, default_scene, load_scene

    if scene is None:
        return default_scene()
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, dict):
        return Scene.from_dict(scene)
    if not isinstance(scene, (str, os.PathLike)):
        raise SceneError(f"scene: must be a Scene, a dict, a path to a scene or mesh file, or None; got "
                         f"{type(scene).__name__} {scene!r:.40}")
    if is_mesh_path(scene):
        return framed_mesh(scene)[0]
    return load_scene(scene)


class Renderer:
    """Renders one mesh as often as wanted: loaded (and put in draw order) once, on one backend.

    scene:   the scene (a Scene, dict, path or None for the default); later calls may pass another scene
             that draws the same mesh (another camera, light, material, transform or image size);
    mesh:    an already loaded `Mesh` (validated) instead of the scene's; the renderer draws the mesh as it
             is when the Renderer is made (edits to its arrays later are not seen);
    threads: threads for every parallel kernel (default all cores; the image does not depend on it);
    backend: "software" or "opengl" (see `shadelab.backends`);
    reuse_visibility: a frame of the last frame's geometry (mesh, transform, camera, image size) in another
             method, light or viewer is only shaded again (the software backend keeps its visibility);
             False makes every frame draw everything (benchmarks of whole frames).
    """

    def __init__(self, scene=None, *, mesh=None, threads: int | None = None, backend: str = "software",
                 reuse_visibility: bool = True):
        from .backends import get_backend
        from .mesh import load_mesh
        from .mesh.order import draw_mesh
        from .mesh.validate import check_mesh

        t0 = time.perf_counter()
        if mesh is None and is_mesh_path(scene):  # a bare mesh file: framed, loaded once
            self.scene, self.mesh = framed_mesh(scene)
        else:
            self.scene = as_scene(scene)
            if mesh is not None and not hasattr(mesh, "positions"):
                raise MeshError(f"mesh: must be a shadelab Mesh (shadelab.load_mesh) or None; got "
                                f"{type(mesh).__name__} {mesh!r:.40}")
            self.mesh = load_mesh(self.scene.mesh, self.scene.normals) if mesh is None else check_mesh(mesh)
        # the mesh in draw order, taken once: the renderer draws this snapshot (edits to the mesh's arrays
        # after this are not seen; make a new Renderer for them)
        self.drawn = draw_mesh(self.mesh)
        self.load_seconds = time.perf_counter() - t0 if mesh is None else 0.0
        self.threads = threads
        self.backend = get_backend(backend, threads=threads)
        if hasattr(self.backend, "reuse_visibility"):
            self.backend.reuse_visibility = bool(reuse_visibility)

    @property
    def methods(self) -> tuple[str, ...]:
        """The span methods this renderer's backend draws."""
        return self.backend.methods

    def render(self, method="phong", *, scene=None, out: Frame | None = None, outputs=None) -> Frame:
        """One frame of `method` (a spec string or MethodSpec) for `scene` (default: the renderer's).

        `out`: a Frame this renderer returned before, of the scene's size, whose arrays are overwritten
        and which is returned (no new buffers: the fastest way to render many frames).
        `outputs`: what the caller uses, some of "color", "normal", "depth" (default: all); without
        "normal" the frame's normal buffer is not written (zeros in a new frame), which saves 12 bytes of
        memory traffic per pixel: the image alone is what `shadelab render`, `animate` and the viewer's
        shaded view ask for."""
        from .spans.registry import parse_method

        spec = parse_method(method)
        if spec.name not in self.backend.methods:
            raise MethodSpecError(f"method {spec}: the {self.backend.name} backend has only "
                                  f"{', '.join(self.backend.methods)}")
        sc = self.scene if scene is None else as_scene(scene)
        if sc.mesh != self.scene.mesh:
            raise ShadelabError("scene: a Renderer draws one mesh; this scene names another "
                                "(make a new Renderer for it)")
        frame = self.backend.render(sc, spec, self.drawn, self.threads, out=out, outputs=check_outputs(outputs))
        if frame.stats.pixels_shaded == 0:
            warnings.warn(SceneWarning(NOTHING_VISIBLE))  # this line for every caller: shown once a process
        if self.load_seconds:
            frame.stats.seconds.load = self.load_seconds
            frame.stats.seconds.total += self.load_seconds
            self.load_seconds = 0.0  # counted once, in the first frame
        return frame

    def close(self) -> None:
        self.backend.close()

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def render(scene=None, method="phong", threads: int | None = None, mesh=None, *, backend: str = "software",
           out: Frame | None = None, outputs=None) -> Frame:
    """Render `scene` (a Scene, a dict, a path to a scene file, or None for the default scene).

    `method` is a spec string such as "binary:k=2,tail=exact"; `threads` defaults to all cores (the
    image does not depend on it); `mesh` may pass an already loaded Mesh to skip loading; `backend`
    "software" (every method) or "opengl" (phong, gouraud); `out` a Frame to draw into (same size);
    `outputs` what to write (see `Renderer.render`; default all).
    """
    with Renderer(scene, mesh=mesh, threads=threads, backend=backend) as r:
        return r.render(method, out=out, outputs=outputs)
