"""`GLRenderer`: a mesh uploaded once to the (shared, per-thread) GL context, drawn for any scene.

It draws by the conventions of SCENE.md, so the software renderer can be checked against it:
model M = T·Rz·Ry·Rx·S, normals by the inverse transpose of M and normalized in the vertex shader,
view = gluLookAt, projection = gluPerspective(fov, W/H, near, far) (`shadelab.camera`); float32 colour
(RGBA32F) and depth (DEPTH_COMPONENT32F), depth test LESS, cleared to 1.0, no culling; colour is clamped
on readback and made 8-bit by `shadelab.frame.to_rgb8`.

Row order. Clip-space y is negated in the vertex shader, so GL's window y equals the image
y_w = (1 - y_ndc)·H/2 of SCENE.md, and GL row 0 (the first row glReadPixels returns) is image row 0:
rows are read back in order, never flipped. GL's tie rule, applied to these window coordinates,
is then the top-left rule in image terms (tests/test_gl.py checks exact pixel-centre ties).

Draw order. llvmpipe tests depth before it runs the fragment shader, so a fragment hidden by one drawn
earlier costs only its depth test, while one drawn before the surface that hides it is shaded for nothing.
The software backend's order (`shadelab.mesh.order`: a Z-order curve of face centroids, x, y, z from the
low coordinates up, the top split along z) keeps llvmpipe's vertex work local (the 346K-face armadillo
draws 1.7x faster in it than in file order), but it visits the low-z half of a mesh first whatever the
view: seen from +z, teapot-fill drawn in it shades 3.74 fragments per covered pixel (1.26 in file order)
and takes 2.3x as long (`python benchmarks/gl_floor.py`). So the backend draws that curve with each axis
walked from the viewer's side (`ORDERS`: "view", the default): the same faces and locality, the near half
first at every level of the curve; one index order per octant of the view direction in model space, made
when first needed and kept. Depth ties (two triangles at the same float depth on a pixel: the first drawn
wins, in both backends) could then resolve otherwise than in the software backend's image; measured, not
one pixel moves in the GL match tests' scenes (tests/test_gl.py) nor in the bench scenes.
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np

from ... import camera as cam
from ...errors import MethodSpecError, ShadelabError
from ...frame import Frame, FrameStats, StageSeconds, check_outputs
from ...mesh.order import morton_codes, draw_mesh
from .context import shared_context
from .glsl import shader_sources

#: The methods this backend draws.
GL_METHODS = ("phong", "gouraud")
#: Draw orders (`GLRenderer(order=)`): "view": the software backend's Z-order curve walked from the viewer's
#: side along each axis (see the module docstring); "z": that curve as the software backend draws it;
#: "file": the mesh's own face order.
ORDERS = ("view", "z", "file")
#: The bits of each axis in a 30-bit Z-order code (x at bit 0, y at 1, z at 2 of every triple).
_AXIS_BITS = tuple(0x9249249 << k for k in range(3))
#: Most lights a scene may have here (two vec4-sized uniforms per light; llvmpipe allows 16384 floats).
MAX_LIGHTS = 1024


def check_method(method) -> str:
    """The GL method name for a spec string or MethodSpec; MethodSpecError for one GL does not draw."""
    name = str(method).strip().lower()
    if name not in GL_METHODS:
        raise MethodSpecError(f"method {str(method)!r}: the OpenGL backend has only {', '.join(GL_METHODS)}")
    return name


def _f32(a) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64).astype(np.float32))


def scene_uniforms(scene, width: int, height: int, kx: int, ky: int) -> dict[str, Any]:
    """The shaders' uniform values for `scene` (matrices cast once from float64, SCENE.md)."""
    tr, c, m = scene.transform, scene.camera, scene.material
    model = cam.model_matrix(tr.scale, tr.rotate_deg, tr.translate)
    view = cam.look_at(c.eye, c.target, c.up)
    proj = cam.perspective(c.fov_y_deg, width / height, c.near, c.far)
    u = {
        "u_mvp": _f32((proj @ view @ model).T),       # GL reads matrices column-major
        "u_model": _f32(model.T),
        "u_normal_matrix": _f32(cam.normal_matrix(model).T),
        "u_clip_scale": (2.0 ** -kx, -(2.0 ** -ky)),
        "u_eye": tuple(float(v) for v in c.eye),
        "u_view_dir": tuple(float(v) for v in -cam.forward(c.eye, c.target)),
        "u_local_viewer": 1 if scene.viewer == "local" else 0,
        "u_ambient": tuple(float(v) for v in scene.ambient),
        "u_color": tuple(float(v) for v in m.color),
        "u_ka": float(m.ka), "u_kd": float(m.kd), "u_ks": float(m.ks), "u_shininess": float(m.shininess),
    }
    if scene.lights:
        lv = np.zeros((len(scene.lights), 4), dtype=np.float64)
        lc = np.zeros((len(scene.lights), 3), dtype=np.float64)
        for i, li in enumerate(scene.lights):
            if li.type == "point":
                lv[i, :3], lv[i, 3] = li.position, 1.0
            else:
                d = np.asarray(li.direction, dtype=np.float64)
                lv[i, :3] = -d / np.linalg.norm(d)
            lc[i] = li.color
        u["u_light"] = _f32(lv)
        u["u_light_color"] = _f32(lc)
    return u


#: Colour-only frames are drawn into RGBA8: llvmpipe draws the 1600x1200 teapot faster into it than into
#: RGBA32F (`python benchmarks/gl_targets.py`), and 8 bits is what the image keeps.
COLOR_ONLY_DTYPE = "f1"


class _Targets:
    """The renderbuffers of one size and their framebuffer: colour (RGBA32F) + normal (RGBA32F) + depth for
    a full frame, or colour alone (`color_dtype`, RGBA8 by default) + depth for a colour-only one."""

    def __init__(self, glc, width: int, height: int, color_only: bool = False, color_dtype: str = "f4"):
        ctx = glc.ctx
        size = (width, height)
        self.width, self.height = width, height
        self.color_only, self.color_dtype = color_only, color_dtype
        self.color = ctx.renderbuffer(size, 4, dtype=color_dtype)
        self.normal = None if color_only else ctx.renderbuffer(size, 4, dtype="f4")
        self.depth, self.depth_bits = glc.depth_buffer(size)
        attach = [self.color] if color_only else [self.color, self.normal]
        self.fbo = ctx.framebuffer(attach, self.depth)
        self.kx, self.ky = glc.guard(width, height)

    @property
    def key(self) -> tuple:
        return self.width, self.height, self.color_only, self.color_dtype

    def release(self) -> None:
        for obj in (self.fbo, self.color, self.normal, self.depth):
            if obj is None:
                continue
            try:
                obj.release()
            except Exception:  # pragma: no cover - best effort
                pass


class GLRenderer:
    """One mesh on the GPU (or llvmpipe), drawn with any scene's camera, lights and material.

    `render(scene, method)` -> Frame; `time_frames(scene, method, n)` -> n per-frame seconds (clear +
    draw + glFinish, no upload or readback). `threads`: llvmpipe threads (LP_NUM_THREADS), see
    `context`: only the process's first context picks it up. `release()` frees the GPU objects (the
    context itself is shared and stays); a GLRenderer is also a context manager.
    """

    def __init__(self, mesh, threads: int | None = None, order: str = "view"):
        t0 = time.perf_counter()
        if order not in ORDERS:
            raise ShadelabError(f"order: must be one of {', '.join(ORDERS)}, got {order!r}")
        self._glc = shared_context(threads)
        ctx = self._glc.ctx
        self.mesh, self.order = mesh, order
        drawn = self._drawn = draw_mesh(mesh)  # validated, vertices renumbered along the Z-order curve
        self.triangles = int(drawn.faces.shape[0])
        inter = np.empty((drawn.positions.shape[0], 6), dtype=np.float32)
        inter[:, :3], inter[:, 3:] = drawn.positions, drawn.normals
        self._vbo = ctx.buffer(inter.tobytes())
        self._orders: dict[tuple, bytes] = {}   # face order (int32 index bytes) per octant of the view
        self._codes = None
        lo, hi = drawn.positions.min(axis=0), drawn.positions.max(axis=0)
        self._centre = (lo + hi) / 2.0
        self._octant = (False, False, False) if order == "z" else None
        self._ibo = ctx.buffer(self._faces_for(self._octant) if order != "file" else
                               np.ascontiguousarray(drawn.faces[np.argsort(drawn.face_ids, kind="stable")],
                                                    dtype=np.int32).tobytes())
        self._vaos: dict[tuple, Any] = {}
        self._targets: _Targets | None = None
        self.upload_seconds = time.perf_counter() - t0
        self._pending_setup = self.upload_seconds

    @property
    def device(self) -> str:
        return f"{self._glc.renderer} ({self._glc.version})"

    @property
    def threads(self) -> int | None:
        return self._glc.threads

    @property
    def depth_bits(self) -> int | None:
        """Bits of the depth buffer of the last size drawn (32: DEPTH_COMPONENT32F), None before a render."""
        return None if self._targets is None else self._targets.depth_bits

    # ----------------------------------------------------------------- internals

    def _faces_for(self, octant) -> bytes:
        """Index bytes of the faces along the Z-order curve with the axes `octant` marks walked downwards
        (None: upwards, the software backend's order)."""
        key = octant or (False, False, False)
        got = self._orders.get(key)
        if got is None:
            faces = self._drawn.faces
            if any(key):
                if self._codes is None:
                    self._codes = morton_codes(self._drawn.positions, faces)
                flip = sum(b for b, f in zip(_AXIS_BITS, key) if f)
                faces = faces[np.argsort(self._codes ^ flip, kind="stable")]
            got = self._orders[key] = np.ascontiguousarray(faces, dtype=np.int32).tobytes()
        return got

    def _orient(self, scene) -> None:
        """For order "view": the face order for the octant of the view direction in model space (each axis
        walked from the eye's side of the mesh's centre), written into the index buffer when it changes."""
        if self.order != "view":
            return
        tr = scene.transform
        model = cam.model_matrix(tr.scale, tr.rotate_deg, tr.translate)
        try:
            eye = np.linalg.solve(model, np.append(np.asarray(scene.camera.eye, dtype=np.float64), 1.0))
        except np.linalg.LinAlgError:  # a flattened model: keep the order there is
            return
        d = self._centre - eye[:3] / eye[3]
        octant = tuple(bool(v < 0.0) for v in d)
        if octant != self._octant:
            self._ibo.write(self._faces_for(octant))
            self._octant = octant

    def _check_scene(self, scene) -> None:
        n = len(scene.lights)
        if n > MAX_LIGHTS:
            raise ShadelabError(f"lights: the OpenGL backend draws at most {MAX_LIGHTS} lights, the scene has {n}")
        w, h = scene.image.width, scene.image.height
        lim = min(self._glc.max_renderbuffer, *self._glc.max_viewport)
        if w > lim or h > lim:
            raise ShadelabError(f"image: {w} x {h} is larger than this OpenGL implementation draws "
                                f"({lim} x {lim} at most)")

    def _targets_for(self, w: int, h: int, color_only: bool, color_dtype: str) -> _Targets:
        t = self._targets
        dtype = color_dtype if color_only else "f4"
        if t is None or t.key != (w, h, color_only, dtype):
            if t is not None:
                t.release()
            t = self._targets = _Targets(self._glc, w, h, color_only, dtype)
        return t

    def _vao(self, method: str, interpolation: str, n_lights: int, color_only: bool):
        key = (method, interpolation, n_lights, color_only)
        vao = self._vaos.get(key)
        if vao is None:
            vs, fs = shader_sources(method, interpolation, n_lights, color_only)
            try:
                prog = self._glc.ctx.program(vertex_shader=vs, fragment_shader=fs)
            except Exception as e:
                raise ShadelabError(f"OpenGL backend: shader for {method!r} failed to build: {e}"
                                    .replace("\n", " ")) from None
            vao = self._glc.ctx.vertex_array(prog, [(self._vbo, "3f 3f", "in_pos", "in_normal")],
                                             index_buffer=self._ibo, index_element_size=4)
            self._vaos[key] = vao
        return vao

    def _prepare(self, scene, method: str, color_only: bool = False, color_dtype: str = COLOR_ONLY_DTYPE):
        """Targets of the scene's size and the method's program with the scene's uniforms set."""
        self._check_scene(scene)
        w, h = scene.image.width, scene.image.height
        t = self._targets_for(w, h, color_only, color_dtype)
        self._orient(scene)
        vao = self._vao(method, scene.interpolation, len(scene.lights), color_only)
        prog = vao.program
        for name, value in scene_uniforms(scene, w, h, t.kx, t.ky).items():
            try:
                u = prog[name]
            except KeyError:  # optimized out of this method's shaders
                continue
            if isinstance(value, np.ndarray):
                u.write(value.tobytes())
            else:
                u.value = value
        return t, vao

    def _draw(self, scene, t: _Targets, vao) -> None:
        import moderngl

        ctx = self._glc.ctx
        t.fbo.use()
        bg = scene.image.background
        t.fbo.clear(float(bg[0]), float(bg[1]), float(bg[2]), 1.0, depth=1.0)
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        self._glc.set_viewport(t.width, t.height, t.kx, t.ky)
        vao.render(moderngl.TRIANGLES)
        ctx.finish()

    # ----------------------------------------------------------------- public

    def render(self, scene, method: str = "phong", out: Frame | None = None, outputs=None) -> Frame:
        """One frame. `outputs`: what to draw and read back (a set of "color", "normal", "depth"; None: all).
        Without "normal" the frame is drawn colour-only into RGBA8 (`COLOR_ONLY_DTYPE`) and its normal is
        zeros; without "depth" the depth and coverage are not read back (depth 1.0, mask all False, and
        `pixels_shaded` / `triangles_drawn` None)."""
        method = check_method(method)
        want = check_outputs(outputs)
        color_only = "normal" not in want
        t0 = time.perf_counter()
        t, vao = self._prepare(scene, method, color_only)
        t1 = time.perf_counter()
        self._draw(scene, t, vao)
        t2 = time.perf_counter()
        w, h = t.width, t.height
        if out is not None:
            if out.width != w or out.height != h:
                raise ShadelabError(f"out: the frame is {out.width}x{out.height}, the scene draws {w}x{h}")
            color, nrm, dst_depth, dst_mask = out.color, out.normal, out.depth, out.mask
        else:
            color, nrm = np.empty((h, w, 3), np.float32), np.zeros((h, w, 3), np.float32)
            dst_depth, dst_mask = np.ones((h, w), np.float32), np.zeros((h, w), bool)
        if color_only:
            rgba8 = np.frombuffer(t.fbo.read(components=4, attachment=0, dtype="f1"), np.uint8).reshape(h, w, 4)
            np.multiply(rgba8[..., :3], np.float32(1.0 / 255.0), out=color, dtype=np.float32)
        else:
            rgba = np.frombuffer(t.fbo.read(components=4, attachment=0, dtype="f4"), np.float32).reshape(h, w, 4)
            np.clip(rgba[..., :3], np.float32(0.0), np.float32(1.0), out=color)
        shaded = drawn = None
        if "depth" in want:
            depth = np.frombuffer(t.fbo.read(components=1, attachment=-1, dtype="f4"), np.float32).reshape(h, w)
            dst_depth[...] = depth
            np.less(depth, np.float32(1.0), out=dst_mask)
            shaded = int(np.count_nonzero(dst_mask))
        if not color_only:
            n4 = np.frombuffer(t.fbo.read(components=4, attachment=1, dtype="f4"), np.float32).reshape(h, w, 4)
            nrm[...] = n4[..., :3]
            nrm[~dst_mask] = 0.0
            # primitive index + 1 of each covered pixel, from the two alpha channels (see glsl)
            ids = rgba[..., 3][dst_mask].astype(np.int64) + (n4[..., 3][dst_mask].astype(np.int64) << 16)
            drawn = int(np.unique(ids).size)
        t3 = time.perf_counter()
        setup = (t1 - t0) + self._pending_setup
        self._pending_setup = 0.0
        stats = FrameStats(
            backend="opengl", method=method, width=w, height=h, triangles=self.triangles,
            triangles_drawn=drawn, pixels_shaded=shaded, threads=self.threads,
            degenerate_skipped=int(self.mesh.stats.get("degenerate_skipped", 0)),
            normals_recomputed=int(self.mesh.stats.get("normals_recomputed", 0)), device=self.device,
            seconds=StageSeconds(setup=setup, raster_shade=t2 - t1, readback=t3 - t2, total=setup + (t3 - t1)))
        if out is not None:
            out.method, out.stats = method, stats
            return out
        return Frame(color=color, depth=dst_depth, mask=dst_mask, normal=nrm, method=method, stats=stats)

    def time_frames(self, scene, method: str = "phong", n: int = 10, color_only: bool = False,
                    color_dtype: str = COLOR_ONLY_DTYPE) -> list[float]:
        """Seconds of each of n frames: clear, draw, glFinish (programs built and data uploaded first).
        `color_only`: the colour-only frame (one `color_dtype` attachment + depth), as `render` draws it
        when no normals are asked for."""
        method = check_method(method)
        t, vao = self._prepare(scene, method, color_only, color_dtype)
        self._draw(scene, t, vao)  # warm-up: shader JIT, first-touch of buffers
        out = []
        for _ in range(int(n)):
            t0 = time.perf_counter()
            self._draw(scene, t, vao)
            out.append(time.perf_counter() - t0)
        return out

    def release(self) -> None:
        for vao in self._vaos.values():
            for obj in (vao, vao.program):
                try:
                    obj.release()
                except Exception:  # pragma: no cover
                    pass
        self._vaos.clear()
        if self._targets is not None:
            self._targets.release()
            self._targets = None
        for obj in (self._vbo, self._ibo):
            try:
                obj.release()
            except Exception:  # pragma: no cover
                pass

    def __enter__(self) -> GLRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.release()
