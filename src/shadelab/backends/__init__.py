"""Backends by name: `software` (shadelab's own rasterizer) and `opengl` (moderngl + EGL, for checking).

`get_backend(name)` makes one; `BACKENDS` is the one list the CLI's `--backend` and
`shadelab.render(backend=...)` read. The OpenGL backend's module is imported only when it is asked for.
"""
from __future__ import annotations

from ..errors import ShadelabError
from .base import Backend

#: name -> (module, class, one-line description)
BACKENDS: dict[str, tuple[str, str, str]] = {
    "software": ("shadelab.backends.software", "SoftwareBackend",
                 "shadelab's numba scanline rasterizer: every span method"),
    "opengl": ("shadelab.backends.opengl", "OpenGLBackend",
               "OpenGL 3.3 through EGL (moderngl; Mesa llvmpipe without a GPU): phong and gouraud, for checking"),
}


def backend_class(name: str):
    import importlib

    if name not in BACKENDS:
        raise ShadelabError(f"backend: must be one of {', '.join(BACKENDS)}, got {name!r}")
    module, cls, _ = BACKENDS[name]
    return getattr(importlib.import_module(module), cls)


def get_backend(name: str = "software", threads: int | None = None) -> Backend:
    """A new backend of that name (ShadelabError with the reason when it cannot run here)."""
    return backend_class(name)(threads=threads)


__all__ = ["BACKENDS", "Backend", "backend_class", "get_backend"]
