"""OpenGL 3.3 core cross-check renderer (moderngl, headless EGL; Mesa llvmpipe on machines without a GPU).

It draws a scene by the conventions of SCENE.md, so the software renderer can be compared with it:

- model M = T·Rz·Ry·Rx·S, normals by the inverse transpose of M and normalized in the vertex shader,
  view = gluLookAt, projection = gluPerspective(fov, W/H, near, far): `shadelab.camera`;
- Blinn-Phong of SCENE.md with any number of point and directional lights, a safe normalize
  (a zero vector stays zero) and shininess 0 giving ks where N·L > 0;
- `phong`: world P and N are interpolated and lit per fragment; `gouraud`: lit per vertex in the
  vertex shader, clamped there to [0, 1], colour interpolated; `interpolation` perspective ->
  `smooth` varyings, affine -> `noperspective`;
- float32 colour (RGBA32F) and depth (DEPTH_COMPONENT32F), depth test LESS, cleared to 1.0,
  no culling; colour is clamped on readback and made 8-bit by `shadelab.frame.to_rgb8`.

Row order. Clip-space y is negated in the vertex shader, so GL's window y equals the image
y_w = (1 - y_ndc)·H/2 of SCENE.md, and GL row 0 (the first row glReadPixels returns) is image row 0:
rows are read back in order, never flipped. GL's tie rule, applied to these window coordinates,
is then the top-left rule in image terms (tests/test_gl.py checks exact pixel-centre ties).

Guard band. llvmpipe clips triangles at the viewport sides (x, y = ±w); a clipped triangle's new
vertices are rounded, which moves its edges inside the image by a little and changes which
pixel centres lying exactly on them are covered. So the viewport is made 2^kx·W by 2^ky·H
(as large as GL_MAX_VIEWPORT_DIMS allows), centred on the W x H framebuffer, and clip x, y are
scaled by 2^-kx, 2^-ky in the vertex shader. Power-of-two scaling is exact in floating point
and the viewport's translate stays W/2, H/2, so every window coordinate is bit-identical to a
plain W x H viewport, while only triangles reaching beyond the 2^k-times larger area are clipped
at the sides. The viewport origin (W - 2^kx·W)/2 is a half-integer for an odd W, so it is set
with glViewportIndexedf (GL 4.1 / ARB_viewport_array, which llvmpipe has) through ctypes; without
it an odd side gets no guard band (k = 0). Pixels outside the framebuffer are discarded, so no
crop is needed.

moderngl is imported only inside functions: importing shadelab never needs it.

Threads: llvmpipe's rasterizer thread count is read from LP_NUM_THREADS once, when Mesa creates its
screen for the process's first context (measured: later contexts in the same process keep it).
`threads=` exports LP_NUM_THREADS before that first context (this includes `available()`'s probe,
whose context is kept and reused); once a context exists, a different `threads=` only warns
(RuntimeWarning) and has no effect. To compare thread counts, use one process per count, or set
LP_NUM_THREADS in the environment. stats["threads"] reports the count in effect (None: llvmpipe's
default, one thread per CPU; also None for a non-llvmpipe driver).
"""
from __future__ import annotations

import ctypes
import ctypes.util
import math
import os
import threading
import time
import warnings
from typing import Any

import numpy as np

from ..errors import MethodSpecError, ShadelabError
from ..frame import Frame, to_rgb8
from ..mesh.order import draw_mesh

#: The methods this backend draws.
GL_METHODS = ("phong", "gouraud")
#: Most lights a scene may have here (two vec4-sized uniforms per light; llvmpipe allows 16384 floats).
MAX_LIGHTS = 1024

INSTALL_HINT = ("OpenGL backend unavailable: pip install 'shadelab[gl]' and install Mesa EGL "
                "(Debian: apt-get install libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri)")

_GL_RENDERBUFFER = 0x8D41
_GL_DEPTH_COMPONENT32F = 0x8CAC
_GL_RENDERBUFFER_INTERNAL_FORMAT = 0x8D44
_GL_RENDERBUFFER_DEPTH_SIZE = 0x8D54

_lock = threading.RLock()
_available: tuple[bool, str] | None = None
_contexts: dict[int, "_GLContext"] = {}   # per OS thread (a GL context is current on one thread)
_UNSET: Any = object()
_process_threads: Any = _UNSET             # LP_NUM_THREADS when the process's first context was made


# --------------------------------------------------------------------------- GLSL

_COMMON = """
vec3 safe_normalize(vec3 v) {
    float d = dot(v, v);
    return d > 0.0 ? v / sqrt(d) : vec3(0.0);
}

uniform vec3 u_eye;          // local viewer: V = normalize(eye - P)
uniform vec3 u_view_dir;     // infinite viewer: V = -forward (unit)
uniform int u_local_viewer;
uniform vec3 u_ambient;   // ambient (RGB)
uniform vec3 u_color;
uniform float u_ka;
uniform float u_kd;
uniform float u_ks;
uniform float u_shininess;
#if NL > 0
uniform vec4 u_light[NL];        // xyz: point position (w = 1) or unit L = -normalize(direction) (w = 0)
uniform vec3 u_light_color[NL];
#endif

vec3 shade(vec3 P, vec3 Nin) {
    vec3 N = safe_normalize(Nin);
    vec3 V = u_local_viewer != 0 ? safe_normalize(u_eye - P) : u_view_dir;
    vec3 c = u_ka * u_ambient * u_color;
#if NL > 0
    for (int i = 0; i < NL; ++i) {
        vec4 lv = u_light[i];
        vec3 L = lv.w > 0.5 ? safe_normalize(lv.xyz - P) : lv.xyz;
        float ndl = dot(N, L);
        float spec = 0.0;
        if (ndl > 0.0) {
            if (u_shininess == 0.0) {
                spec = 1.0;                       // pow(x, 0) is undefined in GLSL for x <= 0
            } else {
                float ndh = dot(N, safe_normalize(L + V));
                spec = ndh > 0.0 ? pow(ndh, u_shininess) : 0.0;
            }
        }
        c += u_light_color[i] * (u_kd * u_color * max(ndl, 0.0) + u_ks * spec);
    }
#endif
    return c;
}
"""

_VERTEX = """#version 330 core
#define NL {nl}
{common}
in vec3 in_pos;
in vec3 in_normal;
uniform mat4 u_mvp;          // P·V·M
uniform mat4 u_model;
uniform mat3 u_normal_matrix;
uniform vec2 u_clip_scale;   // (2^-kx, -2^-ky): guard band and row 0 at the top
#ifdef PHONG
{interp} out vec3 v_world;
{interp} out vec3 v_normal;
#else
{interp} out vec3 v_color;
#endif
void main() {
    vec4 clip = u_mvp * vec4(in_pos, 1.0);
    gl_Position = vec4(clip.x * u_clip_scale.x, clip.y * u_clip_scale.y, clip.z, clip.w);
    vec3 P = (u_model * vec4(in_pos, 1.0)).xyz;
    vec3 N = safe_normalize(u_normal_matrix * in_normal);
#ifdef PHONG
    v_world = P;
    v_normal = N;
#else
    v_color = clamp(shade(P, N), 0.0, 1.0);
#endif
}
"""

_FRAGMENT = """#version 330 core
#define NL {nl}
{common}
#ifdef PHONG
{interp} in vec3 v_world;
{interp} in vec3 v_normal;
layout(location = 0) out vec4 f_color;
layout(location = 1) out vec4 f_normal;
void main() {
    f_color = vec4(shade(v_world, v_normal), 1.0);
    f_normal = vec4(safe_normalize(v_normal), 0.0);
}
#else
{interp} in vec3 v_color;
layout(location = 0) out vec4 f_color;
void main() {
    f_color = vec4(v_color, 1.0);
}
#endif
"""


def _sources(method: str, interpolation: str, n_lights: int) -> tuple[str, str]:
    interp = "noperspective" if interpolation == "affine" else "smooth"
    common = _COMMON
    vs, fs = (src.replace("{nl}", str(n_lights)).replace("{common}", common).replace("{interp}", interp)
              for src in (_VERTEX, _FRAGMENT))
    if method == "phong":
        vs = vs.replace("#define NL", "#define PHONG\n#define NL", 1)
        fs = fs.replace("#define NL", "#define PHONG\n#define NL", 1)
    return vs, fs


# --------------------------------------------------------------------------- context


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


class _GLContext:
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


def _context(threads: int | None = None) -> _GLContext:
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


def _new_context() -> _GLContext:
    try:
        c = _GLContext(_process_threads)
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
            c = _GLContext(_process_threads)
            _contexts[threading.get_ident()] = c
            _available = (True, c.renderer)
        except Exception as e:
            _available = (False, f"{INSTALL_HINT}: {type(e).__name__}: {e}".replace("\n", " "))
        return _available


# --------------------------------------------------------------------------- renderer


def _check_method(method: str) -> str:
    if not isinstance(method, str) or method.strip().lower() not in GL_METHODS:
        raise MethodSpecError(f"method {method!r}: the OpenGL backend has only {', '.join(GL_METHODS)}")
    return method.strip().lower()


def _f32(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64).astype(np.float32))


class GLRenderer:
    """A scene uploaded once to a (shared, per-thread) GL context, drawn as often as wanted.

    `render(method)` -> Frame; `time_frames(method, n)` -> n per-frame seconds (clear + draw +
    glFinish, no upload or readback). `threads`: llvmpipe threads (LP_NUM_THREADS), see the module
    doc: only a new context picks it up. Use as a context manager or call `release()` to free the
    GPU buffers (the context itself is shared and stays).
    """

    def __init__(self, scene, mesh=None, threads: int | None = None, normals: bool = True):
        t0 = time.perf_counter()
        from .. import camera as cam

        self.scene = scene
        self.want_normals = bool(normals)
        im = scene.image
        self.width, self.height = int(im.width), int(im.height)
        n_lights = len(scene.lights)
        if n_lights > MAX_LIGHTS:
            raise ShadelabError(f"lights: the OpenGL backend draws at most {MAX_LIGHTS} lights, the scene has {n_lights}")
        self.n_lights = n_lights
        self._glc = _context(threads)
        ctx = self._glc.ctx
        lim = min(self._glc.max_renderbuffer, *self._glc.max_viewport)
        if self.width > lim or self.height > lim:
            raise ShadelabError(f"image: {self.width} x {self.height} is larger than this OpenGL "
                                f"implementation draws ({lim} x {lim} at most)")
        if mesh is None:
            from ..mesh import load_mesh

            mesh = load_mesh(scene.mesh, scene.normals)
        self.mesh = mesh
        drawn = draw_mesh(mesh)  # the software renderer's draw order, so depth ties resolve alike
        pos = drawn.positions
        nrm = drawn.normals
        faces = np.ascontiguousarray(drawn.faces, dtype=np.int32)
        self.triangles = int(faces.shape[0])
        self._objects: list[Any] = []
        self._programs: dict[str, Any] = {}
        self._vaos: dict[str, Any] = {}

        # matrices (float64, cast once), SCENE.md
        tr = scene.transform
        c = scene.camera
        model = cam.model_matrix(tr.scale, tr.rotate_deg, tr.translate)
        view = cam.look_at(c.eye, c.target, c.up)
        proj = cam.perspective(c.fov_y_deg, self.width / self.height, c.near, c.far)
        self._kx, self._ky = self._glc.guard(self.width, self.height)
        self._uniforms = {
            "u_mvp": _f32((proj @ view @ model).T),       # GL reads matrices column-major
            "u_model": _f32(model.T),
            "u_normal_matrix": _f32(cam.normal_matrix(model).T),
            "u_clip_scale": (2.0 ** -self._kx, -(2.0 ** -self._ky)),
            "u_eye": tuple(float(v) for v in c.eye),
            "u_view_dir": tuple(float(v) for v in -cam.forward(c.eye, c.target)),
            "u_local_viewer": 1 if scene.viewer == "local" else 0,
            "u_ambient": tuple(float(v) for v in scene.ambient),
            "u_color": tuple(float(v) for v in scene.material.color),
            "u_ka": float(scene.material.ka),
            "u_kd": float(scene.material.kd),
            "u_ks": float(scene.material.ks),
            "u_shininess": float(scene.material.shininess),
        }
        if n_lights:
            lv = np.zeros((n_lights, 4), dtype=np.float64)
            lc = np.zeros((n_lights, 3), dtype=np.float64)
            for i, li in enumerate(scene.lights):
                if li.type == "point":
                    lv[i, :3], lv[i, 3] = li.position, 1.0
                else:
                    d = np.asarray(li.direction, dtype=np.float64)
                    n = np.linalg.norm(d)
                    lv[i, :3] = -d / n if n > 0 else 0.0
                lc[i] = li.color
            self._uniforms["u_light"] = _f32(lv)
            self._uniforms["u_light_color"] = _f32(lc)

        # buffers: interleaved float32 position + normal, int32 indices
        inter = np.empty((pos.shape[0], 6), dtype=np.float32)
        inter[:, :3], inter[:, 3:] = pos, nrm
        self._vbo = self._keep(ctx.buffer(inter.tobytes()))
        self._ibo = self._keep(ctx.buffer(faces.tobytes()))
        size = (self.width, self.height)
        self._color_rb = self._keep(ctx.renderbuffer(size, 4, dtype="f4"))
        self._normal_rb = self._keep(ctx.renderbuffer(size, 4, dtype="f4")) if self.want_normals else None
        depth, self.depth_bits = self._glc.depth_buffer(size)
        self._depth_rb = self._keep(depth)
        self._fbo = {
            "gouraud": self._keep(ctx.framebuffer([self._color_rb], self._depth_rb)),
            "phong": self._keep(ctx.framebuffer(
                [self._color_rb, self._normal_rb] if self.want_normals else [self._color_rb], self._depth_rb)),
        }
        self._query = self._keep(ctx.query(samples=True))
        self.setup_seconds = time.perf_counter() - t0
        self._first = True

    # ----------------------------------------------------------------- internals

    def _keep(self, obj):
        self._objects.append(obj)
        return obj

    def _vao(self, method: str):
        vao = self._vaos.get(method)
        if vao is None:
            vs, fs = _sources(method, self.scene.interpolation, self.n_lights)
            if method == "phong" and not self.want_normals:
                fs = fs.replace("f_normal = vec4(safe_normalize(v_normal), 0.0);", "")
            try:
                prog = self._keep(self._glc.ctx.program(vertex_shader=vs, fragment_shader=fs))
            except Exception as e:
                raise ShadelabError(f"OpenGL backend: shader for {method!r} failed to build: {e}".replace("\n", " ")) from None
            for name, value in self._uniforms.items():
                try:
                    u = prog[name]
                except KeyError:  # optimized out of this method's shaders
                    continue
                if isinstance(value, np.ndarray):
                    u.write(value.tobytes())
                else:
                    u.value = value
            vao = self._keep(self._glc.ctx.vertex_array(
                prog, [(self._vbo, "3f 3f", "in_pos", "in_normal")], index_buffer=self._ibo, index_element_size=4))
            self._programs[method] = prog
            self._vaos[method] = vao
        return vao

    def _draw(self, method: str, vao, query: bool) -> None:
        ctx = self._glc.ctx
        fbo = self._fbo[method]
        fbo.use()
        bg = self.scene.image.background
        fbo.clear(float(bg[0]), float(bg[1]), float(bg[2]), 1.0, depth=1.0)
        import moderngl

        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        self._glc.set_viewport(self.width, self.height, self._kx, self._ky)
        if query:
            with self._query:
                vao.render(moderngl.TRIANGLES)
        else:
            vao.render(moderngl.TRIANGLES)
        ctx.finish()

    # ----------------------------------------------------------------- public

    def render(self, method: str = "phong") -> Frame:
        method = _check_method(method)
        t0 = time.perf_counter()
        vao = self._vao(method)
        t1 = time.perf_counter()
        self._draw(method, vao, query=True)
        t2 = time.perf_counter()
        w, h = self.width, self.height
        fbo = self._fbo[method]
        rgba = np.frombuffer(fbo.read(components=4, attachment=0, dtype="f4"), dtype=np.float32).reshape(h, w, 4)
        color = np.clip(rgba[..., :3], np.float32(0.0), np.float32(1.0)).astype(np.float32)
        depth = np.frombuffer(fbo.read(components=1, attachment=-1, dtype="f4"), dtype=np.float32).reshape(h, w).copy()
        mask = depth < np.float32(1.0)
        if method == "phong" and self.want_normals:
            nrm = np.frombuffer(fbo.read(components=3, attachment=1, dtype="f4"), dtype=np.float32).reshape(h, w, 3).copy()
            nrm[~mask] = 0.0
        else:
            nrm = np.zeros((h, w, 3), dtype=np.float32)
        t3 = time.perf_counter()
        setup = (t1 - t0) + (self.setup_seconds if self._first else 0.0)
        self._first = False
        stats = {
            "backend": "opengl",
            "gl_renderer": self._glc.renderer,
            "gl_version": self._glc.version,
            "triangles": self.triangles,
            "pixels_shaded": int(self._query.samples),   # fragments that passed the depth test
            "pixels_covered": int(mask.sum()),
            "threads": self._glc.threads,
            "depth_bits": self.depth_bits,
            "guard_band": (1 << self._kx, 1 << self._ky),
            "seconds": {"setup": setup, "raster_shade": t2 - t1, "readback": t3 - t2,
                        "total": setup + (t3 - t1)},
        }
        return Frame(color=color, depth=depth, mask=mask, normal=nrm, method=method, stats=stats)

    def time_frames(self, method: str = "phong", n: int = 10) -> list[float]:
        """Seconds of each of n frames: clear, draw, glFinish (programs built and data uploaded first)."""
        method = _check_method(method)
        vao = self._vao(method)
        self._draw(method, vao, query=False)  # warm-up: shader JIT, first-touch of buffers
        out = []
        for _ in range(int(n)):
            t0 = time.perf_counter()
            self._draw(method, vao, query=False)
            out.append(time.perf_counter() - t0)
        return out

    def release(self) -> None:
        for obj in reversed(self._objects):
            try:
                obj.release()
            except Exception:  # pragma: no cover
                pass
        self._objects.clear()
        self._vaos.clear()
        self._programs.clear()

    def __enter__(self) -> GLRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def render_gl(scene, method: str = "phong", mesh=None, threads: int | None = None) -> Frame:
    """Draw `scene` with OpenGL (phong or gouraud) and return a Frame like `shadelab.render`'s."""
    method = _check_method(method)
    t0 = time.perf_counter()
    with GLRenderer(scene, mesh=mesh, threads=threads) as r:
        frame = r.render(method)
    frame.stats["seconds"]["total"] = time.perf_counter() - t0
    return frame


# --------------------------------------------------------------------------- comparison


def _rgb8(x) -> np.ndarray:
    if isinstance(x, Frame):
        return x.rgb8()
    a = np.asarray(x)
    if a.dtype == np.uint8:
        return a
    return to_rgb8(a)


def agreement(frame_a, frame_b) -> dict:
    """How closely two images agree in 8-bit: psnr_db (over all channels; inf when identical),
    max_diff (levels), frac_over_2 / frac_over_8 (fraction of pixels whose largest channel
    difference is more than 2 / 8 levels). Frames or (H, W, 3) arrays (uint8, or float in [0, 1])."""
    a, b = _rgb8(frame_a).astype(np.int16), _rgb8(frame_b).astype(np.int16)
    if a.shape != b.shape:
        raise ShadelabError(f"agreement: images differ in size: {a.shape[1]}x{a.shape[0]} vs {b.shape[1]}x{b.shape[0]}")
    d = np.abs(a - b)
    mse = float(np.mean(d.astype(np.float64) ** 2))
    psnr = math.inf if mse == 0.0 else 10.0 * math.log10(255.0 ** 2 / mse)
    per_px = d.max(axis=-1) if d.ndim == 3 else d
    return {
        "psnr_db": psnr,
        "max_diff": int(d.max()) if d.size else 0,
        "frac_over_2": float(np.mean(per_px > 2)) if d.size else 0.0,
        "frac_over_8": float(np.mean(per_px > 8)) if d.size else 0.0,
    }
