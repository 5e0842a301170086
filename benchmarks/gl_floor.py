"""The floor for the OpenGL backend: how fast llvmpipe draws the bench scene with the least code, against
the backend, in one run (interleaved), on the quiet machine and with one core busy.

    python benchmarks/gl_floor.py [--scene teapot-fill] [--rounds 9] [--frames 5] [--threads 2]
                                  [--candidates] [--json benchmarks/results/gl_floor.json]

The floor is plain moderngl in a context of its own: one vertex buffer (positions and normals, drawn
as triangles, no index buffer), one program whose fragment shader does the scene's lighting with the
light count, light types and viewer compiled in (SCENE.md's maths: N, V, L and H normalised, Blinn-Phong
with the scene's shininess), an RGBA8 colour renderbuffer and moderngl's depth renderbuffer, and per
frame: clear, one draw, glFinish. It draws the faces in two orders, each its own case: the mesh file's
order (what an independent renderer draws), and sorted front to back by the depth of their centroids in
this view (what a GL programmer does for a costly fragment shader); the floor is the faster of the two
in each round. The backend (`GLRenderer.time_frames(scene, "phong", color_only=True)`: colour RGBA8,
DEPTH_COMPONENT32F, its guard band and its shaders) is timed in its draw order, "view", and, to show the
cause of its old 2x, in the software backend's Z-order ("z") and in file order. Fragments shaded per
covered pixel (GL_SAMPLES_PASSED over the covered pixels) are counted once per draw order.
The backend's readback (its whole `render()` of the image, colour + depth) is timed after the rounds.
`--candidates` adds the floor with one of the backend's differences at a time: its shaders (branches on
uniforms), its guard band (viewport 2^k times the image), an RGBA32F colour target, a DEPTH32F depth.

Busy: the same rounds again with a busy loop pinned to the last core (a separate process, as
benchmarks/busy_core.py makes it). Medians over rounds of the median of `--frames` frames; "/ floor" is
the median over rounds of each case against that round's floor (paired, as `shadelab.bench.runner` pairs
ratios), "fastest" the fastest round of a case against the fastest floor (what a loaded machine blurs least).
"""
from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from busy_core import SPIN
from scenes import bench_scene

VERTEX = """#version 330 core
in vec3 in_pos;
in vec3 in_normal;
uniform mat4 u_mvp;
uniform mat4 u_model;
uniform mat3 u_normal_matrix;
uniform vec2 u_clip_scale;
out vec3 v_world;
out vec3 v_normal;
void main() {
    vec4 clip = u_mvp * vec4(in_pos, 1.0);
    gl_Position = vec4(clip.x * u_clip_scale.x, clip.y * u_clip_scale.y, clip.z, clip.w);
    v_world = (u_model * vec4(in_pos, 1.0)).xyz;
    v_normal = normalize(u_normal_matrix * in_normal);
}
"""


def fragment_source(scene) -> str:
    """The scene's lighting with everything but the numbers compiled in (no branch on a uniform)."""
    lines = ["#version 330 core", "in vec3 v_world;", "in vec3 v_normal;", "out vec4 f_color;",
             "uniform vec3 u_eye;", "uniform vec3 u_view_dir;", "uniform vec3 u_ambient;", "uniform vec3 u_color;",
             "uniform float u_ka;", "uniform float u_kd;", "uniform float u_ks;", "uniform float u_shininess;"]
    n = len(scene.lights)
    if n:
        lines += [f"uniform vec4 u_light[{n}];", f"uniform vec3 u_light_color[{n}];"]
    lines += ["void main() {", "    vec3 N = normalize(v_normal);",
              "    vec3 V = normalize(u_eye - v_world);" if scene.viewer == "local" else "    vec3 V = u_view_dir;",
              "    vec3 c = u_ka * u_ambient * u_color;"]
    for i, li in enumerate(scene.lights):
        L = f"normalize(u_light[{i}].xyz - v_world)" if li.type == "point" else f"u_light[{i}].xyz"
        spec = ("(ndl > 0.0 ? 1.0 : 0.0)" if scene.material.shininess == 0.0 else
                f"(ndl > 0.0 && ndh{i} > 0.0 ? pow(ndh{i}, u_shininess) : 0.0)")
        lines += ["    {", f"    vec3 L = {L};", "    float ndl = dot(N, L);",
                  f"    float ndh{i} = dot(N, normalize(L + V));",
                  f"    c += u_light_color[{i}] * (u_kd * u_color * max(ndl, 0.0) + u_ks * {spec});", "    }"]
    lines += ["    f_color = vec4(c, 1.0);", "}", ""]
    return "\n".join(lines)


class Floor:
    """The least code that draws the scene: own context, one VBO, one program, one draw, glFinish."""

    def __init__(self, ctx, scene, mesh, order: str, shaders=None, guard: bool = False, color: str = "f1",
                 depth32: bool = False):
        import moderngl

        from shadelab.backends.opengl.renderer import scene_uniforms

        self.ctx, self.scene, self.mg = ctx, scene, moderngl
        w, h = self.size = scene.image.width, scene.image.height
        faces = np.asarray(mesh.faces, dtype=np.int64)
        if order == "front-to-back":
            faces = faces[np.argsort(self._view_depth(scene, mesh.positions[faces].mean(axis=1)), kind="stable")]
        tri = np.empty((faces.size, 6), np.float32)
        tri[:, :3], tri[:, 3:] = mesh.positions[faces.reshape(-1)], mesh.normals[faces.reshape(-1)]
        vs, fs = shaders or (VERTEX, fragment_source(scene))
        self.prog = ctx.program(vertex_shader=vs, fragment_shader=fs)
        self.vbo = ctx.buffer(tri.tobytes())
        self.vao = ctx.vertex_array(self.prog, [(self.vbo, "3f 3f", "in_pos", "in_normal")])
        self.color = ctx.renderbuffer((w, h), 4, dtype=color)
        if depth32:   # moderngl makes 24-bit depth buffers; the backend's helper makes DEPTH_COMPONENT32F
            from shadelab.backends.opengl.context import shared_context
            self.depth = shared_context().depth_buffer((w, h))[0]
        else:
            self.depth = ctx.depth_renderbuffer((w, h))
        self.fbo = ctx.framebuffer([self.color], self.depth)
        self.k = (0, 0)
        self.viewport = (0, 0, w, h)
        if guard:     # the backend's guard band: viewport 2^k times the image, clip x, y scaled by 2^-k
            from shadelab.backends.opengl.context import shared_context
            self.k = shared_context().guard(w, h)
            vw, vh = w << self.k[0], h << self.k[1]
            self.viewport = ((w - vw) // 2, (h - vh) // 2, vw, vh)
        for name, value in scene_uniforms(scene, w, h, *self.k).items():
            try:
                u = self.prog[name]
            except KeyError:   # not used by this program
                continue
            if isinstance(value, np.ndarray):
                u.write(value.tobytes())
            else:
                u.value = value

    @staticmethod
    def _view_depth(scene, points):
        from shadelab import camera as cam

        tr, c = scene.transform, scene.camera
        m = cam.look_at(c.eye, c.target, c.up) @ cam.model_matrix(tr.scale, tr.rotate_deg, tr.translate)
        return -(points @ m[:3, :3].T + m[:3, 3])[:, 2]   # distance along the view axis, near first

    def frame(self) -> None:
        bg = self.scene.image.background
        self.fbo.use()
        self.fbo.clear(bg[0], bg[1], bg[2], 1.0, depth=1.0)
        self.ctx.enable(self.mg.DEPTH_TEST)
        self.ctx.viewport = self.viewport
        self.vao.render(self.mg.TRIANGLES)
        self.ctx.finish()


def fragments_per_pixel(ctx, draw, pixels: int) -> float:
    """GL_SAMPLES_PASSED of one draw over the covered pixels: fragments shaded per pixel (early depth test)."""
    q = ctx.query(samples=True)
    with q:
        draw()
    return q.samples / pixels


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="teapot-fill")
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--candidates", action="store_true")
    ap.add_argument("--no-busy", action="store_true")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    if a.rounds < 1 or a.frames < 1:
        print("gl_floor: --rounds and --frames must be at least 1", file=sys.stderr)
        return 2
    if a.json is not None and not a.json.parent.is_dir():
        print(f"gl_floor: --json {a.json}: folder {a.json.parent} does not exist", file=sys.stderr)
        return 2
    os.environ.setdefault("LP_NUM_THREADS", str(a.threads))
    from shadelab.backends.opengl import GLRenderer, available
    from shadelab.backends.opengl.glsl import shader_sources
    from shadelab.bench.machine import machine_info
    from shadelab.bench.runner import Case, Group, measure_group

    ok, why = available()
    if not ok:
        print(f"gl_floor: OpenGL unavailable: {why}", file=sys.stderr)
        return 2
    import moderngl

    bs = bench_scene(a.scene, "gl_floor")
    sc, mesh = bs.scene, bs.mesh
    backend = {o: GLRenderer(mesh, threads=a.threads, order=o) for o in ("view", "z", "file")}
    bctx = backend["view"]._glc.ctx
    fctx = moderngl.create_standalone_context(require=330, backend="egl")   # the floor's own context
    with fctx:
        floors = {"floor: file order": Floor(fctx, sc, mesh, "file"),
                  "floor: front to back": Floor(fctx, sc, mesh, "front-to-back")}
    if a.candidates:   # in the backend's context: its DEPTH32F helper and guard band are made there
        with bctx:
            sl_shaders = shader_sources("phong", sc.interpolation, len(sc.lights), True)
            floors["floor + backend's shaders"] = Floor(bctx, sc, mesh, "front-to-back", shaders=sl_shaders)
            floors["floor + guard band"] = Floor(bctx, sc, mesh, "front-to-back", guard=True)
            floors["floor + RGBA32F colour"] = Floor(bctx, sc, mesh, "front-to-back", color="f4")
            floors["floor + DEPTH32F"] = Floor(bctx, sc, mesh, "front-to-back", depth32=True)

    def floor_case(label, f):
        def run(reps):
            with f.ctx:
                ts = []
                for _ in range(reps * a.frames):
                    t0 = time.perf_counter()
                    f.frame()
                    ts.append(time.perf_counter() - t0)
            return float(np.median(ts)) * reps
        return Case(label, label, run, "ms/frame", 1e3)

    def backend_case(order):
        g = backend[order]

        def run(reps):
            with bctx:
                return float(np.median(g.time_frames(sc, "phong", reps * a.frames, color_only=True))) * reps
        return Case(f"backend: order {order}", f"backend: order {order}", run, "ms/frame", 1e3)

    # fragments shaded per covered pixel, per draw order (the cause of the old 2x)
    with bctx:
        px = backend["view"].render(sc, "phong", outputs=("color", "depth")).stats.pixels_shaded
        shaded = {f"backend: order {o}": fragments_per_pixel(bctx, lambda g=g: g.time_frames(sc, "phong", 0, True), px)
                  for o, g in backend.items()}
    for label, f in floors.items():
        with f.ctx:
            shaded[label] = fragments_per_pixel(f.ctx, f.frame, px)

    cases = [floor_case(k, f) for k, f in floors.items()] + [backend_case(o) for o in backend]
    baselines = ("floor: front to back", "floor: file order")
    results, loads = {}, {}
    conditions = ("quiet",) if a.no_busy else ("quiet", "busy")
    for cond in conditions:
        spin = None
        if cond == "busy":
            spin = subprocess.Popen([sys.executable, "-c", SPIN, str((os.cpu_count() or 1) - 1)])
            time.sleep(0.3)
        try:
            loads[cond] = [os.getloadavg()[0]]
            res = measure_group(Group("gl_floor", f"{bs.name} {bs.size} {cond}", cases, baselines),
                                a.rounds, random.Random(0))
            loads[cond].append(os.getloadavg()[0])
        finally:
            if spin is not None:
                spin.kill()
                spin.wait()
        # the floor of each round: the faster of the two floor orders
        by = {r["label"]: r for r in res}
        floor = [min(x, y) for x, y in zip(by[baselines[0]]["samples"], by[baselines[1]]["samples"])]
        for r in res:
            r["over_floor"] = float(np.median([v / f for v, f in zip(r["samples"], floor)]))
            r["min_over_floor_min"] = r["min"] / min(floor)   # fastest round against the fastest floor
            r["fragments_per_pixel"] = shaded.get(r["label"])
        results[cond] = res
    # readback, which time_frames leaves out: the backend's whole render() of the image (colour + depth)
    with bctx:
        fr = None
        rb = []
        for _ in range(2 + a.frames):
            fr = backend["view"].render(sc, "phong", out=fr, outputs=("color", "depth"))
            rb.append((fr.stats.seconds.raster_shade, fr.stats.seconds.readback, fr.stats.seconds.total))
        rb = np.median(np.array(rb[2:]), axis=0) * 1e3
    readback = {"raster_shade_ms": float(rb[0]), "readback_ms": float(rb[1]), "total_ms": float(rb[2]),
                "load_average": os.getloadavg()[0]}
    for g in backend.values():
        g.release()
    fctx.release()

    print(f"{bs.name} {bs.size} phong colour-only, {backend['view'].device}, LP_NUM_THREADS="
          f"{os.environ['LP_NUM_THREADS']}, {a.rounds} rounds x {a.frames} frames; {px} covered pixels")
    for cond, res in results.items():
        print(f"  {cond} (load average {loads[cond][0]:.2f} at the start, {loads[cond][1]:.2f} at the end"
              f"{', busy loop on core ' + str((os.cpu_count() or 1) - 1) if cond == 'busy' else ''}):")
        for r in res:
            print(f"    {r['label']:28s} {r['median']:7.2f} ms [{r['min']:.2f}-{r['max']:.2f}]  "
                  f"/ floor {r['over_floor']:.2f} (fastest {r['min_over_floor_min']:.2f})   "
                  f"fragments/px {r['fragments_per_pixel']:.3f}")
    print(f"  backend render() of the image (colour + depth read back), median of {a.frames}: draw "
          f"{readback['raster_shade_ms']:.2f} ms, readback {readback['readback_ms']:.2f} ms, total "
          f"{readback['total_ms']:.2f} ms (load average {readback['load_average']:.2f})")
    if a.json:
        a.json.write_text(json.dumps({"machine": machine_info(), "scene": bs.name, "size": bs.size,
                                      "backend_render_image": readback,
                                      "covered_pixels": px, "device": backend["view"].device,
                                      "lp_num_threads": os.environ["LP_NUM_THREADS"], "rounds": a.rounds,
                                      "frames": a.frames, "load_average": loads, "results": results},
                                     indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
