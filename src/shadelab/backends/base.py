"""The backend contract: what every renderer behind `shadelab.render` provides.

A backend is an object that draws scenes into `Frame`s. It is made once for a mesh (so the mesh is
uploaded or put in draw order once) and asked for as many frames as wanted:

    backend.methods                -> the span-method names it can draw
    backend.render(scene, spec, mesh, threads, out=None, outputs=None) -> Frame   (stats: a FrameStats)
    backend.close()

`out` is a Frame this backend returned before, of the same size: its arrays are written in place (no new
buffers, no first-touch page faults), and it is returned. `outputs` (`frame.check_outputs`): what the
caller uses of the frame; a backend may leave the rest unwritten (the normal buffer zeros, and for the
OpenGL backend without "depth", depth and mask unread). Backends are registered by name in
`shadelab.backends.BACKENDS`, which the CLI and `shadelab.render(..., backend=...)` both use.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

from ..frame import Frame


@runtime_checkable
class Backend(Protocol):
    name: str

    @property
    def methods(self) -> tuple[str, ...]: ...

    def render(self, scene, spec, mesh, threads: int | None = None, out: Frame | None = None,
               outputs=None) -> Frame: ...

    def close(self) -> None: ...
