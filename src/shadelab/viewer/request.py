"""What a client may ask the viewer for: one view request, checked, from a query string or a JSON message.

The HTTP frame endpoint and the WebSocket read the same keys through `parse_view`, so a parameter means
one thing and is refused with one message on both. A bad value raises `RequestError`, which names the
parameter (`width: must be an integer in 1..4096, got 5000`); the client never names a file.

Keys (all optional; a missing one takes the scene's own camera and size):
  method     span method spec (`binary:k=2,tail=exact`), default phong;
  split      a second method spec: the WebSocket then sends both frames (left and right of the split line);
  azimuth    degrees about the vertical axis through the camera's target, from the scene's own camera;
  elevation  degrees up from the scene's own camera, -180..180: past the pole the camera goes on over
             it (seen upside down), so 180 looks at the scene from the far side (`orbit_over_pole`);
  distance   eye-to-target distance in scene units (default the scene's), below the camera's far plane;
  width, height  image size, 1..MAX_SIDE each;
  view       shaded | error (8-bit colour error against the reference) | angle (normal angle error against it);
  reference  phong (default) | truth (the analytic surface's normal; only when the scene is a sphere or torus);
  scale      the top of the error colour bar (levels or degrees; default per view), or `auto` (the frame's max);
  format     png | jpeg | webp;
  id         any JSON number or string, echoed back with the frames (WebSocket only).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import MethodSpecError, ShadelabError
from ..spans.registry import MethodSpec, parse_method

#: The largest image side a client may ask for (the buffers of a 4096 x 4096 frame are about 0.5 GiB).
MAX_SIDE = 4096
VIEWS = ("shaded", "error", "angle")
REFERENCES = ("phong", "truth")
FORMATS = ("png", "jpeg", "webp")
#: The error views' default colour-bar tops: 16 levels, 4 degrees (the heat maps of `shadelab compare`
#: scale to each frame's maximum instead; `scale=auto` does that here).
DEFAULT_SCALE = {"error": 16.0, "angle": 4.0}
MAX_SCALE = {"error": 255.0, "angle": 180.0}
KEYS = ("method", "split", "azimuth", "elevation", "distance", "width", "height", "view", "scale", "format",
        "id", "reference")


class RequestError(ShadelabError):
    """A view request with a bad or unknown parameter; `param` names it (None: the message as a whole)."""

    def __init__(self, param: str | None, message: str):
        super().__init__(f"{param}: {message}" if param else message)
        self.param = param


@dataclass(frozen=True)
class ViewRequest:
    """One checked view request; None for camera and size keys the client left to the scene."""

    method: MethodSpec
    split: MethodSpec | None = None
    azimuth: float = 0.0
    elevation: float = 0.0
    distance: float | None = None
    width: int | None = None
    height: int | None = None
    view: str = "shaded"
    scale: float | None = None  # None: auto (the frame's largest error)
    format: str = "png"
    id: object = None
    reference: str = "phong"

    @property
    def methods(self) -> tuple[MethodSpec, ...]:
        return (self.method,) if self.split is None else (self.method, self.split)


def _text(v) -> str:
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def _number(name: str, v, lo: float | None = None, hi: float | None = None) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise RequestError(name, f"must be a number, got {_text(v)}")
    try:
        x = float(v)
    except ValueError:
        raise RequestError(name, f"must be a number, got {_text(v)}") from None
    if not math.isfinite(x):
        raise RequestError(name, f"must be a finite number, got {_text(v)}")
    if (lo is not None and x < lo) or (hi is not None and x > hi):
        raise RequestError(name, f"must be in {lo:g}..{hi:g}, got {x:g}")
    return x


def _side(name: str, v) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise RequestError(name, f"must be an integer in 1..{MAX_SIDE}, got {_text(v)}")
    try:
        x = int(v) if not isinstance(v, float) else (int(v) if v.is_integer() else None)
    except ValueError:
        x = None
    if x is None or not 1 <= x <= MAX_SIDE:
        raise RequestError(name, f"must be an integer in 1..{MAX_SIDE}, got {_text(v)}")
    return x


def _choice(name: str, v, choices: tuple[str, ...]) -> str:
    if v not in choices:
        raise RequestError(name, f"must be one of {'|'.join(choices)}, got {_text(v)}")
    return v


def _method(name: str, v) -> MethodSpec:
    try:
        return parse_method(v)
    except MethodSpecError as exc:  # its message starts "method: ..." or "binary: ..."; say which key
        text = str(exc)
        raise RequestError(name, text.removeprefix("method: ")) from None


def parse_view(values, *, max_distance: float = math.inf) -> ViewRequest:
    """A ViewRequest from a mapping of keys (query strings or JSON values); RequestError naming the first
    bad or unknown key. `max_distance`: the camera's far plane (a camera farther out sees nothing)."""
    if not hasattr(values, "keys"):
        raise RequestError(None, f"expected a JSON object of view parameters, got {_text(values)}")
    for key in values.keys():
        if key not in KEYS:
            raise RequestError(key, f"unknown parameter (parameters: {', '.join(KEYS)})")
    get = values.get
    view = _choice("view", get("view", "shaded"), VIEWS)
    scale = get("scale")
    if view == "shaded" or scale is None:
        scale = DEFAULT_SCALE.get(view)
    elif scale == "auto":
        scale = None
    else:
        scale = _number("scale", scale, 0.0, MAX_SCALE[view])
        if scale <= 0:
            raise RequestError("scale", f"must be > 0 or auto, got {scale:g}")
    distance = get("distance")
    if distance is not None:
        distance = _number("distance", distance, 0.0, max_distance)
        if not 0.0 < distance < max_distance:
            raise RequestError("distance", f"must be > 0 and below the camera's far plane {max_distance:g}, "
                                           f"got {distance:g}")
    rid = get("id")
    if rid is not None and (isinstance(rid, bool) or not isinstance(rid, (int, float, str))):
        raise RequestError("id", f"must be a number or a string, got {_text(rid)}")
    return ViewRequest(
        method=_method("method", get("method", "phong")),
        split=None if get("split") is None else _method("split", get("split")),
        azimuth=_number("azimuth", get("azimuth", 0.0), -1e6, 1e6) % 360.0,
        elevation=_number("elevation", get("elevation", 0.0), -180.0, 180.0),
        distance=distance,
        width=None if get("width") is None else _side("width", get("width")),
        height=None if get("height") is None else _side("height", get("height")),
        view=view, scale=scale, format=_choice("format", get("format", "png"), FORMATS), id=rid,
        reference=_choice("reference", get("reference", "phong"), REFERENCES))
