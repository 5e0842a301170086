"""Frames as the bytes a browser shows: 8-bit images encoded (PNG, JPEG, WebP), error maps coloured.

The error views use the colour maps and the "not covered" grey of `shadelab compare`'s heat maps
(`shadelab.report.heatmap`), binned as matplotlib bins them (256 colours over 0..vmax), so a colour
means the same error on the page and in a report. Colouring is a table lookup, fast enough per frame.
"""
from __future__ import annotations

import functools
import io

import numpy as np

from ..frame import to_rgb8
from ..report.heatmap import OUTSIDE

#: Colour map per error view: those of the report's colour and angle heat maps.
CMAPS = {"error": "inferno", "angle": "viridis"}
UNITS = {"error": "levels", "angle": "degrees"}
MIME = {"png": "image/png", "jpeg": "image/jpeg", "webp": "image/webp"}
#: Encoder settings, chosen for speed: PNG at zlib level 1 stays lossless; JPEG and WebP at quality 90.
_SAVE = {"png": ("PNG", {"compress_level": 1}), "jpeg": ("JPEG", {"quality": 90}),
         "webp": ("WEBP", {"quality": 90, "method": 0})}


@functools.cache
def lut(cmap: str) -> np.ndarray:
    """(256, 3) uint8: the colour map's 256 colours by the 8-bit rule."""
    import matplotlib as mpl

    rgba = mpl.colormaps[cmap].resampled(256)(np.arange(256))
    return to_rgb8(rgba[:, :3])


@functools.cache
def outside_rgb() -> np.ndarray:
    """(3,) uint8: the heat maps' colour for pixels that are not covered (or carry no error)."""
    from matplotlib.colors import to_rgb

    return to_rgb8(np.asarray(to_rgb(OUTSIDE)))


def colorize(values: np.ndarray, vmax: float, cmap: str) -> np.ndarray:
    """(H, W, 3) uint8 of `values` (H, W) on `cmap` over 0..vmax (clamped); NaN pixels in OUTSIDE grey."""
    v = np.asarray(values, dtype=np.float32)
    bad = np.isnan(v)
    idx = np.clip(np.where(bad, 0.0, v) * np.float32(256.0 / vmax), 0, 255).astype(np.uint8)
    out = lut(cmap)[idx]
    out[bad] = outside_rgb()
    return out


def encode(rgb8: np.ndarray, fmt: str) -> bytes:
    """(H, W, 3) uint8 as the bytes of a `fmt` image (png, jpeg or webp)."""
    from PIL import Image

    name, opts = _SAVE[fmt]
    buf = io.BytesIO()
    Image.fromarray(rgb8).save(buf, format=name, **opts)
    return buf.getvalue()


@functools.cache
def colorbar_png(view: str) -> bytes:
    """A 256 x 1 PNG of the view's colour map, low to high (the page stretches it into its colour bar)."""
    return encode(lut(CMAPS[view])[None, :, :].copy(), "png")
