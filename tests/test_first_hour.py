"""A newcomer's first hour (issue 20, items 3 and 7-10): a mesh file where a scene goes, meshes that other
loaders read, a frame with nothing in it, wrong types in the public API; and the camera orbit (item 4).
Each case runs the real `shadelab` command in a subprocess or the public API."""
from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import warnings

import numpy as np
import pytest
from PIL import Image

import shadelab
from shadelab.renderer import FRAMED_NOTE

from conftest import mesh_path, one_line_error

TET_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


def run_cli(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "shadelab", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)




def ply(nv: int, nf: int, verts: int, faces: int, binary: bool = False) -> str:
    """An ASCII PLY whose header declares nv vertices and nf faces, holding `verts` and `faces` of them."""
    v = [f"{x} {y} {z}" for x, y, z in [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (0, 0, 1), (1, 0, 1),
                                        (0, 1, 1), (1, 1, 1), (2, 0, 0), (0, 2, 0)]][:verts]
    f = [f"3 {a} {b} {c}" for a, b, c in [(0, 1, 2), (1, 3, 2), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4),
                                          (2, 3, 6), (3, 7, 6), (0, 8, 9), (1, 8, 3)]][:faces]
    head = ("ply\nformat ascii 1.0\n"
            f"element vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n"
            + (f"element face {nf}\nproperty list uchar int vertex_indices\n" if nf is not None else "")
            + "end_header\n")
    return head + "".join(x + "\n" for x in v + f)


# ------------------------------------------------------------------ item 3: a mesh file instead of a scene


@pytest.fixture(scope="module")
def tet(tmp_path_factory):
    p = tmp_path_factory.mktemp("tet") / "tet.obj"
    p.write_text(TET_OBJ)
    return p


def test_render_frames_a_mesh_file_and_says_so(tet, tmp_path):
    out = tmp_path / "tet.png"
    r = run_cli("render", tet, "--width", 40, "--height", 30, "-o", out)
    assert r.returncode == 0, r.stderr
    assert f"tet.obj: {FRAMED_NOTE}" in r.stdout and "4 triangles" in r.stdout, r.stdout
    img = np.asarray(Image.open(out))
    assert img.shape == (30, 40, 3)
    # the framing is the sweep's: the same image as the framed scene rendered through the API
    from shadelab.scene import Scene
    from shadelab.scene.framing import framed_scene_dict

    mesh = shadelab.load_mesh(tet)
    want = shadelab.render(Scene.from_dict(framed_scene_dict(str(tet.resolve()), 40, 30, mesh.bounds())))
    assert np.array_equal(img, want.rgb8())
    assert 0.05 < want.mask.mean() < 0.9  # in view, not filling the frame
    # a scene file still reads as one; JSON named .obj is a mesh file by its extension
    assert shadelab.render(tet).stats.pixels_shaded > 0  # the API frames it too


def test_compare_and_animate_frame_a_mesh_file(tet, tmp_path):
    r = run_cli("compare", tet, "-m", "gouraud,phong", "--width", 32, "--height", 32, "--no-ops",
                "-o", tmp_path / "cmp")
    assert r.returncode == 0, r.stderr
    assert FRAMED_NOTE in r.stdout.strip().splitlines()[-1], r.stdout
    assert (tmp_path / "cmp" / "gouraud.png").is_file()
    r = run_cli("animate", tet, "-m", "gouraud,phong", "--frames", 2, "--width", 32, "--height", 32,
                "-o", tmp_path / "a.gif")
    assert r.returncode == 0, r.stderr
    assert FRAMED_NOTE in r.stdout.strip().splitlines()[-1], r.stdout
    assert (tmp_path / "a.gif").is_file()


def test_view_frames_a_mesh_file(tet):
    proc = subprocess.Popen([sys.executable, "-m", "shadelab", "view", tet, "--port", "0", "--no-browser"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    assert re.search(r"at http://127\.0\.0\.1:\d+/", line) and FRAMED_NOTE in line, line + err
    assert "Traceback" not in err, err


def test_a_broken_mesh_file_given_as_scene_is_one_line(tmp_path):
    bad = tmp_path / "bad.ply"
    bad.write_text(ply(10, 10, 10, 2))
    one_line_error(run_cli("render", bad, "-o", tmp_path / "x.png"), "bad.ply", "ends early")
    with pytest.raises(shadelab.SceneError, match="a mesh file, not a scene file"):
        shadelab.load_scene(bad)


# ------------------------------------------------------------------ item 7: truncated ASCII PLY


@pytest.mark.parametrize("verts,faces,found", [
    (10, 2, "the file holds 10 vertices and 2 faces"),
    (4, 0, "the file holds 4 vertices and 0 faces"),
])
def test_a_truncated_ascii_ply_is_refused_naming_declared_and_found(tmp_path, verts, faces, found):
    p = tmp_path / "short.ply"
    p.write_text(ply(10, 10, verts, faces))
    with pytest.raises(shadelab.MeshError) as e:
        shadelab.load_mesh(p)
    assert "the file ends early: its header declares 10 vertices and 10 faces" in str(e.value)
    assert found in str(e.value) and "short.ply" in str(e.value)
    one_line_error(run_cli("render", p, "-o", tmp_path / "x.png"), "ends early", found)
    whole = tmp_path / "whole.ply"
    whole.write_text(ply(10, 10, 10, 10))
    assert shadelab.load_mesh(whole).faces.shape == (10, 3)  # the complete file loads


# ------------------------------------------------------------------ item 9: what other loaders read


def test_normal_indices_without_vn_lines_are_ignored_with_one_warning(tmp_path):
    p = tmp_path / "nvn.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1//1 2//2 4//4\nf 1//1 4//4 3//3\n")
    with pytest.warns(shadelab.MeshWarning, match="no `vn` lines: the normal indices were ignored"):
        m = shadelab.load_mesh(p)
    assert m.faces.shape == (2, 3) and m.stats["normals_source"] == "smooth"
    bad = tmp_path / "badvn.obj"  # a file that has normals but names one out of range is still refused
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//5\n")
    with pytest.raises(shadelab.MeshError, match="normal index 5 is out of range"):
        shadelab.load_mesh(bad)
    r = run_cli("render", p, "--width", 16, "--height", 16, "-o", tmp_path / "x.png")
    assert r.returncode == 0, r.stderr
    warns = [ln for ln in r.stderr.splitlines() if ln.startswith("shadelab: warning:")]
    assert len(warns) == 1 and "nvn.obj" in warns[0] and "normal indices were ignored" in warns[0], r.stderr


def test_a_face_line_of_two_vertices_is_skipped_with_one_warning(tmp_path):
    p = tmp_path / "short.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4\nf 1 4\nf 1 4 3\n")
    with pytest.warns(shadelab.MeshWarning, match=r"skipped 1 face line with fewer than 3 vertices \(line 6\)"):
        m = shadelab.load_mesh(p)
    assert m.faces.shape == (2, 3)
    only = tmp_path / "only.obj"  # nothing but short face lines: no triangles at all
    only.write_text("v 0 0 0\nv 1 0 0\nf 1 2\n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(shadelab.MeshError, match="no triangles"):
            shadelab.load_mesh(only)


def test_a_points_only_ply_says_it_holds_points(tmp_path):
    p = tmp_path / "cloud.ply"
    p.write_text(ply(5, None, 5, 0))
    with pytest.raises(shadelab.MeshError, match="the file holds 5 points and no faces"):
        shadelab.load_mesh(p)
    one_line_error(run_cli("render", p, "-o", tmp_path / "x.png"), "cloud.ply", "holds 5 points and no faces")


# ------------------------------------------------------------------ item 8: nothing visible


def _behind(d):
    return {"version": 1, "mesh": {"primitive": "sphere", "subdivisions": 1},
            "camera": {"eye": [0, 0, 3], "target": [0, 0, 6]}, "image": {"width": 24, "height": 16}, **d}


def test_nothing_visible_warns_once_on_the_cli_and_in_the_api(tmp_path):
    with pytest.warns(shadelab.SceneWarning, match="nothing is visible, 0 pixels shaded"):
        f = shadelab.render(_behind({}))
    assert f.stats.pixels_shaded == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        shadelab.render(_behind({"camera": {"eye": [0, 0, 3], "target": [0, 0, 0]}}))  # in view: no warning
    scene = tmp_path / "behind.json"
    scene.write_text(json.dumps(_behind({})))
    for args in (["render", scene, "-o", tmp_path / "x.png"],
                 ["render", scene, "-o", tmp_path / "x.png", "--repeat", 2]):  # once, however many frames
        r = run_cli(*args)
        assert r.returncode == 0, r.stderr
        warns = [ln for ln in r.stderr.splitlines() if "warning" in ln]
        assert warns == ["shadelab: warning: camera: nothing is visible, 0 pixels shaded: the mesh lies behind "
                         "the camera, outside its field of view or beyond camera.near / camera.far"], r.stderr
    side = tmp_path / "aside.json"  # in front of the camera but outside the field of view
    side.write_text(json.dumps(_behind({"camera": {"eye": [0, 0, 3], "target": [30, 0, 3.5]}})))
    r = run_cli("render", side, "-o", tmp_path / "y.png")
    assert r.returncode == 0 and "nothing is visible" in r.stderr, r.stderr


# ------------------------------------------------------------------ item 10: wrong types in the public API


@pytest.mark.parametrize("call,error,needle", [
    (lambda: shadelab.render(123), shadelab.SceneError, "scene: must be a Scene"),
    (lambda: shadelab.Renderer(1.5), shadelab.SceneError, "scene: must be a Scene"),
    (lambda: shadelab.render(None, mesh=1), shadelab.MeshError, "mesh: must be a shadelab Mesh"),
    (lambda: shadelab.render(None, 123), shadelab.MethodSpecError, "method: expected a spec string"),
    (lambda: shadelab.load_scene(123), shadelab.SceneError, "path: must be a str or os.PathLike"),
    (lambda: shadelab.load_scene(None), shadelab.SceneError, "path: must be a str or os.PathLike"),
    (lambda: shadelab.load_mesh(123), shadelab.MeshError, "mesh: must be a path to a mesh file"),
    (lambda: shadelab.mesh.load_mesh_file(b"x.obj"), shadelab.MeshError, "path: must be a str"),
    (lambda: shadelab.compare(1, 2), shadelab.ShadelabError, "compare: frame must be a Frame"),
    (lambda: shadelab.compare_methods(123), shadelab.SceneError, "scene: must be a Scene"),
    (lambda: shadelab.compare_methods(None, 5), shadelab.MethodSpecError, "methods: must be a method list"),
    (lambda: shadelab.animate(123), shadelab.SceneError, "scene: must be a Scene"),
    (lambda: shadelab.animate(None, 5), shadelab.MethodSpecError, "methods: must be a method list"),
])
def test_a_wrong_type_is_an_error_naming_the_argument(call, error, needle):
    with pytest.raises(error) as e:
        call()
    assert needle in str(e.value) and isinstance(e.value, ValueError)


def test_compare_names_the_reference_when_it_is_the_wrong_type():
    f = shadelab.render({"version": 1, "mesh": {"primitive": "sphere", "subdivisions": 1},
                         "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]}, "image": {"width": 8, "height": 8}})
    with pytest.raises(shadelab.ShadelabError, match=r"compare: reference must be a Frame \(.*\), got int"):
        shadelab.compare(f, 42)
    # a method name is a reference too, rendered for the frame's scene: without the scene, one line says so
    with pytest.raises(shadelab.ShadelabError, match=r"compare: reference 'phong' is a method: give scene="):
        shadelab.compare(f, "phong")


# ------------------------------------------------------------------ item 4: the camera orbit


def test_camera_motion_turns_about_the_mesh_centre():
    """examples/spot.json aims the camera above and beside the cow's centre and turns the cow 150°: orbiting
    camera.target swung the cow towards the frame's edge (22 silhouette pixels on the border of a 64² frame
    at a half turn). About the bounding-box centre, the centre stays where frame 0 shows it."""
    mesh_path("spot/spot_triangulated.obj")
    from pathlib import Path

    from shadelab.animation.motion import orbit_centre, scene_at
    from shadelab.camera import look_at

    sc = shadelab.load_scene(Path(__file__).resolve().parents[1] / "examples" / "spot.json").with_image_size(64, 64)
    mesh = shadelab.load_mesh(sc.mesh)
    centre = orbit_centre(sc, mesh)
    assert not np.allclose(centre, sc.camera.target, atol=0.05)  # the case that matters: the target is off it

    def in_camera(s, point):
        return (look_at(s.camera.eye, s.camera.target, s.camera.up) @ np.append(point, 1.0))[:3]

    def border(s):
        m = shadelab.render(s, "phong", mesh=mesh).mask
        return int(m[0].sum() + m[-1].sum() + m[:, 0].sum() + m[:, -1].sum())

    angles = range(0, 360, 45)
    for a in angles:
        turned = scene_at(sc, "camera", float(a), centre)
        assert in_camera(turned, centre) == pytest.approx(in_camera(sc, centre), abs=1e-9), a
    old = max(border(scene_at(sc, "camera", float(a))) for a in angles)  # about camera.target
    new = max(border(scene_at(sc, "camera", float(a), centre)) for a in angles)
    assert new * 2 < old, (new, old)
    # the command turns about the centre: its frames are those of scene_at(..., centre)
    anim = shadelab.animate(sc, "phong", frames=4, motion="camera", mesh=mesh)
    want = shadelab.render(scene_at(sc, "camera", 90.0, centre), "phong", mesh=mesh).rgb8()
    assert np.array_equal(anim.frames["phong"][1], want)
