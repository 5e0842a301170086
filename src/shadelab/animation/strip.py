"""The tiled frame of an animation: the methods side by side as labelled tiles (at most MAX_COLS a row),
with `error` a row of error heat maps against the reference under each row of tiles, and a colour key.

The labels are drawn once; each frame only copies the tiles into one reused buffer. The size is padded to
a multiple of 16 (what H.264 encoders want; no scaling ever touches a pixel).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ShadelabError
from ..report.fonts import fit_text, font
from ..report.heatmap import HeatScale

MAX_COLS = 4
LABEL_H = 26      # the band above each tile that names it
KEY_H = 40        # the colour key under an animation with error tiles
GAP = 4
ALIGN = 16
#: The tiled frame is at most this many pixels a side (H.264 decoders' limit is near 8192).
MAX_SIDE = 8192
#: The error tiles' colour scale: 0..ERROR_VMAX levels (larger errors take the top colour).
ERROR_VMAX = 16
BG_RGB = (250, 250, 251)
TEXT_RGB = (28, 32, 38)


class StripLayout:
    """Where each method's tile (and error tile) goes in the tiled frame, and the buffer it is drawn in.

    specs: the tiled methods, in order; width, height: a frame's size; reference: what the error tiles
    are measured against."""

    def __init__(self, specs: list[str], width: int, height: int, *, reference: str, error: bool):
        self.specs, self.w, self.h, self.reference, self.error = list(specs), width, height, reference, error
        n = len(self.specs)
        self.cols = min(n, MAX_COLS)
        rows = math.ceil(n / self.cols)
        row_h = (LABEL_H + height) * (2 if error else 1) + GAP
        content_w = self.cols * width + (self.cols - 1) * GAP
        content_h = rows * row_h - GAP + (KEY_H if error else 0)
        self.width = _align(content_w)
        self.height = _align(content_h)
        if max(self.width, self.height) > MAX_SIDE:
            raise ShadelabError(f"animation: {n} tiles of {width}x{height} make a {self.width}x{self.height} "
                                f"frame; at most {MAX_SIDE} pixels a side: give a smaller image or fewer methods")
        self.tiles: dict[str, tuple[int, int]] = {}        # spec -> top-left of its tile
        self.error_tiles: dict[str, tuple[int, int]] = {}  # spec -> top-left of its error tile
        for i, s in enumerate(self.specs):
            r, c = divmod(i, self.cols)
            x, y = c * (width + GAP), r * row_h
            self.tiles[s] = (x, y + LABEL_H)
            if error:
                self.error_tiles[s] = (x, y + 2 * LABEL_H + height)
        self.scale = HeatScale.linear(ERROR_VMAX)
        self.buffer = self._background(content_h)

    def _background(self, content_h: int) -> np.ndarray:
        from PIL import Image, ImageDraw

        img = Image.new("RGB", (self.width, self.height), BG_RGB)
        draw = ImageDraw.Draw(img)
        f = font(15, bold=True)
        for s, (x, y) in self.tiles.items():
            title = s + (" (reference)" if s == self.reference and self.error else "")
            draw.text((x + 4, y - LABEL_H + 4), fit_text(draw, title, f, self.w - 8), font=f, fill=TEXT_RGB)
        for s, (x, y) in self.error_tiles.items():
            draw.text((x + 4, y - LABEL_H + 5), fit_text(draw, f"{s}: error", font(13), self.w - 8),
                      font=font(13), fill=TEXT_RGB)
        if self.error:
            self._draw_key(img, draw, content_h - KEY_H + 6)
        return np.array(img)

    def _draw_key(self, img, draw, y: int) -> None:
        """The error tiles' colour bar: 0..ERROR_VMAX levels, labelled."""
        from PIL import Image

        kw = min(self.width - 16, 320)
        ramp = np.tile(np.linspace(0, ERROR_VMAX, kw)[None, :], (12, 1))
        img.paste(Image.fromarray(self.scale.colour(ramp)), (8, y))
        f = font(11)
        top = f"≥{ERROR_VMAX} levels"
        draw.text((8, y + 14), "0", font=f, fill=TEXT_RGB)
        draw.text((8 + kw - draw.textlength(top, font=f), y + 14), top, font=f, fill=TEXT_RGB)
        room = self.width - kw - 26
        if room > 60:
            what = f"error vs {self.reference}: largest channel, 8-bit levels; grey: background"
            draw.text((kw + 18, y), fit_text(draw, what, f, room), font=f, fill=TEXT_RGB)

    def compose(self, rgb: dict[str, np.ndarray], levels: dict[str, np.ndarray] | None = None,
                outside: dict[str, np.ndarray] | None = None) -> np.ndarray:
        """The tiled frame (the layout's reused buffer: copy it to keep it) from each method's (H, W, 3)
        uint8 image and, with error tiles, its `level_map` against the reference and the pixels neither
        covers (`outside`, drawn grey)."""
        buf = self.buffer
        for s, (x, y) in self.tiles.items():
            buf[y:y + self.h, x:x + self.w] = rgb[s]
        for s, (x, y) in self.error_tiles.items():
            buf[y:y + self.h, x:x + self.w] = self.scale.colour(levels[s], outside[s])
        return buf


def _align(n: int) -> int:
    return -(-n // ALIGN) * ALIGN
