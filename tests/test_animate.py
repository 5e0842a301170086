"""`shadelab animate` and `shadelab.animate`: motions, the temporal error, the tiled frames, the files."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import shadelab
from shadelab.animation.motion import frame_angles, scene_at
from shadelab.animation.strip import ERROR_VMAX, StripLayout
from shadelab.animation.temporal import POP_LEVELS, hist_percentile
from shadelab.errors import ShadelabError
from shadelab.scene import Scene, default_scene, default_scene_dict

SIZE = 96
FRAMES = 12
METHODS = ["gouraud", "phong", "phong-scalar", "binary:k=2", "binary:k=2,tail=exact"]
TEMPORAL_KEYS = ("temporal_mean", "temporal_p99", "temporal_max", "pops", "temporal_pixels", "max_levels_per_frame",
                 "pops_per_frame")


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "shadelab", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=600)


def low_poly_sphere(size=SIZE) -> Scene:
    """A 320-triangle sphere with a tight highlight: Gouraud's highlight jumps from vertex to vertex."""
    d = default_scene_dict()
    d.update(mesh={"primitive": "sphere", "subdivisions": 2}, transform={},
             camera={"eye": [0, 0, 3.2], "target": [0, 0, 0], "fov_y_deg": 40},
             lights=[{"type": "point", "position": [2, 2.5, 4]}],
             material={"color": [0.2, 0.45, 0.8], "ka": 0.1, "kd": 0.7, "ks": 0.8, "shininess": 60})
    return Scene.from_dict(d).with_image_size(size, size)


@pytest.fixture(scope="module")
def teapot():
    """The default teapot under light motion, every frame kept, with error tiles."""
    return shadelab.animate(default_scene().with_image_size(SIZE, SIZE), METHODS, frames=FRAMES, error=True,
                            progress=False)


@pytest.fixture(scope="module")
def sphere():
    return shadelab.animate(low_poly_sphere(), "gouraud,phong,phong-scalar,binary:k=2,binary:k=2,tail=exact",
                            frames=FRAMES, progress=False)


# --------------------------------------------------------------------------- motions


def test_light_motion_moves_only_the_light():
    sc = default_scene()
    for angle in (90.0, 200.0):
        moved = scene_at(sc, "light", angle)
        assert moved.camera == sc.camera and moved.transform == sc.transform
        p0, p1 = (np.array(s.lights[0].position) - np.array(sc.camera.target) for s in (sc, moved))
        axis = np.array(sc.camera.eye) - np.array(sc.camera.target)
        axis /= np.linalg.norm(axis)
        # the light keeps its distance to the target and its angle to the line of sight, and moves
        assert np.linalg.norm(p1) == pytest.approx(np.linalg.norm(p0))
        assert p1 @ axis == pytest.approx(p0 @ axis)
        assert np.linalg.norm(p1 - p0) > 1.0
    assert scene_at(sc, "light", 360.0).lights[0].position == pytest.approx(sc.lights[0].position)


def test_camera_and_object_motions():
    sc = default_scene()
    cam = scene_at(sc, "camera", 90.0)
    assert cam.lights == sc.lights and cam.transform == sc.transform and cam.camera.target == sc.camera.target
    d0 = np.array(sc.camera.eye) - sc.camera.target
    d1 = np.array(cam.camera.eye) - cam.camera.target
    assert np.linalg.norm(d1) == pytest.approx(np.linalg.norm(d0)) and d1[1] == pytest.approx(d0[1])
    assert d1[[0, 2]] @ d0[[0, 2]] == pytest.approx(0.0, abs=1e-9)  # a quarter turn about the vertical
    obj = scene_at(sc, "object", 45.0)
    assert obj.camera == sc.camera and obj.lights == sc.lights
    assert obj.transform.rotate_deg[1] == pytest.approx(sc.transform.rotate_deg[1] + 45.0)
    for motion in ("camera", "object"):
        a = shadelab.render(sc.with_image_size(48, 48), "phong")
        b = shadelab.render(scene_at(sc, motion, 60.0).with_image_size(48, 48), "phong")
        assert (a.mask != b.mask).sum() > 20, motion  # the silhouette moves, unlike under light motion


def test_frame_angles():
    assert frame_angles(4, 360.0).tolist() == [0.0, 90.0, 180.0, 270.0]  # a closed loop: no repeated frame
    assert frame_angles(5, 90.0).tolist() == [0.0, 22.5, 45.0, 67.5, 90.0]  # an arc ends at its end
    assert frame_angles(3, -720.0).tolist() == [0.0, -240.0, -480.0]


# --------------------------------------------------------------------------- API and temporal error


def test_api_frames_strip_and_metrics(teapot):
    a = teapot
    assert a.methods == METHODS and a.reference == "phong" and a.n_frames == FRAMES
    for spec in METHODS:
        assert a.frames[spec].shape == (FRAMES, SIZE, SIZE, 3) and a.frames[spec].dtype == np.uint8
        m = a.metrics[spec]
        assert all(k in m for k in TEMPORAL_KEYS)
        assert len(m["max_levels_per_frame"]) == FRAMES and len(m["pops_per_frame"]) == FRAMES - 1
    assert a.strip.shape == (FRAMES, a.size[1], a.size[0], 3) and a.size[0] % 16 == 0 and a.size[1] % 16 == 0
    assert a.metrics["phong"]["temporal_max"] == 0 and a.metrics["phong"]["pops"] == 0
    # the frames are the renderer's, frame by frame; under light motion the silhouette stays put
    sc = default_scene().with_image_size(SIZE, SIZE)
    first, last = (shadelab.render(scene_at(sc, "light", a.angles[i]), "gouraud") for i in (0, -1))
    assert np.array_equal(a.frames["gouraud"][-1], last.rgb8()) and np.array_equal(first.mask, last.mask)
    assert not np.array_equal(first.rgb8(), last.rgb8())
    json.dumps(a.to_json())


def test_temporal_error_against_a_direct_computation(teapot):
    """The streamed histogram gives what numpy gives on all the frames at once."""
    a = teapot
    ref = a.frames["phong"].astype(np.int16)
    covered = shadelab.render(default_scene().with_image_size(SIZE, SIZE), "phong").mask  # in every frame
    for spec in ("gouraud", "binary:k=2"):
        i = a.frames[spec].astype(np.int16)
        d = np.abs(np.diff(i, axis=0) - np.diff(ref, axis=0)).max(axis=-1)  # |D_m - D_ref|, largest channel
        vals = d[:, covered]
        m = a.metrics[spec]
        assert m["temporal_pixels"] == vals.size
        assert m["temporal_mean"] == pytest.approx(vals.mean())
        assert m["temporal_p99"] == pytest.approx(np.percentile(vals, 99))
        assert m["temporal_max"] == vals.max() and m["pops"] == int((vals > POP_LEVELS).sum())
        assert m["pops_per_frame"] == [int((v > POP_LEVELS).sum()) for v in vals]
        spatial = np.abs(i - ref).max(axis=-1).reshape(FRAMES, -1).max(axis=1)
        assert m["max_levels_per_frame"] == spatial.tolist()


def test_hist_percentile_is_numpys():
    rng = np.random.default_rng(3)
    for n in (1, 2, 7, 1000):
        v = rng.integers(0, 40, n)
        h = np.bincount(v, minlength=511)
        for q in (0, 50, 99, 100):
            assert hist_percentile(h, q) == pytest.approx(np.percentile(v, q)), (n, q)


def test_gouraud_crawls_where_phong_glides(sphere):
    m = sphere.metrics
    ps, g = m["phong-scalar"], m["gouraud"]
    assert ps["temporal_max"] <= 1 and ps["pops"] == 0 and ps["temporal_mean"] < 1e-3  # ~0: rounding only
    assert g["temporal_mean"] > 4.0 and g["temporal_p99"] >= 40 and g["pops"] > 5000  # measured 6.5, 75, 10700
    # on the sphere the paper's extended tail already doubles binary's temporal error (0.08 vs 0.045)
    assert m["binary:k=2"]["temporal_mean"] > 1.4 * m["binary:k=2,tail=exact"]["temporal_mean"]


def test_extended_tail_pops_exact_tail_does_not(teapot):
    """The teapot's short spans: tail=extend makes isolated pixels jump (8 pops over 12 frames measured),
    tail=exact none."""
    ext, exact = teapot.metrics["binary:k=2"], teapot.metrics["binary:k=2,tail=exact"]
    assert ext["pops"] >= 4 and exact["pops"] == 0
    assert ext["temporal_max"] > 3 * max(exact["temporal_max"], 1)


def test_camera_motion_reports_no_temporal_error():
    a = shadelab.animate(default_scene().with_image_size(32, 32), "gouraud,phong", frames=3, motion="camera",
                         progress=False, keep_frames=False)
    assert a.metrics["gouraud"]["temporal_mean"] is None and a.metrics["gouraud"]["pops"] is None
    assert len(a.metrics["gouraud"]["max_levels_per_frame"]) == 3
    assert any("light motion" in n for n in a.notes) and a.frames is None and a.strip is None


def test_bad_parameters_raise_one_line():
    sc = default_scene().with_image_size(16, 16)
    for kw, msg in [({"frames": 1}, "frames: must be an integer in 2..10000"), ({"degrees": 0}, "non-zero"),
                    ({"degrees": float("nan")}, "finite"), ({"fps": 0}, "fps: must be > 0"),
                    ({"motion": "spin"}, "motion: must be one of camera, object, light"),
                    ({"methods": "nope"}, "nope"), ({"output": "x.avi"}, "not an animation format")]:
        with pytest.raises(ShadelabError, match=msg):
            shadelab.animate(sc, **{"methods": "phong", **kw})


# --------------------------------------------------------------------------- tiles


def test_tiles_hold_each_method_and_error_tiles_its_error(teapot):
    a = teapot
    lay = StripLayout(a.methods, SIZE, SIZE, reference="phong", error=True)
    assert (lay.width, lay.height) == a.size
    t = FRAMES // 2
    for spec in METHODS:
        x, y = lay.tiles[spec]
        assert np.array_equal(a.strip[t, y:y + SIZE, x:x + SIZE], a.frames[spec][t])
    # the reference's error tile is one colour over the teapot (zero error); gouraud's is not
    inside = shadelab.render(default_scene().with_image_size(SIZE, SIZE), "phong").mask
    for spec, colours in (("phong", 1), ("gouraud", 8)):
        x, y = lay.error_tiles[spec]
        tile = a.strip[t, y:y + SIZE, x:x + SIZE][inside]
        n = len(np.unique(tile, axis=0))
        assert (n == 1) if colours == 1 else (n >= colours), (spec, n)
    x, y = lay.error_tiles["phong"]
    assert tuple(a.strip[t, y:y + SIZE, x:x + SIZE][inside][0]) == tuple(lay.scale.colour(np.zeros((1, 1),
                                                                                                   np.int16))[0, 0])
    assert lay.scale.vmax == ERROR_VMAX


# --------------------------------------------------------------------------- the command and its files


def _decoded(path):
    import imageio.v3 as iio

    plugin = "FFMPEG" if path.suffix == ".mp4" else "pillow"
    return np.stack([f[..., :3] for f in iio.imiter(path, plugin=plugin)])


@pytest.fixture(scope="module")
def cli_files(tmp_path_factory):
    """One small run of the command per format (gouraud and phong, light motion)."""
    d = tmp_path_factory.mktemp("animate")
    out = {}
    for ext in (".mp4", ".webp", ".gif"):
        path = d / f"turn{ext}"
        r = run_cli("animate", "-m", "gouraud,phong", "--frames", 6, "--width", 64, "--height", 48, "-o", path,
                    "--metrics-json", d / f"m{ext}.json")
        assert r.returncode == 0, r.stderr
        out[ext] = (path, r, json.loads((d / f"m{ext}.json").read_text()))
    return out


@pytest.mark.parametrize("ext", [".mp4", ".webp", ".gif"])
def test_every_format_by_extension_reads_back(cli_files, ext):
    path, r, meta = cli_files[ext]
    frames = _decoded(path)
    w, h = meta["tiled_size"]
    assert frames.shape == (6, h, w, 3), frames.shape
    assert path.with_name(f"turn{ext}").is_file() and not list(path.parent.glob(".turn*"))  # no temporary left
    # tiles differ where the methods differ: gouraud's tile against phong's, next to the encoding's own error
    api = shadelab.animate(default_scene().with_image_size(64, 48), "gouraud,phong", frames=6, progress=False)
    lay = StripLayout(["gouraud", "phong"], 64, 48, reference="phong", error=False)
    (gx, gy), (px, py) = lay.tiles["gouraud"], lay.tiles["phong"]
    dec_g = frames[:, gy:gy + 48, gx:gx + 64].astype(int)
    dec_p = frames[:, py:py + 48, px:px + 64].astype(int)
    codec_err = np.abs(dec_p - api.frames["phong"]).mean()
    methods_diff = np.abs(dec_g - dec_p).max(axis=-1)
    true_diff = np.abs(api.frames["gouraud"].astype(int) - api.frames["phong"]).max(axis=-1)
    assert codec_err < 3.0, codec_err
    assert methods_diff[true_diff > 12].mean() > 8 and methods_diff[true_diff == 0].mean() < 4
    assert "gouraud: max" in r.stdout and "pops" in r.stdout and f"-> {path}" in r.stdout
    assert meta["methods"]["gouraud"]["pops"] > 0 and meta["motion"] == "light"


def test_error_row_and_fps(tmp_path):
    path = tmp_path / "e.webp"
    r = run_cli("animate", "-m", "gouraud,phong", "--frames", 3, "--width", 48, "--height", 48, "--error",
                "--fps", 10, "--motion", "object", "--degrees", 90, "-o", path, "--metrics-json", tmp_path / "m.json")
    assert r.returncode == 0, r.stderr
    meta = json.loads((tmp_path / "m.json").read_text())
    assert meta["error_tiles"] and meta["angles_deg"] == [0.0, 45.0, 90.0] and meta["fps"] == 10
    assert meta["tiled_size"][1] > 2 * 48 and _decoded(path).shape[0] == 3
    from PIL import Image

    im = Image.open(path)
    im.seek(1)
    im.load()
    assert im.info["duration"] == 100  # ms a frame at 10 fps
    assert "temporal error not measured" in r.stderr


@pytest.mark.parametrize("args, msg", [
    (["-o", "x.avi"], "x.avi: extension '.avi' is not an animation format"),
    (["-o", "x"], "no extension is not an animation format"),
    (["--frames", "1"], "--frames: must be an integer in 2..10000, got 1"),
    (["--frames", "10001"], "--frames: must be an integer in 2..10000"),
    (["--degrees", "0"], "--degrees: must be non-zero"),
    (["--degrees", "nan"], "--degrees: must be a finite number"),
    (["--degrees", "1e9"], "--degrees: must be non-zero and within ±3600"),
    (["--fps", "0"], "--fps: must be > 0"),
    (["--motion", "spin"], "--motion: must be one of camera, object, light"),
    (["-m", "binary:k=99"], "binary"),
    (["-o", "missing-folder/x.mp4"], "folder missing-folder does not exist"),
    (["--width", "4000"], "at most 8192 pixels a side"),
])
def test_bad_arguments_exit_2_with_one_line(tmp_path, args, msg):
    r = run_cli("animate", "--width", 16, "--height", 16, "--frames", 2, *args, cwd=tmp_path)
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shadelab: error: ") and msg in lines[0], r.stderr
    assert "Traceback" not in r.stderr and not any(tmp_path.iterdir())


def test_save_renders_again_when_frames_were_not_kept(tmp_path):
    sc = default_scene().with_image_size(32, 32)
    kept = shadelab.animate(sc, "gouraud,phong", frames=4, progress=False)
    lean = shadelab.animate(sc, "gouraud,phong", frames=4, progress=False, keep_frames=False)
    a, b = kept.save(tmp_path / "a.gif"), lean.save(tmp_path / "b.gif")
    assert np.array_equal(_decoded(a), _decoded(b))
    html = kept._repr_html_()
    assert html.count("<video") == 1 and "data:video/mp4;base64," in html and "<script" not in html


def test_camera_motion_notes_once_and_the_mesh_note_stays_on_the_line(tmp_path):
    """`animate --motion camera` printed "temporal error not measured" twice (the loop over the notes reused
    the name of the mesh-file note, so the last line ended with it too) and lost the framed-mesh note."""
    from shadelab.renderer import FRAMED_NOTE

    obj = tmp_path / "tri.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    r = run_cli("animate", obj, "--motion", "camera", "-m", "gouraud,phong", "--frames", 2, "--width", 24,
                "--height", 24, "-o", tmp_path / "a.gif")
    assert r.returncode == 0, r.stderr
    assert (r.stdout + r.stderr).count("temporal error not measured") == 1, (r.stdout, r.stderr)
    assert FRAMED_NOTE in r.stdout.strip().splitlines()[-1], r.stdout
