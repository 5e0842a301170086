"""Scene files (version 1, /work/shared/SCENE.md): parsing, validation, defaults and the built-in scene.

Every check raises `SceneError` with a one-line message that starts with the key path
(`camera.near: must be > 0, got 0`), so a user can find the bad value in the file.
This module imports no mesh code (the mesh package depends on it, not the other way round).
"""
from __future__ import annotations

import json
import math
import numbers
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .errors import SceneError

Vec3 = tuple[float, float, float]

#: Mesh file extensions the loader reads (lower case, with the dot).
MESH_EXTENSIONS = (".obj", ".ply", ".stl", ".off", ".gltf", ".glb")

#: Image size limits. A frame holds colour (3 x float32), depth (float32), mask (bool),
#: normal (3 x float32) and the 8-bit copy (3 x uint8): 32 bytes per pixel, so the pixel
#: limit below is 8 GiB of frame buffers.
MAX_IMAGE_SIDE = 32768
MAX_IMAGE_PIXELS = 2**28
FRAME_BYTES_PER_PIXEL = 32

#: Relative tolerance of the "up parallel to the view direction" test: |f x up| <= tol |f| |up|.
UP_PARALLEL_RTOL = 1e-6

NORMALS_MODES = ("auto", "smooth", "flat")
VIEWERS = ("local", "infinite")
INTERPOLATIONS = ("perspective", "affine")
LIGHT_TYPES = ("point", "directional")

#: Primitive parameters and their defaults. teapot `size`: the teapot is centred on the
#: origin and scaled uniformly so its longest bounding-box side (spout to handle) is 2 * size,
#: like a sphere of radius `size`.
PRIMITIVE_DEFAULTS: dict[str, dict[str, Any]] = {
    "sphere": {"subdivisions": 3, "radius": 1.0},
    "torus": {"major_radius": 1.0, "minor_radius": 0.35, "segments": 48, "minor_segments": None},
    "teapot": {"size": 1.0},
}

_TOP_KEYS = ("version", "mesh", "transform", "normals", "camera", "image", "ambient",
             "lights", "material", "viewer", "interpolation")


# --------------------------------------------------------------------------- dataclasses


@dataclass(frozen=True)
class MeshRef:
    """Either a mesh file (absolute path) or a built-in primitive with its filled-in params."""

    path: Path | None
    primitive: str | None
    params: dict = field(default_factory=dict, hash=False)


@dataclass(frozen=True)
class Transform:
    scale: Vec3 = (1.0, 1.0, 1.0)
    rotate_deg: Vec3 = (0.0, 0.0, 0.0)
    translate: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Camera:
    eye: Vec3
    target: Vec3
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_y_deg: float = 45.0
    near: float = 0.1
    far: float = 100.0


@dataclass(frozen=True)
class ImageSpec:
    width: int = 512
    height: int = 512
    background: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Light:
    type: str
    position: Vec3 | None
    direction: Vec3 | None
    color: Vec3 = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class Material:
    color: Vec3 = (0.8, 0.8, 0.8)
    ka: float = 0.1
    kd: float = 0.7
    ks: float = 0.3
    shininess: float = 32.0


@dataclass(frozen=True)
class Scene:
    """A validated scene. `source` is the file it came from (not part of equality)."""

    mesh: MeshRef
    transform: Transform
    normals: str
    camera: Camera
    image: ImageSpec
    ambient: Vec3
    lights: tuple[Light, ...]
    material: Material
    viewer: str
    interpolation: str
    source: Path | None = field(default=None, compare=False)

    @classmethod
    def from_dict(cls, d: dict, base_dir: Path | str | None = None) -> Scene:
        """Validate a parsed scene; relative mesh paths resolve against `base_dir` (else the cwd)."""
        return _parse_scene(d, Path(base_dir) if base_dir is not None else Path.cwd())

    def to_dict(self) -> dict:
        """JSON-able version-1 dict with every default written out; `from_dict` gives this scene back."""
        if self.mesh.path is not None:
            mesh: dict[str, Any] = {"path": str(self.mesh.path)}
        else:
            mesh = {"primitive": self.mesh.primitive}
            mesh.update({k: v for k, v in self.mesh.params.items() if v is not None})
        lights = []
        for li in self.lights:
            ld: dict[str, Any] = {"type": li.type}
            if li.type == "point":
                ld["position"] = list(li.position)
            else:
                ld["direction"] = list(li.direction)
            ld["color"] = list(li.color)
            lights.append(ld)
        c, im, m, t = self.camera, self.image, self.material, self.transform
        return {
            "version": 1,
            "mesh": mesh,
            "transform": {"scale": list(t.scale), "rotate_deg": list(t.rotate_deg),
                          "translate": list(t.translate)},
            "normals": self.normals,
            "camera": {"eye": list(c.eye), "target": list(c.target), "up": list(c.up),
                       "fov_y_deg": c.fov_y_deg, "near": c.near, "far": c.far},
            "image": {"width": im.width, "height": im.height, "background": list(im.background)},
            "ambient": list(self.ambient),
            "lights": lights,
            "material": {"color": list(m.color), "ka": m.ka, "kd": m.kd, "ks": m.ks,
                         "shininess": m.shininess},
            "viewer": self.viewer,
            "interpolation": self.interpolation,
        }

    def with_image_size(self, width: int | None, height: int | None) -> Scene:
        """A copy with a new image size (None keeps that side), checked like the file's `image`."""
        w = self.image.width if width is None else _int(width, "image.width", min_value=1)
        h = self.image.height if height is None else _int(height, "image.height", min_value=1)
        _check_image_size(w, h)
        return replace(self, image=replace(self.image, width=w, height=h))


# --------------------------------------------------------------------------- public functions


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene JSON file; every error names the file (and the key)."""
    p = Path(path).expanduser().resolve()
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SceneError(f"{p}: scene file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise SceneError(f"{p}: cannot read scene file: {e}") from None
    try:
        d = json.loads(text)
    except json.JSONDecodeError as e:
        raise SceneError(f"{p}: invalid JSON at line {e.lineno}, column {e.colno}: {e.msg}") from None
    try:
        scene = _parse_scene(d, p.parent)
    except SceneError as e:
        raise SceneError(f"{e} (in {p})") from None
    return replace(scene, source=p)


def default_scene_dict() -> dict:
    """The built-in teapot scene as a JSON-able dict (what `shadelab scene --default` prints).

    Framing was computed once from the teapot primitive's bounding box (size 1: x in [-1, 1],
    y in [-0.51, 0.51], z in [-0.62, 0.62]): it spans about 69% of the 512 x 512 image's width,
    centred, seen slightly from above; the light is up-left-front so the highlight sits on the body.
    """
    return {
        "version": 1,
        "mesh": {"primitive": "teapot", "size": 1.0},
        "transform": {"scale": [1.0, 1.0, 1.0], "rotate_deg": [0.0, -30.0, 0.0],
                      "translate": [0.0, 0.0, 0.0]},
        "normals": "auto",
        "camera": {"eye": [0.12, 0.95, 3.4], "target": [0.12, -0.05, 0.0], "up": [0.0, 1.0, 0.0],
                   "fov_y_deg": 40.0, "near": 0.1, "far": 100.0},
        "image": {"width": 512, "height": 512, "background": [0.05, 0.05, 0.08]},
        "ambient": [1.0, 1.0, 1.0],
        "lights": [{"type": "point", "position": [-3.0, 4.0, 5.0], "color": [1.0, 1.0, 1.0]}],
        "material": {"color": [0.8, 0.35, 0.2], "ka": 0.1, "kd": 0.7, "ks": 0.5, "shininess": 40.0},
        "viewer": "local",
        "interpolation": "perspective",
    }


def default_scene() -> Scene:
    """The built-in teapot scene, validated."""
    return _parse_scene(default_scene_dict(), Path.cwd())


def primitive_params(name: Any, params: dict, key: str = "mesh") -> dict:
    """Validate a primitive's options and fill in defaults (shared by the scene and `make_primitive`)."""
    if not isinstance(name, str) or name not in PRIMITIVE_DEFAULTS:
        raise SceneError(f"{key}.primitive: must be one of {_choices(PRIMITIVE_DEFAULTS)}, got {_show(name)}")
    if not isinstance(params, dict):
        raise SceneError(f"{key}: primitive options must be an object, got {_show(params)}")
    _no_unknown(params, PRIMITIVE_DEFAULTS[name], key, extra=f" for primitive {_show(name)}")
    out: dict[str, Any] = {}
    if name == "sphere":
        out["subdivisions"] = _int(params.get("subdivisions", 3), f"{key}.subdivisions", 0, 7)
        out["radius"] = _num(params.get("radius", 1.0), f"{key}.radius", gt=0.0)
    elif name == "torus":
        major = _num(params.get("major_radius", 1.0), f"{key}.major_radius", gt=0.0)
        minor = _num(params.get("minor_radius", 0.35), f"{key}.minor_radius", gt=0.0)
        if minor >= major:
            raise SceneError(f"{key}.minor_radius: must be < major_radius ({_n(major)}), got {_n(minor)}")
        seg = _int(params.get("segments", 48), f"{key}.segments", min_value=3, max_value=4096)
        ms = params.get("minor_segments")
        ms = max(3, seg // 2) if ms is None else _int(ms, f"{key}.minor_segments", min_value=3, max_value=4096)
        out.update(major_radius=major, minor_radius=minor, segments=seg, minor_segments=ms)
    else:
        out["size"] = _num(params.get("size", 1.0), f"{key}.size", gt=0.0)
    return out


# --------------------------------------------------------------------------- parsing


def _parse_scene(d: Any, base_dir: Path) -> Scene:
    if not isinstance(d, dict):
        raise SceneError(f"scene: must be a JSON object, got {_show(d)}")
    _no_unknown(d, _TOP_KEYS, "")
    if "version" not in d:
        raise SceneError("version: missing (must be 1)")
    v = d["version"]
    if _is_bool(v) or not isinstance(v, numbers.Integral) or v != 1:
        raise SceneError(f"version: must be 1, got {_show(v)}")
    if "mesh" not in d:
        raise SceneError("mesh: missing (required: {\"path\": FILE} or {\"primitive\": NAME})")
    mesh = _parse_mesh(d["mesh"], base_dir)
    transform = _parse_transform(d.get("transform", {}))
    normals = _choice(d.get("normals", "auto"), "normals", NORMALS_MODES)
    if "camera" not in d:
        raise SceneError("camera: missing (camera.eye and camera.target are required)")
    camera = _parse_camera(d["camera"])
    image = _parse_image(d.get("image", {}))
    ambient = _color(d.get("ambient", [0.0, 0.0, 0.0]), "ambient")
    if "lights" in d:
        lights = _parse_lights(d["lights"])
    else:
        lights = (Light("point", camera.eye, None, (1.0, 1.0, 1.0)),)
    material = _parse_material(d.get("material", {}))
    viewer = _choice(d.get("viewer", "local"), "viewer", VIEWERS)
    interpolation = _choice(d.get("interpolation", "perspective"), "interpolation", INTERPOLATIONS)
    return Scene(mesh, transform, normals, camera, image, ambient, lights, material, viewer, interpolation)


def _parse_mesh(m: Any, base_dir: Path) -> MeshRef:
    if not isinstance(m, dict):
        raise SceneError(f"mesh: must be an object, got {_show(m)}")
    has_path, has_prim = "path" in m, "primitive" in m
    if has_path and has_prim:
        raise SceneError("mesh: give either \"path\" or \"primitive\", not both")
    if not has_path and not has_prim:
        raise SceneError(f"mesh: needs \"path\" or \"primitive\", got {_show(m)}")
    if has_prim:
        name = m["primitive"]
        params = primitive_params(name, {k: v for k, v in m.items() if k != "primitive"})
        return MeshRef(None, name, params)
    _no_unknown(m, ("path",), "mesh")
    p = m["path"]
    if not isinstance(p, str) or not p.strip():
        raise SceneError(f"mesh.path: must be a non-empty string, got {_show(p)}")
    path = Path(p).expanduser()
    if not path.is_absolute():
        path = base_dir / path
    path = path.resolve()
    if path.suffix.lower() not in MESH_EXTENSIONS:
        raise SceneError(f"mesh.path: unsupported extension {_show(path.suffix)} in {path} "
                         f"(supported: {', '.join(MESH_EXTENSIONS)})")
    if not path.is_file():
        raise SceneError(f"mesh.path: file not found: {path}")
    return MeshRef(path, None, {})


def _parse_transform(t: Any) -> Transform:
    if not isinstance(t, dict):
        raise SceneError(f"transform: must be an object, got {_show(t)}")
    _no_unknown(t, ("scale", "rotate_deg", "translate"), "transform")
    s = t.get("scale", 1.0)
    if isinstance(s, numbers.Real) and not _is_bool(s):
        x = _num(s, "transform.scale")
        if x == 0.0:
            raise SceneError("transform.scale: must be non-zero (a zero scale makes the normal matrix singular), got 0")
        scale = (x, x, x)
    else:
        scale = _vec3(s, "transform.scale")
        for i, x in enumerate(scale):
            if x == 0.0:
                raise SceneError(f"transform.scale[{i}]: must be non-zero (a zero scale makes the normal "
                                 f"matrix singular), got 0")
    return Transform(scale, _vec3(t.get("rotate_deg", [0, 0, 0]), "transform.rotate_deg"),
                     _vec3(t.get("translate", [0, 0, 0]), "transform.translate"))


def _parse_camera(c: Any) -> Camera:
    if not isinstance(c, dict):
        raise SceneError(f"camera: must be an object, got {_show(c)}")
    _no_unknown(c, ("eye", "target", "up", "fov_y_deg", "near", "far"), "camera")
    for k in ("eye", "target"):
        if k not in c:
            raise SceneError(f"camera.{k}: missing (required)")
    eye = _vec3(c["eye"], "camera.eye")
    target = _vec3(c["target"], "camera.target")
    up = _vec3(c.get("up", [0.0, 1.0, 0.0]), "camera.up")
    fov = _num(c.get("fov_y_deg", 45.0), "camera.fov_y_deg")
    if not 0.0 < fov < 180.0:
        raise SceneError(f"camera.fov_y_deg: must be in (0, 180), got {_n(fov)}")
    near = _num(c.get("near", 0.1), "camera.near")
    if near <= 0.0:
        raise SceneError(f"camera.near: must be > 0, got {_n(near)}")
    far = _num(c.get("far", 100.0), "camera.far")
    if far <= near:
        raise SceneError(f"camera.far: must be > camera.near ({_n(near)}), got {_n(far)}")
    f = tuple(t - e for t, e in zip(target, eye))
    fn = math.sqrt(sum(x * x for x in f))
    if fn == 0.0:
        raise SceneError(f"camera.target: must differ from camera.eye, both are {_show(list(eye))}")
    un = math.sqrt(sum(x * x for x in up))
    cr = (f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0])
    if math.sqrt(sum(x * x for x in cr)) <= UP_PARALLEL_RTOL * fn * un:
        raise SceneError(f"camera.up: must be non-zero and not parallel to the view direction "
                         f"{_show([round(x / fn, 6) for x in f])}, got {_show(list(up))}")
    return Camera(eye, target, up, fov, near, far)


def _parse_image(im: Any) -> ImageSpec:
    if not isinstance(im, dict):
        raise SceneError(f"image: must be an object, got {_show(im)}")
    _no_unknown(im, ("width", "height", "background"), "image")
    w = _int(im.get("width", 512), "image.width", min_value=1)
    h = _int(im.get("height", 512), "image.height", min_value=1)
    _check_image_size(w, h)
    bg = _color(im.get("background", [0.0, 0.0, 0.0]), "image.background", max_value=1.0)
    return ImageSpec(w, h, bg)


def _check_image_size(w: int, h: int) -> None:
    need = w * h * FRAME_BYTES_PER_PIXEL / 2**30
    if w > MAX_IMAGE_SIDE or h > MAX_IMAGE_SIDE or w * h > MAX_IMAGE_PIXELS:
        raise SceneError(
            f"image: {w} x {h} pixels would need {need:.3g} GiB of frame buffers; the limit is "
            f"{MAX_IMAGE_SIDE} pixels per side and {MAX_IMAGE_PIXELS} pixels in all "
            f"({MAX_IMAGE_PIXELS * FRAME_BYTES_PER_PIXEL // 2**30} GiB)")


def _parse_lights(ls: Any) -> tuple[Light, ...]:
    if not isinstance(ls, list):
        raise SceneError(f"lights: must be a list, got {_show(ls)}")
    out = []
    for i, li in enumerate(ls):
        key = f"lights[{i}]"
        if not isinstance(li, dict):
            raise SceneError(f"{key}: must be an object, got {_show(li)}")
        if "type" not in li:
            raise SceneError(f"{key}.type: missing (\"point\" or \"directional\")")
        typ = li["type"]
        if not isinstance(typ, str) or typ not in LIGHT_TYPES:
            raise SceneError(f"{key}.type: must be \"point\" or \"directional\", got {_show(typ)}")
        vec_key = "position" if typ == "point" else "direction"
        _no_unknown(li, ("type", vec_key, "color"), key, extra=f" for a {typ} light")
        if vec_key not in li:
            raise SceneError(f"{key}.{vec_key}: missing (required for a {typ} light)")
        vec = _vec3(li[vec_key], f"{key}.{vec_key}")
        if typ == "directional" and vec == (0.0, 0.0, 0.0):
            raise SceneError(f"{key}.direction: must be non-zero, got [0, 0, 0]")
        color = _color(li.get("color", [1.0, 1.0, 1.0]), f"{key}.color")
        out.append(Light(typ, vec if typ == "point" else None, vec if typ == "directional" else None, color))
    return tuple(out)


def _parse_material(m: Any) -> Material:
    if not isinstance(m, dict):
        raise SceneError(f"material: must be an object, got {_show(m)}")
    _no_unknown(m, ("color", "ka", "kd", "ks", "shininess"), "material")
    return Material(
        _color(m.get("color", [0.8, 0.8, 0.8]), "material.color"),
        _num(m.get("ka", 0.1), "material.ka", ge=0.0),
        _num(m.get("kd", 0.7), "material.kd", ge=0.0),
        _num(m.get("ks", 0.3), "material.ks", ge=0.0),
        _num(m.get("shininess", 32.0), "material.shininess", ge=0.0),
    )


# --------------------------------------------------------------------------- value checks


def _show(v: Any) -> str:
    """A value as JSON would write it (true, "spot", NaN), cut short."""
    try:
        s = json.dumps(v)
    except (TypeError, ValueError):
        s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def _n(x: float) -> str:
    """A checked number for a message: 0.0 -> "0" (as the user likely wrote it), NaN/inf as JSON."""
    if math.isfinite(x) and float(x).is_integer() and abs(x) < 1e15:
        return str(int(x))
    return _show(x)


def _choices(opts) -> str:
    return ", ".join(f'"{o}"' for o in opts)


def _is_bool(v: Any) -> bool:
    return isinstance(v, bool) or type(v).__name__ == "bool_"


def _no_unknown(d: dict, allowed, key: str, extra: str = "") -> None:
    for k in d:
        if k not in allowed:
            where = f"{key}.{k}" if key else str(k)
            raise SceneError(f"{where}: unknown key{extra} (allowed: {', '.join(allowed)})")


def _num(v: Any, key: str, gt: float | None = None, ge: float | None = None) -> float:
    if _is_bool(v) or not isinstance(v, numbers.Real):
        raise SceneError(f"{key}: must be a number, got {_show(v)}")
    x = float(v)
    if not math.isfinite(x):
        raise SceneError(f"{key}: must be a finite number, got {_show(x)}")
    if gt is not None and not x > gt:
        raise SceneError(f"{key}: must be > {_n(gt)}, got {_n(x)}")
    if ge is not None and not x >= ge:
        raise SceneError(f"{key}: must be >= {_n(ge)}, got {_n(x)}")
    return x


def _int(v: Any, key: str, min_value: int | None = None, max_value: int | None = None) -> int:
    if min_value == 1 and max_value is None:
        what = "a positive integer"
    elif max_value is not None:
        what = f"an integer in {min_value}..{max_value}"
    else:
        what = f"an integer >= {min_value}"
    if _is_bool(v) or not isinstance(v, numbers.Integral):
        raise SceneError(f"{key}: must be {what}, got {_show(v)}")
    x = int(v)
    if (min_value is not None and x < min_value) or (max_value is not None and x > max_value):
        raise SceneError(f"{key}: must be {what}, got {x}")
    return x


def _vec3(v: Any, key: str) -> Vec3:
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise SceneError(f"{key}: must be a list of 3 numbers, got {_show(v)}")
    return tuple(_num(x, f"{key}[{i}]") for i, x in enumerate(v))  # type: ignore[return-value]


def _color(v: Any, key: str, max_value: float | None = None) -> Vec3:
    c = _vec3(v, key)
    for i, x in enumerate(c):
        if x < 0.0 or (max_value is not None and x > max_value):
            rng = f"in [0, {_n(max_value)}]" if max_value is not None else ">= 0"
            raise SceneError(f"{key}[{i}]: must be {rng}, got {_n(x)}")
    return c


def _choice(v: Any, key: str, options) -> str:
    if not isinstance(v, str) or v not in options:
        raise SceneError(f"{key}: must be one of {_choices(options)}, got {_show(v)}")
    return v
