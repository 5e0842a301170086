"""Reading and validating scene files: JSON -> the fields of a `Scene`, every error naming its key path (and
the file). The parts are built here; the `Scene` itself by `scene.model` (`Scene.from_dict`) and `scene.load`,
which import this module, not the other way round."""
from __future__ import annotations

import math
import numbers
import warnings
from pathlib import Path
from typing import Any

from ..errors import SceneError, SceneWarning
from .parts import Camera, ImageSpec, Light, Material, MeshRef, Transform
from ..paths import expand_mesh_path
from .values import (DEPTH_RATIO_WARN, FLOAT32_MAX, INTERPOLATIONS, LIGHT_TYPES, MESH_EXTENSIONS, NORMALS_MODES,
                     TOP_KEYS, UP_PARALLEL_RTOL, VIEWERS, check_image_size, choice, color, integer, is_bool,
                     json_int, no_unknown, number, primitive_params, show, show_number, vec3)


def scene_fields(d: Any, base_dir: Path) -> dict:
    """The validated fields of the scene dict `d` (mesh paths relative to `base_dir`), as `Scene` takes them."""
    if not isinstance(d, dict):
        raise SceneError(f"scene: must be a JSON object, got {show(d)}")
    no_unknown(d, TOP_KEYS, "")
    if "version" not in d:
        raise SceneError("version: missing (must be 1)")
    v = d["version"]
    if is_bool(v) or not isinstance(v, numbers.Integral) or v != 1:
        raise SceneError(f"version: must be 1, got {show(v)}")
    if "mesh" not in d:
        raise SceneError("mesh: missing (required: {\"path\": FILE} or {\"primitive\": NAME})")
    mesh = _parse_mesh(d["mesh"], base_dir)
    transform = _parse_transform(d.get("transform", {}))
    normals = choice(d.get("normals", "auto"), "normals", NORMALS_MODES)
    if "camera" not in d:
        raise SceneError("camera: missing (camera.eye and camera.target are required)")
    camera = _parse_camera(d["camera"])
    image = _parse_image(d.get("image", {}))
    ambient = color(d.get("ambient", [0.0, 0.0, 0.0]), "ambient")
    if "lights" in d:
        lights = _parse_lights(d["lights"])
    else:
        lights = (Light("point", camera.eye, None, (1.0, 1.0, 1.0)),)
    material = _parse_material(d.get("material", {}))
    _check_lighting_range(ambient, lights, material)
    viewer = choice(d.get("viewer", "local"), "viewer", VIEWERS)
    interpolation = choice(d.get("interpolation", "perspective"), "interpolation", INTERPOLATIONS)
    return dict(mesh=mesh, transform=transform, normals=normals, camera=camera, image=image, ambient=ambient,
                lights=lights, material=material, viewer=viewer, interpolation=interpolation)


def _check_lighting_range(ambient, lights, m: Material) -> None:
    """Each value is within float32 range; their products in the lighting equation (SCENE.md) must be too,
    or a float32 sum overflows to inf and inf x 0 gives NaN colours."""
    total = [m.ka * ambient[c] * m.color[c] for c in range(3)]
    for c in range(3):
        if total[c] > FLOAT32_MAX:
            raise SceneError(f"ambient[{c}]: ka x ambient x color = {total[c]:.3g} overflows float32 (max 3.4e38)")
        if m.kd * m.color[c] + m.ks > FLOAT32_MAX:
            raise SceneError(f"material: kd x color[{c}] + ks = {m.kd * m.color[c] + m.ks:.3g} overflows "
                             f"float32 (max 3.4e38)")
    for i, li in enumerate(lights):
        for c in range(3):
            total[c] += li.color[c] * (m.kd * m.color[c] + m.ks)
            if total[c] > FLOAT32_MAX:
                raise SceneError(f"lights[{i}].color[{c}]: the lit colour can reach {total[c]:.3g} here, which "
                                 f"overflows float32 (max 3.4e38)")


def _parse_mesh(m: Any, base_dir: Path) -> MeshRef:
    if not isinstance(m, dict):
        raise SceneError(f"mesh: must be an object, got {show(m)}")
    has_path, has_prim = "path" in m, "primitive" in m
    if has_path and has_prim:
        raise SceneError("mesh: give either \"path\" or \"primitive\", not both")
    if not has_path and not has_prim:
        raise SceneError(f"mesh: needs \"path\" or \"primitive\", got {show(m)}")
    if has_prim:
        name = m["primitive"]
        params = primitive_params(name, {k: v for k, v in m.items() if k != "primitive"})
        return MeshRef(None, name, params)
    no_unknown(m, ("path",), "mesh")
    p = m["path"]
    if not isinstance(p, str) or not p.strip():
        raise SceneError(f"mesh.path: must be a non-empty string, got {show(p)}")
    path = Path(expand_mesh_path(p)).expanduser()
    if not path.is_absolute():
        path = base_dir / path
    path = path.resolve()
    if path.is_dir():
        raise SceneError(f"mesh.path: {path} is a directory; give a mesh file "
                         f"({', '.join(MESH_EXTENSIONS)})")
    if path.suffix.lower() not in MESH_EXTENSIONS:
        raise SceneError(f"mesh.path: unsupported extension {show(path.suffix)} in {path} "
                         f"(supported: {', '.join(MESH_EXTENSIONS)})")
    if not path.exists():
        raise SceneError(f"mesh.path: file not found: {path}")
    if not path.is_file():
        raise SceneError(f"mesh.path: {path} is not a regular file")
    return MeshRef(path, None, {})


def _parse_transform(t: Any) -> Transform:
    if not isinstance(t, dict):
        raise SceneError(f"transform: must be an object, got {show(t)}")
    no_unknown(t, ("scale", "rotate_deg", "translate"), "transform")
    s = t.get("scale", 1.0)
    if isinstance(s, numbers.Real) and not is_bool(s):
        x = number(s, "transform.scale")
        if x == 0.0:
            raise SceneError("transform.scale: must be non-zero (a zero scale makes the normal matrix singular), got 0")
        scale = (x, x, x)
    else:
        scale = vec3(s, "transform.scale")
        for i, x in enumerate(scale):
            if x == 0.0:
                raise SceneError(f"transform.scale[{i}]: must be non-zero (a zero scale makes the normal "
                                 f"matrix singular), got 0")
    return Transform(scale, vec3(t.get("rotate_deg", [0, 0, 0]), "transform.rotate_deg"),
                     vec3(t.get("translate", [0, 0, 0]), "transform.translate"))


def _parse_camera(c: Any) -> Camera:
    if not isinstance(c, dict):
        raise SceneError(f"camera: must be an object, got {show(c)}")
    no_unknown(c, ("eye", "target", "up", "fov_y_deg", "near", "far"), "camera")
    for k in ("eye", "target"):
        if k not in c:
            raise SceneError(f"camera.{k}: missing (required)")
    eye = vec3(c["eye"], "camera.eye")
    target = vec3(c["target"], "camera.target")
    up = vec3(c.get("up", [0.0, 1.0, 0.0]), "camera.up")
    fov = number(c.get("fov_y_deg", 45.0), "camera.fov_y_deg")
    if not 0.0 < fov < 180.0:
        raise SceneError(f"camera.fov_y_deg: must be in (0, 180), got {show_number(fov)}")
    near = number(c.get("near", 0.1), "camera.near")
    if near <= 0.0:
        raise SceneError(f"camera.near: must be > 0, got {show_number(near)}")
    far = number(c.get("far", 100.0), "camera.far")
    if far <= near:
        raise SceneError(f"camera.far: must be > camera.near ({show_number(near)}), got {show_number(far)}")
    _warn_depth_precision(near, far)
    f = tuple(t - e for t, e in zip(target, eye))
    fn = math.sqrt(sum(x * x for x in f))
    if fn == 0.0:
        raise SceneError(f"camera.target: must differ from camera.eye, both are {show(list(eye))}")
    un = math.sqrt(sum(x * x for x in up))
    cr = (f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0])
    if math.sqrt(sum(x * x for x in cr)) <= UP_PARALLEL_RTOL * fn * un:
        raise SceneError(f"camera.up: must be non-zero and not parallel to the view direction "
                         f"{show([round(x / fn, 6) for x in f])}, got {show(list(up))}")
    return Camera(eye, target, up, fov, near, far)


def _warn_depth_precision(near: float, far: float) -> None:
    """Warn (SceneWarning) when far / near leaves float32 window depth without precision; the scene is
    still rendered, with the depth OpenGL would compute (SCENE.md: float32, cleared to 1.0, less-than).

    Window depth is (f / (f - n)) (1 - n / z): two surfaces at distance z merge when they are closer than
    z^2 2^-24 / n, so at the far plane when closer than far / near x 2^-24 of their distance, and past
    n x 2^24 every surface gets depth 1.0 and fails the depth test."""
    ratio = far / near
    if ratio <= DEPTH_RATIO_WARN:
        return
    blind = near * 2.0 ** 24
    if blind < far:
        what = (f"beyond {blind:.3g} from the eye every surface has depth 1.0 and is not drawn, and nearer "
                f"ones merge into a few depth values")
    else:
        what = f"surfaces near the far plane merge when closer than {ratio * 2.0 ** -24:.0%} of their distance"
    # stacklevel 5: the line that called load_scene or Scene.from_dict
    warnings.warn(SceneWarning(f"camera.far / camera.near = {ratio:.3g} (near {show_number(near)}, far "
                               f"{show_number(far)}): float32 depth loses its precision: {what}; raise "
                               f"camera.near or lower camera.far"), stacklevel=5)


def _parse_image(im: Any) -> ImageSpec:
    if not isinstance(im, dict):
        raise SceneError(f"image: must be an object, got {show(im)}")
    no_unknown(im, ("width", "height", "background"), "image")
    w = integer(im.get("width", 512), "image.width", min_value=1)
    h = integer(im.get("height", 512), "image.height", min_value=1)
    check_image_size(w, h)
    bg = color(im.get("background", [0.0, 0.0, 0.0]), "image.background", max_value=1.0)
    return ImageSpec(w, h, bg)


def _parse_lights(ls: Any) -> tuple[Light, ...]:
    if not isinstance(ls, list):
        raise SceneError(f"lights: must be a list, got {show(ls)}")
    out = []
    for i, li in enumerate(ls):
        key = f"lights[{i}]"
        if not isinstance(li, dict):
            raise SceneError(f"{key}: must be an object, got {show(li)}")
        if "type" not in li:
            raise SceneError(f"{key}.type: missing (\"point\" or \"directional\")")
        typ = li["type"]
        if not isinstance(typ, str) or typ not in LIGHT_TYPES:
            raise SceneError(f"{key}.type: must be \"point\" or \"directional\", got {show(typ)}")
        vec_key = "position" if typ == "point" else "direction"
        no_unknown(li, ("type", vec_key, "color"), key, extra=f" for a {typ} light")
        if vec_key not in li:
            raise SceneError(f"{key}.{vec_key}: missing (required for a {typ} light)")
        vec = vec3(li[vec_key], f"{key}.{vec_key}")
        if typ == "directional" and vec == (0.0, 0.0, 0.0):
            raise SceneError(f"{key}.direction: must be non-zero, got [0, 0, 0]")
        rgb = color(li.get("color", [1.0, 1.0, 1.0]), f"{key}.color")
        out.append(Light(typ, vec if typ == "point" else None, vec if typ == "directional" else None, rgb))
    return tuple(out)


def _parse_material(m: Any) -> Material:
    if not isinstance(m, dict):
        raise SceneError(f"material: must be an object, got {show(m)}")
    no_unknown(m, ("color", "ka", "kd", "ks", "shininess"), "material")
    return Material(
        color(m.get("color", [0.8, 0.8, 0.8]), "material.color"),
        number(m.get("ka", 0.1), "material.ka", ge=0.0),
        number(m.get("kd", 0.7), "material.kd", ge=0.0),
        number(m.get("ks", 0.3), "material.ks", ge=0.0),
        number(m.get("shininess", 32.0), "material.shininess", ge=0.0),
    )


