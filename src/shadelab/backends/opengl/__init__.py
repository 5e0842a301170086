"""The OpenGL backend: the same scene drawn by OpenGL 3.3 core through headless EGL (moderngl), to check
the software renderer's images and to compare its speed with Mesa's llvmpipe.

    from shadelab.backends.opengl import available, GLRenderer
    ok, why = available()               # (True, GL_RENDERER) or (False, what to install)

Modules: `glsl` (the shaders), `context` (the EGL context, guard band, llvmpipe threads), `renderer`
(`GLRenderer`: a mesh uploaded once, drawn for any scene). moderngl is imported only when a context is made.
"""
from __future__ import annotations

from ...errors import ShadelabError
from ...frame import Frame
from .context import INSTALL_HINT, available
from .renderer import GL_METHODS, MAX_LIGHTS, GLRenderer, check_method


class OpenGLBackend:
    """The `opengl` backend: keeps one GLRenderer per mesh it has been asked to draw (the last one)."""

    name = "opengl"

    def __init__(self, threads: int | None = None):
        ok, why = available()
        if not ok:
            raise ShadelabError(why)
        self.threads = threads
        self._gl: GLRenderer | None = None

    @property
    def methods(self) -> tuple[str, ...]:
        return GL_METHODS

    def renderer_for(self, mesh) -> GLRenderer:
        if self._gl is None or self._gl.mesh is not mesh:
            self.close()
            self._gl = GLRenderer(mesh, threads=self.threads)
        return self._gl

    def render(self, scene, spec, mesh, threads: int | None = None, out: Frame | None = None,
               outputs=None) -> Frame:
        method = check_method(spec)
        return self.renderer_for(mesh).render(scene, method, out=out, outputs=outputs)

    def close(self) -> None:
        if self._gl is not None:
            self._gl.release()
            self._gl = None


def render_gl(scene, method: str = "phong", mesh=None, threads: int | None = None) -> Frame:
    """Draw `scene` with OpenGL (phong or gouraud) once and return a Frame like `shadelab.render`'s."""
    import time

    from ...mesh import load_mesh

    method = check_method(method)
    t0 = time.perf_counter()
    if mesh is None:
        mesh = load_mesh(scene.mesh, scene.normals)
    t_load = time.perf_counter() - t0
    with GLRenderer(mesh, threads=threads) as r:
        frame = r.render(scene, method)
    frame.stats.seconds.load = t_load
    frame.stats.seconds.total = time.perf_counter() - t0
    return frame


__all__ = ["GL_METHODS", "INSTALL_HINT", "MAX_LIGHTS", "GLRenderer", "OpenGLBackend", "available",
           "check_method", "render_gl"]
