"""End-to-end rendering: geometry, clipping, interpolation modes, lighting and threads."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import shadelab
from shadelab.scene import Scene


def scene(mesh, **over):
    d = {"version": 1, "mesh": mesh, "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]},
         "image": {"width": 128, "height": 128}}
    d.update(over)
    return Scene.from_dict(d)


def write_obj(path, verts, faces, normals=None):
    lines = [f"v {x} {y} {z}" for x, y, z in verts]
    if normals is not None:
        lines += [f"vn {x} {y} {z}" for x, y, z in normals]
        lines += ["f " + " ".join(f"{i + 1}//{i + 1}" for i in f) for f in faces]
    else:
        lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_sphere_covers_pi_r_squared():
    s = scene({"primitive": "sphere", "subdivisions": 5}, image={"width": 256, "height": 256})
    f = shadelab.render(s)
    # silhouette of a unit sphere seen from distance 3: half-angle asin(1/3)
    r = 128 * math.tan(math.asin(1 / 3)) / math.tan(math.radians(22.5))
    assert abs(f.mask.sum() / (math.pi * r * r) - 1) < 0.01
    assert f.stats.pixels_shaded == f.mask.sum()
    n = f.normal[f.mask]
    assert np.allclose(np.linalg.norm(n, axis=1), 1, atol=1e-5)
    assert (f.depth[~f.mask] == 1).all() and (f.depth[f.mask] < 1).all()


def test_depth_order_of_overlapping_quads(tmp_path):
    # near quad (z=0.5, red side left) overlaps a far quad (z=-0.5): the near one wins where both cover
    v = [(-1, -1, 0.5), (0.3, -1, 0.5), (0.3, 1, 0.5), (-1, 1, 0.5),
         (-0.3, -1, -0.5), (1, -1, -0.5), (1, 1, -0.5), (-0.3, 1, -0.5)]
    far_first = [(4, 5, 6), (4, 6, 7), (0, 1, 2), (0, 2, 3)]
    s = scene({"path": write_obj(tmp_path / "q.obj", v, far_first)}, lights=[], ambient=[1, 1, 1],
              material={"color": [1, 1, 1], "ka": 1.0})
    f = shadelab.render(s, "flat")
    near_depth = f.depth[64, 50]
    assert f.mask[64, 50] and f.mask[64, 100] and f.depth[64, 100] > near_depth + 0.001  # right: far quad only
    # where both overlap (the middle columns), the near quad's depth is kept whatever the order
    mid = f.depth[64, 62]
    assert abs(mid - near_depth) < 1e-4


def test_perspective_and_affine_agree_screen_parallel_and_differ_slanted(tmp_path):
    quad = [(0, 1, 2), (0, 2, 3)]
    normals = [(0, 0, 1), (0.9, 0, 0.436), (0.9, 0, 0.436), (0, 0, 1)]  # a strong gradient in x
    flat = write_obj(tmp_path / "flat.obj", [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], quad, normals)
    slant = write_obj(tmp_path / "slant.obj", [(-1, -1, 1), (1, -1, -1.5), (1, 1, -1.5), (-1, 1, 1)], quad, normals)
    for method in ("phong", "gouraud"):
        a = shadelab.render(scene({"path": flat}, interpolation="perspective"), method).rgb8().astype(int)
        b = shadelab.render(scene({"path": flat}, interpolation="affine"), method).rgb8().astype(int)
        assert np.abs(a - b).max() <= 1
        a = shadelab.render(scene({"path": slant}, interpolation="perspective"), method).rgb8().astype(int)
        b = shadelab.render(scene({"path": slant}, interpolation="affine"), method).rgb8().astype(int)
        assert np.abs(a - b).max() >= 5


def test_lighting_matches_hand_computed_values(tmp_path):
    # screen-parallel square facing +z, directional light, infinite viewer: N, L, V, H constant
    path = write_obj(tmp_path / "sq.obj", [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [(0, 1, 2), (0, 2, 3)])
    L = np.array([0.0, 0.6, 0.8])
    s = scene({"path": path}, viewer="infinite", ambient=[0.5, 0.5, 0.5],
              lights=[{"type": "directional", "direction": list(-L), "color": [1.0, 0.9, 0.8]}],
              material={"color": [0.8, 0.4, 0.2], "ka": 0.2, "kd": 0.6, "ks": 0.4, "shininess": 8})
    f = shadelab.render(s)
    N, V = np.array([0, 0, 1.0]), np.array([0, 0, 1.0])
    H = (L + V) / np.linalg.norm(L + V)
    color, lc = np.array([0.8, 0.4, 0.2]), np.array([1.0, 0.9, 0.8])
    want = 0.2 * 0.5 * color + lc * (0.6 * color * (N @ L) + 0.4 * (N @ H) ** 8)
    assert np.allclose(f.color[64, 64], want, atol=1e-5)
    g = shadelab.render(s, "gouraud")
    assert np.allclose(g.color[64, 64], want, atol=1e-5)
    # shininess 0: the specular term is ks wherever N.L > 0
    s0 = scene({"path": path}, viewer="infinite", lights=[{"type": "directional", "direction": [0, 0, -1]}],
               material={"color": [0, 0, 0], "ka": 0, "kd": 0, "ks": 0.25, "shininess": 0})
    assert np.allclose(shadelab.render(s0).color[64, 64], 0.25, atol=1e-6)
    # light from behind: N.L < 0 gives no diffuse and no specular
    sb = scene({"path": path}, viewer="infinite", lights=[{"type": "directional", "direction": [0, 0, 1]}],
               material={"color": [1, 1, 1], "ka": 0, "kd": 1, "ks": 1, "shininess": 0})
    assert np.allclose(shadelab.render(sb).color[64, 64], 0.0)



def test_flat_lights_each_face_at_its_centroid(tmp_path):
    # two tilted triangles, point light and local viewer: each face's pixels carry Blinn-Phong evaluated at
    # the face centroid with the face normal (float64 reference here), clamped
    verts = [(-1.0, -1.0, 0.0), (1.0, -1.0, 0.3), (0.0, 1.0, -0.2), (1.2, 1.0, 0.4)]
    faces = [(0, 1, 2), (1, 3, 2)]
    path = write_obj(tmp_path / "t.obj", verts, faces)
    light = np.array([0.5, 1.5, 2.0])
    s = scene({"path": path}, viewer="local", ambient=[0.2, 0.2, 0.2],
              lights=[{"type": "point", "position": list(light), "color": [1.0, 0.9, 0.7]}],
              material={"color": [0.6, 0.5, 0.9], "ka": 0.3, "kd": 0.6, "ks": 0.5, "shininess": 16})
    f = shadelab.render(s, "flat")
    P = np.array(verts)
    color, lc, eye = np.array([0.6, 0.5, 0.9]), np.array([1.0, 0.9, 0.7]), np.array([0.0, 0.0, 3.0])
    want = []
    for a, b, c in faces:
        cen = (P[a] + P[b] + P[c]) / 3
        n = np.cross(P[b] - P[a], P[c] - P[a])
        n /= np.linalg.norm(n)
        L = (light - cen) / np.linalg.norm(light - cen)
        V = (eye - cen) / np.linalg.norm(eye - cen)
        H = (L + V) / np.linalg.norm(L + V)
        ndl = n @ L
        spec = 0.5 * max(n @ H, 0) ** 16 if ndl > 0 else 0.0
        want.append(np.clip(0.3 * 0.2 * color + lc * (0.6 * color * max(ndl, 0) + spec), 0, 1))
    got = {tuple(np.round(c, 5)) for c in f.color[f.mask]}
    assert len(got) == 2
    for w in want:
        assert min(np.abs(np.array(g) - w).max() for g in got) < 2e-5

def test_gouraud_clamps_at_vertices(tmp_path):
    # a strip lit at x=-1 far above 1 and black at x=+1: gouraud interpolates the CLAMPED vertex colours
    verts = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]
    normals = [(0, 0, 1), (0, 0, -1), (0, 0, -1), (0, 0, 1)]
    path = write_obj(tmp_path / "g.obj", verts, [(0, 1, 2), (0, 2, 3)], normals)
    s = scene({"path": path}, viewer="infinite", interpolation="affine",
              lights=[{"type": "directional", "direction": [0, 0, -1], "color": [4, 4, 4]}],
              material={"color": [1, 1, 1], "ka": 0, "kd": 1, "ks": 0})
    f = shadelab.render(s, "gouraud")
    row = f.color[64, :, 0]
    xs = np.nonzero(f.mask[64])[0]
    mid = xs[len(xs) // 2]
    # unclamped interpolation would give 4 * 0.5 = 2 -> 1 at the middle; clamped gives 0.5
    assert abs(row[mid] - 0.5) < 0.03
    assert row[xs[0]] > 0.95 and row[xs[-1]] < 0.05


def test_mesh_crossing_the_near_plane_renders_without_wraparound(tmp_path):
    # a ground plane that extends behind the camera: below the horizon covered, above not
    big = 200.0
    path = write_obj(tmp_path / "ground.obj", [(-big, -1, -big), (big, -1, -big), (big, -1, big), (-big, -1, big)],
                     [(0, 2, 1), (0, 3, 2)])
    s = scene({"path": path}, camera={"eye": [0, 0, 0], "target": [0, 0, -1], "near": 0.1, "far": 1000})
    f = shadelab.render(s)
    assert f.mask[70:].all(), "rows below the horizon must be covered"
    assert not f.mask[:60].any(), "nothing above the horizon (no wrap-around from behind the camera)"
    assert np.isfinite(f.color).all()


#: Renders one set of scenes and methods with 1, 2 and 3 threads in a process of its own, NUMBA_NUM_THREADS=3
#: (so 3 threads on a 2-core machine: oversubscribed, the thread that holds a band may be descheduled), and
#: prints SHA-256s of colour, depth and normals per scene, method and thread count.
THREADS_PROBE = r"""
import hashlib, json, sys
import numpy as np
import shadelab
from shadelab.scene import Scene, default_scene_dict
d = default_scene_dict()
scenes = {"teapot": {**d, "image": {"width": 160, "height": 120}},
          "near-cut": {**d, "camera": {**d["camera"], "eye": [0.2, 0.3, 1.1], "near": 0.9},
                       "image": {"width": 131, "height": 97}},
          "affine-flat": {**d, "interpolation": "affine", "normals": "flat", "image": {"width": 64, "height": 200}},
          "sphere": {**d, "mesh": {"primitive": "sphere"}, "image": {"width": 211, "height": 33}}}
out = {}
for name, sd in scenes.items():
    s = Scene.from_dict(sd)
    for m in sys.argv[1].split(";"):
        for t in (1, 2, 3):
            f = shadelab.render(s, m, threads=t)
            h = hashlib.sha256(f.color.tobytes() + f.depth.tobytes() + f.normal.tobytes()).hexdigest()
            out[f"{name}|{m}|{t}"] = [h, f.stats.threads, int(f.stats.pixels_shaded)]
print(json.dumps(out))
"""


def test_image_does_not_depend_on_thread_count():
    """1, 2 and 3 threads give the same bits (colour, depth, normals) on four scenes and four methods; 3
    threads run oversubscribed on a 2-core machine. Needs no second core: the thread count is asked of a
    process started with NUMBA_NUM_THREADS=3."""
    import os

    methods = ("phong", "gouraud", "phong-scalar", "binary:k=2,tail=exact")
    r = subprocess.run([sys.executable, "-c", THREADS_PROBE, ";".join(methods)], capture_output=True, text=True,
                       timeout=900, env={**os.environ, "NUMBA_NUM_THREADS": "3"})
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads(r.stdout.strip().splitlines()[-1])
    assert len(got) == 4 * len(methods) * 3
    for key, (h, threads, px) in got.items():
        name, m, t = key.split("|")
        assert threads == int(t), key
        assert px > 0, key
        assert h == got[f"{name}|{m}|1"][0], f"{name}, {m}: {t} threads differ from 1"


def test_frame_api_and_stats(tmp_path):
    f = shadelab.render(None, "phong")
    assert f.color.shape == (512, 512, 3) and f.color.dtype == np.float32
    assert f.depth.shape == (512, 512) and f.mask.dtype == bool
    assert f.rgb8().dtype == np.uint8
    st = f.stats
    assert st.backend == "software" and st.method == "phong" and (st.width, st.height) == (512, 512)
    assert 0 < st.triangles_drawn < st.triangles and st.pixels_shaded == int(f.mask.sum()) and st.threads >= 1
    s = st.seconds
    assert s.load > 0 and s.setup > 0 and s.raster_shade > 0 and s.total >= s.load + s.setup + s.raster_shade
    out = f.save(tmp_path / "x.png")
    from PIL import Image
    im = Image.open(out)
    assert im.mode == "RGB" and im.size == (512, 512)
    assert f._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"
    # the default scene shows a highlight
    assert f.rgb8()[f.mask].max() > 240


def test_background_uses_float32_rounding():
    s = scene({"primitive": "sphere"}, image={"width": 8, "height": 8, "background": [0.3, 0.3, 0.3]},
              camera={"eye": [0, 0, 50], "target": [0, 0, 0]})
    assert (shadelab.render(s).rgb8()[0, 0] == 77).all()


def test_shared_meshes_render(shared_meshes):
    from shadelab.mesh import bounds, load_mesh_file

    files = sorted(p for p in shared_meshes.rglob("*") if p.suffix in (".obj", ".ply"))
    assert files
    for path in files:
        m = load_mesh_file(path)
        lo, hi = bounds(m)
        c, r = (lo + hi) / 2, float(np.linalg.norm(hi - lo)) / 2
        s = Scene.from_dict({"version": 1, "mesh": {"path": str(path)}, "image": {"width": 96, "height": 96},
                             "camera": {"eye": list(c + [0, 0, 2.6 * r]), "target": list(c),
                                        "near": r * 0.05, "far": r * 10}})
        f = shadelab.render(s, mesh=m)
        assert f.mask.sum() > 200, path.name
        assert np.isfinite(f.color).all()


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "shadelab.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_cli_render_default_and_stats(tmp_path):
    r = run_cli("render", "-o", str(tmp_path / "t.png"), "--width", "96", "--height", "64", "--repeat", "2",
                "--stats-json", str(tmp_path / "s.json"), "--threads", "1")
    assert r.returncode == 0, r.stderr
    assert "96x64" in r.stdout and (tmp_path / "t.png").exists()
    st = json.loads((tmp_path / "s.json").read_text())
    assert st["threads"] == 1 and st["backend"] == "software" and st["pixels_shaded"] > 100
    rep = st["repeat"]
    assert rep["frames"] == 2 and len(rep["frame_seconds"]) == 2 and rep["frames_per_second"] > 0


@pytest.mark.parametrize("args,needle", [
    (["render", "nope.json"], "nope.json"),
    (["render", "--method", "bogus"], "bogus"),
    (["render", "--method", "phong:k=3"], "k"),
    (["render", "--width", "0"], "image.width"),
    (["render", "--threads", "99"], "threads"),
    (["render", "BAD"], "camera.fov_y_deg"),
    (["render", "MISSINGMESH"], "mesh.path"),
])
def test_cli_bad_input_exits_2_with_one_line(tmp_path, args, needle):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"version": 1, "mesh": {"primitive": "sphere"},
                               "camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "fov_y_deg": 0}}))
    missing = tmp_path / "missing.json"
    missing.write_text(json.dumps({"version": 1, "mesh": {"path": "gone.obj"},
                                   "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]}}))
    args = [str(bad) if a == "BAD" else str(missing) if a == "MISSINGMESH" else a for a in args]
    r = run_cli(*args, "-o", str(tmp_path / "o.png"), cwd=tmp_path)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert needle in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_cli_methods_and_scene_default():
    r = run_cli("methods", "--json")
    names = [m["name"] for m in json.loads(r.stdout)]
    assert {"flat", "gouraud", "phong", "phong-scalar"} <= set(names)
    r = run_cli("scene", "--default")
    d = json.loads(r.stdout)
    assert Scene.from_dict(d) == shadelab.scene.default_scene()


def test_many_partly_hidden_spans_in_one_row(tmp_path):
    # twelve wide triangles whose planes are tangent to z = 0.05 x^2, so along every row each one is the
    # nearest on its own stretch: a row holds twelve partly hidden spans, more than the span pass's scratch
    # holds at once. Each pixel must get the colour of the triangle nearest there, found by rendering
    # each triangle alone.
    tris = []
    for xi in np.linspace(-5.0, 5.0, 12):
        z = lambda x: 0.05 * xi * xi + 0.1 * xi * (x - xi)  # noqa: E731
        tris.append([(-6.0, -3.0, z(-6.0)), (6.0, -3.0, z(6.0)), (0.0, 6.0, z(0.0))])
    base = dict(viewer="infinite", image={"width": 64, "height": 24},
                lights=[{"type": "directional", "direction": [0.3, -0.4, -1.0]}],
                material={"color": [0.9, 0.6, 0.3], "ka": 0.1, "kd": 0.7, "ks": 0.4, "shininess": 8},
                camera={"eye": [0, 0, 12], "target": [0, 0, 0], "fov_y_deg": 40})

    def write(name, ids):  # the triangles `ids`, each with a normal of its own
        verts = [v for i in ids for v in tris[i]]
        normals = [(0.3 * i - 1.6, 0.2, 1.0) for i in ids for _ in range(3)]
        return write_obj(tmp_path / name, verts, [(3 * k, 3 * k + 1, 3 * k + 2) for k in range(len(ids))], normals)

    for method in ("phong", "binary:k=2", "gouraud"):
        full = shadelab.render(scene({"path": write("all.obj", range(len(tris)))}, **base), method)
        best = np.full(full.depth.shape, 2.0, np.float32)
        want = np.zeros_like(full.color)
        runs = np.zeros(full.depth.shape, int)
        for i in range(len(tris)):
            one = shadelab.render(scene({"path": write(f"t{i}.obj", [i])}, **base), method)
            nearer = one.mask & (one.depth < best)
            best[nearer] = one.depth[nearer]
            want[nearer] = one.color[nearer]
            runs += one.mask
        covered = best < 2.0
        assert runs.max() >= 10  # many overlapping spans per pixel row
        assert np.array_equal(covered, full.mask)
        assert np.allclose(full.color[covered], want[covered], atol=1e-6), method


def test_compile_notice_before_a_method_is_compiled(tmp_path):
    """`shadelab render` says, before it starts, when the method's kernels are not compiled for this version
    (here: its marker removed, as after an interrupted first compile), and says nothing once they are."""
    from shadelab import compiling

    shadelab.render(shadelab.default_scene().with_image_size(16, 16), "flat")  # compiled and marked
    marker = compiling._marker("flat")
    assert marker.is_file() and compiling.compiled("flat")
    marker.unlink()
    args = ("render", "-m", "flat", "--width", "24", "--height", "24", "-o", str(tmp_path / "a.png"))
    r = run_cli(*args)
    assert r.returncode == 0, r.stderr
    assert "compiling the kernels for flat" in r.stderr and "including the kernels' compilation" in r.stdout
    assert marker.is_file()
    r = run_cli(*args)
    assert r.returncode == 0 and "compiling the kernels" not in r.stderr and "compilation" not in r.stdout


def test_drawing_into_a_reused_frame_equals_a_fresh_frame():
    """`out=` redraws only the rows' extents that this frame or the last one covered: after any sequence of
    views, methods and backgrounds, every array equals a frame rendered into new buffers."""
    base = shadelab.default_scene().with_image_size(96, 80)
    views = [base, base.with_camera(eye=[0.12, 0.4, 6.0]),            # far away: coverage shrinks
             base.with_camera(eye=[0.12, 0.3, 1.6]),                   # close: grows past the last extent
             base.with_changes(image={"width": 96, "height": 80, "background": [0.3, 0.1, 0.2]}),
             base.with_camera(eye=[40.0, 0.0, 0.0]), base]              # the teapot out of sight
    with shadelab.Renderer(base) as r:
        frame = None
        for sc in views:
            for method in ("phong", "gouraud", "binary:k=2"):
                frame = r.render(method, scene=sc, out=frame)
                fresh = r.render(method, scene=sc)
                for name in ("color", "normal", "depth", "mask"):
                    assert np.array_equal(getattr(frame, name), getattr(fresh, name)), (name, method)
                assert frame.stats.triangles_drawn == fresh.stats.triangles_drawn > 0 or not fresh.mask.any()
