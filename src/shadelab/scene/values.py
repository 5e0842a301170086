"""Scene values: the format's constants and limits, and the checks every key goes through.

Each check raises `SceneError` with a one-line message that starts with the key path
(`camera.near: must be > 0, got 0`), so a user can find the bad value in the file.
"""
from __future__ import annotations

import json
import math
import numbers
from typing import Any

from ..errors import SceneError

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

TOP_KEYS = ("version", "mesh", "transform", "normals", "camera", "image", "ambient",
             "lights", "material", "viewer", "interpolation")

#: The largest finite float32. The renderer computes colours, depth and the span attributes in float32
#: (as GL does), so a scene number beyond it would overflow there (inf, then NaN colours): it is an error,
#: as NaN is.
FLOAT32_MAX = 3.4028234663852886e38

#: camera.far / camera.near above which loading a scene warns that float32 depth has lost its precision
#: (2^20: at the far plane, surfaces closer than 6 % of their distance share one depth value).
DEPTH_RATIO_WARN = 2.0 ** 20

#: Integers with more digits than this are not converted (Python refuses beyond 4300 digits); any of them
#: is far past FLOAT32_MAX anyway.
MAX_INT_DIGITS = 400


class HugeInteger:
    """A JSON integer literal too long to convert, kept by its digit count so the check of its key can say
    what it is (`json.loads` would raise a ValueError that names neither the key nor the file)."""

    def __init__(self, digits: int, negative: bool = False):
        self.digits = digits
        self.negative = negative

    def __repr__(self) -> str:
        return f"{'a negative' if self.negative else 'an'} integer of {self.digits} digits"


def json_int(text: str):
    """`parse_int` for `json.loads`: an int, or a HugeInteger past MAX_INT_DIGITS digits."""
    digits = len(text.lstrip("-"))
    return HugeInteger(digits, text.startswith("-")) if digits > MAX_INT_DIGITS else int(text)


def show(v: Any) -> str:
    """A value as JSON would write it (true, "spot", NaN), cut short; an integer too long to print whole
    by its digit count."""
    if isinstance(v, numbers.Integral) and not is_bool(v) and abs(int(v)) >= 10 ** MAX_INT_DIGITS:
        v = HugeInteger(math.floor(math.log10(abs(int(v)))) + 1, v < 0)
    if isinstance(v, HugeInteger):
        return repr(v)
    try:
        s = json.dumps(v)
    except (TypeError, ValueError):
        s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def show_number(x: float) -> str:
    """A checked number for a message: 0.0 -> "0" (as the user likely wrote it), NaN/inf as JSON."""
    if math.isfinite(x) and float(x).is_integer() and abs(x) < 1e15:
        return str(int(x))
    return show(x)


def show_choices(opts) -> str:
    return ", ".join(f'"{o}"' for o in opts)


def is_bool(v: Any) -> bool:
    return isinstance(v, bool) or type(v).__name__ == "bool_"


def no_unknown(d: dict, allowed, key: str, extra: str = "") -> None:
    for k in d:
        if k not in allowed:
            where = f"{key}.{k}" if key else str(k)
            raise SceneError(f"{where}: unknown key{extra} (allowed: {', '.join(allowed)})")


def number(v: Any, key: str, gt: float | None = None, ge: float | None = None) -> float:
    in_range = "must be a number within float32 range (magnitude <= 3.4e38: the renderer computes in float32)"
    if isinstance(v, HugeInteger) or (isinstance(v, numbers.Integral) and not is_bool(v)
                                      and abs(int(v)) > FLOAT32_MAX):
        raise SceneError(f"{key}: {in_range}, got {show(v)}")
    if is_bool(v) or not isinstance(v, numbers.Real):
        raise SceneError(f"{key}: must be a number, got {show(v)}")
    x = float(v)
    if not math.isfinite(x):
        raise SceneError(f"{key}: must be a finite number, got {show(x)}")
    if abs(x) > FLOAT32_MAX:
        raise SceneError(f"{key}: {in_range}, got {show(x)}")
    if gt is not None and not x > gt:
        raise SceneError(f"{key}: must be > {show_number(gt)}, got {show_number(x)}")
    if ge is not None and not x >= ge:
        raise SceneError(f"{key}: must be >= {show_number(ge)}, got {show_number(x)}")
    return x


def integer(v: Any, key: str, min_value: int | None = None, max_value: int | None = None) -> int:
    if min_value == 1 and max_value is None:
        what = "a positive integer"
    elif max_value is not None:
        what = f"an integer in {min_value}..{max_value}"
    else:
        what = f"an integer >= {min_value}"
    if is_bool(v) or not isinstance(v, numbers.Integral):
        raise SceneError(f"{key}: must be {what}, got {show(v)}")
    x = int(v)
    if (min_value is not None and x < min_value) or (max_value is not None and x > max_value):
        raise SceneError(f"{key}: must be {what}, got {show(x)}")
    return x


def vec3(v: Any, key: str) -> Vec3:
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise SceneError(f"{key}: must be a list of 3 numbers, got {show(v)}")
    return tuple(number(x, f"{key}[{i}]") for i, x in enumerate(v))  # type: ignore[return-value]


def color(v: Any, key: str, max_value: float | None = None) -> Vec3:
    c = vec3(v, key)
    for i, x in enumerate(c):
        if x < 0.0 or (max_value is not None and x > max_value):
            rng = f"in [0, {show_number(max_value)}]" if max_value is not None else ">= 0"
            raise SceneError(f"{key}[{i}]: must be {rng}, got {show_number(x)}")
    return c


def choice(v: Any, key: str, options) -> str:
    if not isinstance(v, str) or v not in options:
        raise SceneError(f"{key}: must be one of {show_choices(options)}, got {show(v)}")
    return v


def primitive_params(name: Any, params: dict, key: str = "mesh") -> dict:
    """Validate a primitive's options and fill in defaults (shared by the scene and `make_primitive`)."""
    if not isinstance(name, str) or name not in PRIMITIVE_DEFAULTS:
        raise SceneError(f"{key}.primitive: must be one of {show_choices(PRIMITIVE_DEFAULTS)}, got {show(name)}")
    if not isinstance(params, dict):
        raise SceneError(f"{key}: primitive options must be an object, got {show(params)}")
    no_unknown(params, PRIMITIVE_DEFAULTS[name], key, extra=f" for primitive {show(name)}")
    out: dict[str, Any] = {}
    if name == "sphere":
        out["subdivisions"] = integer(params.get("subdivisions", 3), f"{key}.subdivisions", 0, 7)
        out["radius"] = number(params.get("radius", 1.0), f"{key}.radius", gt=0.0)
    elif name == "torus":
        major = number(params.get("major_radius", 1.0), f"{key}.major_radius", gt=0.0)
        minor = number(params.get("minor_radius", 0.35), f"{key}.minor_radius", gt=0.0)
        if minor >= major:
            raise SceneError(f"{key}.minor_radius: must be < major_radius ({show_number(major)}), got {show_number(minor)}")
        seg = integer(params.get("segments", 48), f"{key}.segments", min_value=3, max_value=4096)
        ms = params.get("minor_segments")
        ms = max(3, seg // 2) if ms is None else integer(ms, f"{key}.minor_segments", min_value=3, max_value=4096)
        out.update(major_radius=major, minor_radius=minor, segments=seg, minor_segments=ms)
    else:
        out["size"] = number(params.get("size", 1.0), f"{key}.size", gt=0.0)
    return out


def check_image_size(w: int, h: int) -> None:
    if w > MAX_IMAGE_SIDE or h > MAX_IMAGE_SIDE or w * h > MAX_IMAGE_PIXELS:
        need = (f"{w * h * FRAME_BYTES_PER_PIXEL / 2**30:.3g} GiB" if w * h < 10 ** 18
                else "more memory than exists")
        raise SceneError(
            f"image: {show(w)} x {show(h)} pixels would need {need} of frame buffers; the limit is "
            f"{MAX_IMAGE_SIDE} pixels per side and {MAX_IMAGE_PIXELS} pixels in all "
            f"({MAX_IMAGE_PIXELS * FRAME_BYTES_PER_PIXEL // 2**30} GiB)")
