"""The OpenGL backend's context: one headless EGL context per OS thread (moderngl), and its guard band.

Threads: llvmpipe's rasterizer thread count is read from LP_NUM_THREADS once, when Mesa creates its
screen for the process's first context (measured: later contexts in the same process keep it).
`threads=` exports LP_NUM_THREADS before that first context (this includes `available()`'s probe,
whose context is kept and reused); once a context exists, a different `threads=` only warns
(RuntimeWarning) and has no effect. To compare thread counts, use one process per count, or set
LP_NUM_THREADS in the environment.

Guard band. llvmpipe clips triangles at the viewport sides (x, y = ±w); a clipped triangle's new
vertices are rounded, which moves its edges inside the image by a little and changes which
pixel centres lying exactly on them are covered. So the viewport is made 2^kx·W by 2^ky·H
(as large as GL_MAX_VIEWPORT_DIMS allows), centred on the W x H framebuffer, and clip x, y are
scaled by 2^-kx, 2^-ky in the vertex shader. Power-of-two scaling is exact in floating point
and the viewport's translate stays W/2, H/2, so every window coordinate is bit-identical to a
plain W x H viewport, while only triangles reaching beyond the 2^k-times larger area are clipped
at the sides. The viewport origin (W - 2^kx·W)/2 is a half-integer for an odd W, so it is set
with glViewportIndexedf (GL 4.1 / ARB_viewport_array, which llvmpipe has) through ctypes; without
it an odd side gets no guard band (k = 0).

moderngl is imported only inside functions: importing shadelab never needs it.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import math
import os
import threading
import warnings
from typing import Any

from ...errors import ShadelabError

INSTALL_HINT = ("OpenGL backend unavailable: pip install 'shadelab[gl]' and install Mesa EGL "
                "(Debian: apt-get install libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri)")

_GL_RENDERBUFFER = 0x8D41
_GL_DEPTH_COMPONENT32F = 0x8CAC
_GL_RENDERBUFFER_INTERNAL_FORMAT = 0x8D44
_GL_RENDERBUFFER_DEPTH_SIZE = 0x8D54

_lock = threading.RLock()
_available: tuple[bool, str] | None = None
_contexts: dict[int, "GLContext"] = {}   # per OS thread (a GL context is current on one thread)
_UNSET: Any = object()
_process_threads: Any = _UNSET            # LP_NUM_THREADS when the process's first context was made




def _gl_proc(name: str):
    """Address of a GL entry point via eglGetProcAddress (EGL_KHR_get_all_proc_addresses), else None."""
    for lib in ("libEGL.so.1", ctypes.util.find_library("EGL")):
        if not lib:
            continue
        try:
            egl = ctypes.CDLL(lib)
        except OSError:
            continue
        egl.eglGetProcAddress.restype = ctypes.c_void_p
        egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
        addr = egl.eglGetProcAddress(name.encode())
        if addr:
            return addr
    return None


class GLContext:
    """One moderngl EGL context plus the raw GL entry points moderngl does not wrap."""

    def __init__(self, threads: int | None):
        import moderngl

        self.ctx = moderngl.create_standalone_context(require=330, backend="egl")
        info = self.ctx.info
        self.renderer = str(info.get("GL_RENDERER", "?"))
        # LP_NUM_THREADS only means something to llvmpipe
        self.threads: int | None = threads if "llvmpipe" in self.renderer.lower() else None
        self.version = str(info.get("GL_VERSION", "?"))
        self.max_viewport = tuple(int(v) for v in info.get("GL_MAX_VIEWPORT_DIMS", (4096, 4096)))
        self.max_renderbuffer = int(info.get("GL_MAX_RENDERBUFFER_SIZE", min(self.max_viewport)))
        self._viewport_f = None
        self._renderbuffer_storage = None
        self._bind_renderbuffer = None
        self._get_rb_param = None
        # glvnd hands out stubs for any name, so check the driver really has viewport arrays
        has_vp_array = self.ctx.version_code >= 410 or "GL_ARB_viewport_array" in self.ctx.extensions
        vp = _gl_proc("glViewportIndexedf") if has_vp_array else None
        if vp:
            self._viewport_f = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_float, ctypes.c_float,
                                                ctypes.c_float, ctypes.c_float)(vp)
        st, bd, gp = (_gl_proc(n) for n in ("glRenderbufferStorage", "glBindRenderbuffer",
                                            "glGetRenderbufferParameteriv"))
        if st and bd and gp:
            self._renderbuffer_storage = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint,
                                                          ctypes.c_int, ctypes.c_int)(st)
            self._bind_renderbuffer = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint)(bd)
            self._get_rb_param = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_uint,
                                                  ctypes.POINTER(ctypes.c_int))(gp)

    def depth_buffer(self, size: tuple[int, int]):
        """A depth renderbuffer made DEPTH_COMPONENT32F (moderngl only makes 24-bit ones); (rb, bits)."""
        rb = self.ctx.depth_renderbuffer(size)
        if self._renderbuffer_storage is None:
            return rb, 24
        self._bind_renderbuffer(_GL_RENDERBUFFER, rb.glo)
        self._renderbuffer_storage(_GL_RENDERBUFFER, _GL_DEPTH_COMPONENT32F, size[0], size[1])
        fmt, bits = ctypes.c_int(0), ctypes.c_int(0)
        self._get_rb_param(_GL_RENDERBUFFER, _GL_RENDERBUFFER_INTERNAL_FORMAT, ctypes.byref(fmt))
        self._get_rb_param(_GL_RENDERBUFFER, _GL_RENDERBUFFER_DEPTH_SIZE, ctypes.byref(bits))
        self._bind_renderbuffer(_GL_RENDERBUFFER, 0)
        if fmt.value != _GL_DEPTH_COMPONENT32F:
            raise ShadelabError(f"OpenGL backend: could not make a 32-bit float depth buffer "
                                f"(got internal format 0x{fmt.value:x})")
        return rb, int(bits.value)

    def guard(self, width: int, height: int) -> tuple[int, int]:
        """Guard-band exponents (kx, ky): the largest with 2^k·side <= GL_MAX_VIEWPORT_DIMS (and the
        viewport origin representable: an odd side needs glViewportIndexedf)."""
        ks = []
        for side, lim in ((width, self.max_viewport[0]), (height, self.max_viewport[1])):
            k = max(0, int(math.floor(math.log2(lim / side)))) if side <= lim else 0
            while k > 0 and side << k > lim:
                k -= 1
            if side % 2 and self._viewport_f is None:
                k = 0
            ks.append(k)
        return ks[0], ks[1]

    def set_viewport(self, width: int, height: int, kx: int, ky: int) -> None:
        vw, vh = width << kx, height << ky
        ox, oy = (width - vw) / 2.0, (height - vh) / 2.0
        if ox.is_integer() and oy.is_integer():
            self.ctx.viewport = (int(ox), int(oy), vw, vh)
        else:
            self.ctx.viewport = (math.floor(ox), math.floor(oy), vw, vh)  # keep moderngl's record close
            self._viewport_f(0, ox, oy, float(vw), float(vh))

    def release(self) -> None:
        try:
            self.ctx.release()
        except Exception:  # pragma: no cover - best effort at exit
            pass


def _env_threads() -> int | None:
    env = os.environ.get("LP_NUM_THREADS", "").strip()
    return int(env) if env.isdigit() else None


def _set_threads(threads: int | None) -> None:
    """Before the process's first context: export LP_NUM_THREADS. Afterwards: warn if it differs."""
    global _process_threads
    if threads is not None and (isinstance(threads, bool) or int(threads) < 0):
        raise ShadelabError(f"threads: must be an integer >= 0 (0: llvmpipe rasterizes on the calling "
                            f"thread), got {threads!r}")
    if _process_threads is _UNSET:
        if threads is not None:
            os.environ["LP_NUM_THREADS"] = str(int(threads))
        _process_threads = _env_threads()
    elif threads is not None and int(threads) != _process_threads:
        warnings.warn(f"threads={int(threads)} ignored: llvmpipe already started in this process with "
                      f"LP_NUM_THREADS={_process_threads}; the thread count takes effect only in a new process",
                      RuntimeWarning, stacklevel=4)


def shared_context(threads: int | None = None) -> GLContext:
    """The shared context of the calling thread (created on first use, kept for the process)."""
    with _lock:
        _set_threads(threads)
        c = _contexts.get(threading.get_ident())
        if c is None:
            ok, msg = available()
            if not ok:
                raise ShadelabError(msg)
            c = _contexts.get(threading.get_ident())   # available() leaves its probe context here
            if c is None:
                c = _new_context()
        return c


def _new_context() -> GLContext:
    try:
        c = GLContext(_process_threads)
    except ShadelabError:
        raise
    except Exception as e:
        raise ShadelabError(f"{INSTALL_HINT}: {type(e).__name__}: {e}".replace("\n", " ")) from None
    _contexts[threading.get_ident()] = c
    return c


def available() -> tuple[bool, str]:
    """(True, GL_RENDERER) when moderngl can open a headless EGL OpenGL 3.3 context, else
    (False, one line saying what to install, with the original error). Cached per process.

    The probe's context is kept as the calling thread's shared context, so it fixes llvmpipe's thread
    count for the process: pass `threads=` to the first `render_gl`/`GLRenderer` before calling this,
    or set LP_NUM_THREADS in the environment."""
    global _available
    with _lock:
        if _available is not None:
            return _available
        try:
            import moderngl  # noqa: F401
        except Exception as e:
            _available = (False, f"{INSTALL_HINT}: {type(e).__name__}: {e}".replace("\n", " "))
            return _available
        _set_threads(None)
        try:
            c = GLContext(_process_threads)
            _contexts[threading.get_ident()] = c
            _available = (True, c.renderer)
        except Exception as e:
            _available = (False, f"{INSTALL_HINT}: {type(e).__name__}: {e}".replace("\n", " "))
        return _available


