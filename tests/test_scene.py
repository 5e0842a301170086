"""Scene file validation, defaults (SCENE.md), round-trips and the built-in scene."""
from __future__ import annotations

import copy
import json
import math
import re

import numpy as np
import pytest

from shadelab.errors import SceneError
from shadelab.scene import (
    MAX_IMAGE_PIXELS,
    Camera,
    ImageSpec,
    Light,
    Material,
    MeshRef,
    Scene,
    Transform,
    default_scene,
    default_scene_dict,
    load_scene,
)

BASE = {
    "version": 1,
    "mesh": {"primitive": "sphere", "subdivisions": 2},
    "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]},
}


def _set(d: dict, path: str, value) -> None:
    """Set a dotted/indexed key (`lights[0].type`, `camera.eye`) in a nested dict; DELETE removes it."""
    keys: list = []
    for part in path.split("."):
        if "[" in part:
            name, idx = part.rstrip("]").split("[")
            keys += [name, int(idx)]
        else:
            keys.append(part)
    cur = d
    for k in keys[:-1]:
        if isinstance(k, str) and k not in cur:
            cur[k] = {}
        cur = cur[k]
    if value is DELETE:
        del cur[keys[-1]]
    else:
        cur[keys[-1]] = value


class _Delete:
    """The key is removed (a repr of its own, so test ids are the same in every process: pytest-xdist)."""

    def __repr__(self) -> str:
        return "DELETE"


DELETE = _Delete()
NAN, INF = float("nan"), float("inf")
LIGHTS2 = [{"type": "point", "position": [1, 2, 3]}, {"type": "directional", "direction": [0, -1, 0]}]

# (key to set, value, expected start of the message, text the message must contain)
BAD = [
    ("version", DELETE, "version:", "missing"),
    ("version", 2, "version:", "2"),
    ("version", True, "version:", "true"),
    ("version", "1", "version:", '"1"'),
    ("colour", [1, 1, 1], "colour:", "unknown key"),
    ("mesh", DELETE, "mesh:", "missing"),
    ("mesh", "bunny.obj", "mesh:", "bunny.obj"),
    ("mesh", {}, "mesh:", "path"),
    ("mesh", {"path": "a.obj", "primitive": "sphere"}, "mesh:", "not both"),
    ("mesh", {"path": 3}, "mesh.path:", "3"),
    ("mesh", {"path": "nope.obj"}, "mesh.path:", "file not found"),
    ("mesh", {"path": "nope.xyz"}, "mesh.path:", ".xyz"),
    ("mesh", {"path": "x.obj", "scale": 2}, "mesh.scale:", "unknown key"),
    ("mesh", {"primitive": "cone"}, "mesh.primitive:", '"cone"'),
    ("mesh", {"primitive": "sphere", "subdivisions": 8}, "mesh.subdivisions:", "8"),
    ("mesh", {"primitive": "sphere", "subdivisions": -1}, "mesh.subdivisions:", "-1"),
    ("mesh", {"primitive": "sphere", "subdivisions": 2.5}, "mesh.subdivisions:", "2.5"),
    ("mesh", {"primitive": "sphere", "subdivisions": True}, "mesh.subdivisions:", "true"),
    ("mesh", {"primitive": "sphere", "radius": 0}, "mesh.radius:", "0"),
    ("mesh", {"primitive": "sphere", "radius": NAN}, "mesh.radius:", "NaN"),
    ("mesh", {"primitive": "sphere", "segments": 8}, "mesh.segments:", "unknown key"),
    ("mesh", {"primitive": "torus", "major_radius": 0.3, "minor_radius": 0.35}, "mesh.minor_radius:", "0.35"),
    ("mesh", {"primitive": "torus", "minor_radius": -1}, "mesh.minor_radius:", "-1"),
    ("mesh", {"primitive": "torus", "segments": 2}, "mesh.segments:", "2"),
    ("mesh", {"primitive": "torus", "minor_segments": 2}, "mesh.minor_segments:", "2"),
    ("mesh", {"primitive": "teapot", "size": -1}, "mesh.size:", "-1"),
    ("mesh", {"primitive": "teapot", "subdivisions": 1}, "mesh.subdivisions:", "unknown key"),
    ("transform", [1, 2], "transform:", "[1, 2]"),
    ("transform.scale", 0, "transform.scale:", "non-zero"),
    ("transform.scale", [1, 0, 1], "transform.scale[1]:", "non-zero"),
    ("transform.scale", [1, 1], "transform.scale:", "[1, 1]"),
    ("transform.scale", True, "transform.scale:", "true"),
    ("transform.rotate_deg", [0, INF, 0], "transform.rotate_deg[1]:", "Infinity"),
    ("transform.translate", [0, 0, "1"], "transform.translate[2]:", '"1"'),
    ("transform.shear", 1, "transform.shear:", "unknown key"),
    ("normals", "phong", "normals:", '"phong"'),
    ("normals", None, "normals:", "null"),
    ("camera", DELETE, "camera:", "missing"),
    ("camera.eye", DELETE, "camera.eye:", "missing"),
    ("camera.target", DELETE, "camera.target:", "missing"),
    ("camera.eye", [0, 0], "camera.eye:", "[0, 0]"),
    ("camera.eye", [0, 0, 3, 1], "camera.eye:", "[0, 0, 3, 1]"),
    ("camera.eye", [0, NAN, 3], "camera.eye[1]:", "NaN"),
    ("camera.eye", [0, 0, -INF], "camera.eye[2]:", "Infinity"),
    ("camera.eye", [0, False, 3], "camera.eye[1]:", "false"),
    ("camera.target", [0, 0, 3], "camera.target:", "camera.eye"),
    ("camera.up", [0, 0, 1], "camera.up:", "parallel"),
    ("camera.up", [0, 0, -2.5], "camera.up:", "parallel"),
    ("camera.up", [1e-9, 0, 1], "camera.up:", "parallel"),
    ("camera.up", [0, 0, 0], "camera.up:", "non-zero"),
    ("camera.fov_y_deg", 0, "camera.fov_y_deg:", "got 0"),
    ("camera.fov_y_deg", 180, "camera.fov_y_deg:", "180"),
    ("camera.fov_y_deg", -10, "camera.fov_y_deg:", "-10"),
    ("camera.fov_y_deg", NAN, "camera.fov_y_deg:", "NaN"),
    ("camera.fov_y_deg", "45", "camera.fov_y_deg:", '"45"'),
    ("camera.near", 0, "camera.near:", "0"),
    ("camera.near", -1, "camera.near:", "-1"),
    ("camera.far", 0.1, "camera.far:", "0.1"),
    ("camera.far", 0.05, "camera.far:", "0.05"),
    ("camera.far", INF, "camera.far:", "Infinity"),
    ("camera.fovy", 40, "camera.fovy:", "unknown key"),
    ("image", 512, "image:", "512"),
    ("image.width", -3, "image.width:", "-3"),
    ("image.width", 0, "image.width:", "0"),
    ("image.height", 10.5, "image.height:", "10.5"),
    ("image.height", 512.0, "image.height:", "512.0"),
    ("image.width", True, "image.width:", "true"),
    ("image.width", "512", "image.width:", '"512"'),
    ("image.width", 100000, "image:", "100000 x 512"),
    ("image.depth", 1, "image.depth:", "unknown key"),
    ("image.background", [0.1, 0.1], "image.background:", "[0.1, 0.1]"),
    ("image.background", [0.1, 1.5, 0.1], "image.background[1]:", "1.5"),
    ("image.background", [-0.1, 0, 0], "image.background[0]:", "-0.1"),
    ("image.background", [0, 0, NAN], "image.background[2]:", "NaN"),
    ("ambient", [1, 1, -1], "ambient[2]:", "-1"),
    ("ambient", 1, "ambient:", "1"),
    ("lights", {"type": "point"}, "lights:", "list"),
    ("lights", [{"type": "spot", "position": [0, 0, 0]}], "lights[0].type:", '"spot"'),
    ("lights", LIGHTS2[:1] + [{"type": "spot"}], "lights[1].type:", '"spot"'),
    ("lights", [{"position": [0, 0, 0]}], "lights[0].type:", "missing"),
    ("lights", [{"type": "point"}], "lights[0].position:", "missing"),
    ("lights", [{"type": "directional"}], "lights[0].direction:", "missing"),
    ("lights", [{"type": "directional", "direction": [0, 0, 0]}], "lights[0].direction:", "non-zero"),
    ("lights", [{"type": "point", "direction": [0, 0, 1], "position": [0, 0, 0]}], "lights[0].direction:",
     "unknown key"),
    ("lights", [LIGHTS2[0], {"type": "directional", "direction": [0, -1, 0], "color": [1, -1, 1]}],
     "lights[1].color[1]:", "-1"),
    ("lights", [{"type": "point", "position": [0, NAN, 0]}], "lights[0].position[1]:", "NaN"),
    ("lights", [{"type": "point", "position": [0, 0, 0], "intensity": 2}], "lights[0].intensity:", "unknown key"),
    ("lights", [3], "lights[0]:", "3"),
    ("material", [1], "material:", "[1]"),
    ("material.shininess", -1, "material.shininess:", "-1"),
    ("material.shininess", INF, "material.shininess:", "Infinity"),
    ("material.ka", -0.1, "material.ka:", "-0.1"),
    ("material.kd", True, "material.kd:", "true"),
    ("material.ks", None, "material.ks:", "null"),
    ("material.color", [0.5, 0.5], "material.color:", "[0.5, 0.5]"),
    ("material.color", [0.5, -0.5, 0.5], "material.color[1]:", "-0.5"),
    ("material.roughness", 0.5, "material.roughness:", "unknown key"),
    ("viewer", "orthographic", "viewer:", '"orthographic"'),
    ("interpolation", "linear", "interpolation:", '"linear"'),
    ("interpolation", 1, "interpolation:", "1"),
]


@pytest.mark.parametrize("key,value,prefix,needle", BAD, ids=[f"{b[0]}={b[1]!r}"[:60] for b in BAD])
def test_bad_scene_raises_scene_error_naming_key(tmp_path, key, value, prefix, needle):
    d = copy.deepcopy(BASE)
    _set(d, key, value)
    with pytest.raises(SceneError) as ei:
        Scene.from_dict(d, base_dir=tmp_path)
    msg = str(ei.value)
    assert isinstance(ei.value, ValueError)
    assert msg.startswith(prefix), msg
    assert needle in msg, msg
    assert "\n" not in msg


def test_non_dict_scene():
    with pytest.raises(SceneError, match=r"^scene: must be a JSON object"):
        Scene.from_dict([1, 2])


def test_image_size_limit_names_size_and_limit():
    d = copy.deepcopy(BASE)
    d["image"] = {"width": 30000, "height": 30000}  # each side is fine, the product is not
    with pytest.raises(SceneError) as ei:
        Scene.from_dict(d)
    msg = str(ei.value)
    assert msg.startswith("image: 30000 x 30000 pixels") and "GiB" in msg and str(MAX_IMAGE_PIXELS) in msg
    d["image"] = {"width": 16384, "height": 16384}  # exactly the limit: allowed
    assert Scene.from_dict(d).image.width == 16384


def test_defaults_per_scene_md():
    s = Scene.from_dict(BASE)
    assert s.transform == Transform((1.0, 1.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert s.normals == "auto"
    assert s.image == ImageSpec(512, 512, (0.0, 0.0, 0.0))
    assert s.ambient == (0.0, 0.0, 0.0)
    assert s.lights == (Light("point", (0.0, 0.0, 3.0), None, (1.0, 1.0, 1.0)),)  # one light at the eye
    assert s.material == Material((0.8, 0.8, 0.8), 0.1, 0.7, 0.3, 32.0)
    assert s.viewer == "local" and s.interpolation == "perspective"
    assert s.camera == Camera((0.0, 0.0, 3.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 45.0, 0.1, 100.0)
    assert s.mesh == MeshRef(None, "sphere", {"subdivisions": 2, "radius": 1.0})
    for v in (s.camera.eye, s.camera.up, s.transform.scale, s.material.color):
        assert isinstance(v, tuple) and all(type(x) is float for x in v)


def test_explicit_empty_lights_means_none():
    d = dict(BASE, lights=[])
    assert Scene.from_dict(d).lights == ()


def test_primitive_defaults():
    mk = lambda m: Scene.from_dict(dict(BASE, mesh=m)).mesh.params  # noqa: E731
    assert mk({"primitive": "torus"}) == {"major_radius": 1.0, "minor_radius": 0.35, "segments": 48,
                                          "minor_segments": 24}
    assert mk({"primitive": "torus", "segments": 9})["minor_segments"] == 4
    assert mk({"primitive": "torus", "minor_segments": 7})["minor_segments"] == 7
    assert mk({"primitive": "teapot"}) == {"size": 1.0}
    assert mk({"primitive": "sphere"}) == {"subdivisions": 3, "radius": 1.0}


def test_scalar_and_vector_scale():
    d = copy.deepcopy(BASE)
    d["transform"] = {"scale": 2}
    assert Scene.from_dict(d).transform.scale == (2.0, 2.0, 2.0)
    d["transform"] = {"scale": [1, -2, 3]}
    assert Scene.from_dict(d).transform.scale == (1.0, -2.0, 3.0)


def test_full_example_and_round_trip(tmp_path):
    (tmp_path / "m").mkdir()
    mesh_file = tmp_path / "m" / "tri.obj"
    mesh_file.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    d = {
        "version": 1,
        "mesh": {"path": "m/tri.obj"},
        "transform": {"scale": 1.0, "rotate_deg": [0, 30, 0], "translate": [0, 0, 0]},
        "normals": "flat",
        "camera": {"eye": [0, 0.2, 3], "target": [0, 0, 0], "up": [0, 1, 0], "fov_y_deg": 40, "near": 0.1,
                   "far": 100},
        "image": {"width": 640, "height": 480, "background": [0.05, 0.05, 0.08]},
        "ambient": [1, 1, 1],
        "lights": LIGHTS2,
        "material": {"color": [0.8, 0.3, 0.2], "ka": 0.1, "kd": 0.7, "ks": 0.5, "shininess": 0},
        "viewer": "infinite",
        "interpolation": "affine",
    }
    scene_file = tmp_path / "scene.json"
    scene_file.write_text(json.dumps(d))
    s = load_scene(scene_file)
    assert s.source == scene_file.resolve()
    assert s.mesh.path == mesh_file.resolve() and s.mesh.path.is_absolute()  # relative to the scene folder
    assert s.lights[1] == Light("directional", None, (0.0, -1.0, 0.0), (1.0, 1.0, 1.0))
    assert s.material.shininess == 0.0
    out = s.to_dict()
    text = json.dumps(out, allow_nan=False)  # JSON-able, no NaN
    again = Scene.from_dict(json.loads(text), base_dir="/somewhere/else")  # absolute path survives
    assert again == s
    assert out["version"] == 1 and out["mesh"] == {"path": str(mesh_file.resolve())}


def test_round_trip_primitive_and_default():
    for s in (Scene.from_dict(dict(BASE, mesh={"primitive": "torus", "segments": 10})), default_scene()):
        assert Scene.from_dict(json.loads(json.dumps(s.to_dict()))) == s


def test_load_scene_errors_name_file(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{\n  "version": 1,\n  "mesh": {"primitive": "sphere"}\n  "camera": {}\n}')
    with pytest.raises(SceneError, match=r"bad\.json.*line 4"):
        load_scene(p)
    p.write_text('{"version": 1, "mesh": {"primitive": "sphere"}, '
                 '"camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "near": NaN}}')
    with pytest.raises(SceneError, match=r"^camera\.near: .*NaN.*bad\.json"):
        load_scene(p)
    p.write_text('{"version": 1, "mesh": {"primitive": "sphere"}, '
                 '"camera": {"eye": [0, 0, Infinity], "target": [0, 0, 0]}}')
    with pytest.raises(SceneError, match=r"^camera\.eye\[2\]: .*Infinity"):
        load_scene(p)
    with pytest.raises(SceneError, match=r"missing\.json: scene file not found"):
        load_scene(tmp_path / "missing.json")


def test_missing_mesh_file_names_absolute_path(tmp_path):
    d = dict(BASE, mesh={"path": "sub/x.obj"})
    with pytest.raises(SceneError) as ei:
        Scene.from_dict(d, base_dir=tmp_path)
    assert str(ei.value) == f"mesh.path: file not found: {tmp_path.resolve() / 'sub' / 'x.obj'}"


def test_with_image_size():
    s = Scene.from_dict(BASE)
    t = s.with_image_size(320, None)
    assert (t.image.width, t.image.height) == (320, 512) and s.image.width == 512
    assert t.with_image_size(None, 200).image == ImageSpec(320, 200, (0.0, 0.0, 0.0))
    for w, h, key in [(0, 10, "image.width"), (10, -1, "image.height"), (2.0, 10, "image.width"),
                      (True, 10, "image.width"), (100000, 100000, "image")]:
        with pytest.raises(SceneError, match=rf"^{key}: "):
            s.with_image_size(w, h)


def test_up_nearly_parallel_but_ok():
    d = copy.deepcopy(BASE)
    d["camera"]["up"] = [0, 1e-3, 1]  # sin(angle) = 1e-3: well above the tolerance
    assert Scene.from_dict(d).camera.up == (0.0, 1e-3, 1.0)


def test_default_scene_dict_is_valid_json_and_matches():
    d = default_scene_dict()
    assert json.loads(json.dumps(d, allow_nan=False)) == d
    s = default_scene()
    assert s.mesh.primitive == "teapot" and s.ambient == (1.0, 1.0, 1.0) and s.material.ka == 0.1
    assert len(s.lights) == 1 and s.lights[0].type == "point"
    assert 0.4 <= s.material.ks <= 0.6 and 30 <= s.material.shininess <= 50
    assert max(s.image.background) < 0.2
    assert s.to_dict() == d


def test_default_scene_frames_the_teapot():
    """The teapot's projected bounding box is inside the image and spans 55..85% of its width."""
    from shadelab import camera as cam
    from shadelab.mesh import load_mesh

    s = default_scene()
    m = load_mesh(s.mesh)
    model = cam.model_matrix(s.transform.scale, s.transform.rotate_deg, s.transform.translate)
    view = cam.look_at(s.camera.eye, s.camera.target, s.camera.up)
    proj = cam.perspective(s.camera.fov_y_deg, s.image.width / s.image.height, s.camera.near, s.camera.far)
    clip = np.c_[m.positions, np.ones(len(m.positions))] @ (proj @ view @ model).T
    win = cam.viewport(clip[:, :2] / clip[:, 3:], s.image.width, s.image.height)
    lo, hi = win.min(axis=0), win.max(axis=0)
    assert (lo > 0).all() and (hi < [s.image.width, s.image.height]).all()
    assert 0.55 <= (hi[0] - lo[0]) / s.image.width <= 0.85
    centre = (lo + hi) / 2
    assert np.allclose(centre, [s.image.width / 2, s.image.height / 2], atol=0.1 * s.image.width)
    # the camera looks slightly down
    f = np.subtract(s.camera.target, s.camera.eye)
    assert -math.sin(math.radians(30)) < f[1] / np.linalg.norm(f) < 0


def test_numbers_beyond_float32_and_huge_integers_name_their_key():
    for key, value in (("material.shininess", 1e300), ("camera.eye[0]", -4e38), ("lights[0].color[2]", 10 ** 39),
                       ("transform.scale", 10 ** 5000)):
        d = copy.deepcopy(BASE)
        d.setdefault("lights", [{"type": "point", "position": [1, 1, 1]}])
        if key.startswith("lights"):
            d["lights"][0]["color"] = [1, 1, value]
        else:
            _set(d, key, value)
        with pytest.raises(SceneError, match=rf"^{re.escape(key)}: .*float32"):
            Scene.from_dict(d)
    d = copy.deepcopy(BASE)
    d["image"] = {"width": 10 ** 5000}
    with pytest.raises(SceneError, match=r"^image: an integer of 5001 digits x 512 pixels"):
        Scene.from_dict(d)
    # each value fits, their product in the lighting equation does not
    d = dict(copy.deepcopy(BASE), ambient=[1e20, 0, 0], material={"ka": 1e20})
    with pytest.raises(SceneError, match=r"^ambient\[0\]: .*overflows float32"):
        Scene.from_dict(d)
    assert Scene.from_dict(dict(copy.deepcopy(BASE), material={"shininess": 3e38})).material.shininess == 3e38


def test_depth_precision_warning_names_keys_and_ratio():
    import warnings

    for near, far, needle in ((1e-7, 1e7, "beyond 1.68 from the eye"), (1e-3, 1e4, "closer than 60%")):
        d = dict(copy.deepcopy(BASE), camera={"eye": [0, 0, 3], "target": [0, 0, 0], "near": near, "far": far})
        with pytest.warns(shadelab_warning(), match=r"^camera\.far / camera\.near = ") as rec:
            Scene.from_dict(d)
        assert needle in str(rec[0].message) and "\n" not in str(rec[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Scene.from_dict(dict(copy.deepcopy(BASE), camera={"eye": [0, 0, 3], "target": [0, 0, 0], "near": 1e-3,
                                                          "far": 1e3}))


def shadelab_warning():
    from shadelab.errors import SceneWarning

    return SceneWarning


def test_load_scene_reads_bom_and_names_encodings_and_duplicates(tmp_path):
    p = tmp_path / "s.json"
    text = json.dumps(BASE)
    p.write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert load_scene(p).mesh.primitive == "sphere"
    for data, needle in ((text.encode("utf-16"), "UTF-16 text"), (text.encode("utf-32"), "UTF-32 text"),
                         (text.encode("utf-16-le"), "NUL bytes"), (b'{"v": "\xe9"}', "not UTF-8 text"),
                         (text[:-1].encode() + b', "mesh": {"primitive": "torus"}}', "^mesh: given twice"),
                         (text.replace('"eye": [0, 0, 3]', '"eye": [0, 0, 3], "eye": [0, 0, 4]').encode(),
                          r"^camera\.eye: given twice")):
        p.write_bytes(data)
        with pytest.raises(SceneError, match=needle) as ei:
            load_scene(p)
        assert str(p) in str(ei.value)
    (tmp_path / "d.json").mkdir()
    with pytest.raises(SceneError, match="is a directory"):
        load_scene(tmp_path / "d.json")
