"""The comparison grid: every method's frame side by side, labelled, and below each an enlarged
(nearest-neighbour) crop of the window where the methods differ most from the reference."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The grid's outer frame colour (the page's CSS does not use it; the browser test looks for it).
FRAME_RGB = (0, 90, 156)
BG_RGB = (250, 250, 251)
TEXT_RGB = (28, 32, 38)
MUTED_RGB = (96, 104, 115)
BOX_RGB = (255, 212, 0)

TILE = 256       # frames are shown at most this big: small ones enlarged by a whole factor, large ones shrunk
CROP_ZOOM = 4    # crops enlarge frame pixels this much (times the tile's whole enlargement factor)
MAX_COLS = 4     # methods per row (more methods wrap into balanced rows)
MIN_COL = 250    # a column is at least this wide so labels fit
FRAME_W = 6
PAD = 14


@dataclass
class Grid:
    image: object            # PIL.Image
    box: tuple[int, int, int, int]  # crop window in frame pixels: x0, y0, x1, y1 (exclusive)
    tile_scale: float        # frame pixels -> tile pixels (< 1 when large frames are shrunk)
    crop_scale: int          # frame pixels -> crop pixels
    window_error: float      # summed error (levels) of all methods inside the window


def _font(size: int, bold: bool = False):
    from PIL import ImageFont

    try:
        from matplotlib import font_manager as fm

        path = fm.findfont(fm.FontProperties(family="DejaVu Sans", weight="bold" if bold else "normal"),
                           fallback_to_default=True)
        return ImageFont.truetype(path, size)
    except Exception:
        try:
            return ImageFont.load_default(size=size)
        except TypeError:
            return ImageFont.load_default()


def best_window(total: np.ndarray, mask: np.ndarray, side: int) -> tuple[int, int, float]:
    """(x0, y0, summed error) of the side x side window with the largest sum of `total`;
    centred on the covered pixels when there is no error anywhere."""
    h, w = total.shape
    side = max(1, min(side, h, w))
    t = np.nan_to_num(total.astype(np.float64))
    if t.max() <= 0:
        ys, xs = np.nonzero(mask)
        cy, cx = (int(ys.mean()), int(xs.mean())) if ys.size else (h // 2, w // 2)
        x0 = int(np.clip(cx - side // 2, 0, w - side))
        y0 = int(np.clip(cy - side // 2, 0, h - side))
        return x0, y0, 0.0
    ii = np.zeros((h + 1, w + 1))
    ii[1:, 1:] = t.cumsum(0).cumsum(1)
    s = ii[side:, side:] - ii[:-side, side:] - ii[side:, :-side] + ii[:-side, :-side]
    y0, x0 = np.unravel_index(int(np.argmax(s)), s.shape)
    return int(x0), int(y0), float(s[y0, x0])


def _fit(draw, text: str, font, width: int) -> str:
    if draw.textlength(text, font=font) <= width:
        return text
    while text and draw.textlength(text + "…", font=font) > width:
        text = text[:-1]
    return text + "…"


def make_grid(cmp) -> Grid:
    from PIL import Image, ImageDraw

    specs = list(cmp.frames)
    ref = cmp.frames[cmp.reference]
    H, W = ref.height, ref.width
    big = max(W, H)
    if big <= TILE:  # small frames: enlarge by a whole factor (nearest), large ones: shrink to fit
        ts = float(max(1, TILE // big))
    else:
        ts = TILE / big
    tw, th = max(1, round(W * ts)), max(1, round(H * ts))
    zoom = CROP_ZOOM * max(1, int(ts))  # crop pixels per frame pixel
    side = max(4, min(W, H, math.ceil(min(tw, th) / zoom)))
    total = np.zeros((H, W), np.float64)
    for s in specs:
        if s != cmp.reference:
            total += cmp.error_map(s)
    covered = np.zeros((H, W), bool)
    for fr in cmp.frames.values():
        covered |= fr.mask
    x0, y0, werr = best_window(total, covered, side)
    cw = ch = side * zoom

    f_label, f_small = _font(16, bold=True), _font(12)
    label_h, gap, cap_h = 42, 8, 18
    col_w = max(tw, cw, MIN_COL)
    n = len(specs)
    rows = math.ceil(n / MAX_COLS)
    per_row = math.ceil(n / rows)
    cell_h = label_h + th + gap + cap_h + ch
    inner_w = per_row * col_w + (per_row - 1) * PAD
    inner_h = rows * cell_h + (rows - 1) * 2 * PAD
    Wg = inner_w + 2 * (PAD + FRAME_W)
    Hg = inner_h + 2 * (PAD + FRAME_W)
    img = Image.new("RGB", (Wg, Hg), FRAME_RGB)
    draw = ImageDraw.Draw(img)
    draw.rectangle([FRAME_W, FRAME_W, Wg - FRAME_W - 1, Hg - FRAME_W - 1], fill=BG_RGB)

    for i, s in enumerate(specs):
        fr = cmp.frames[s]
        m = cmp.metrics.get(s, {})
        r, c = divmod(i, per_row)
        cx = FRAME_W + PAD + c * (col_w + PAD)
        cy = FRAME_W + PAD + r * (cell_h + 2 * PAD)
        title = s + ("  (reference)" if s == cmp.reference else "")
        draw.text((cx, cy), _fit(draw, title, f_label, col_w), font=f_label, fill=TEXT_RGB)
        sub = _subtitle(m, s == cmp.reference)
        draw.text((cx, cy + 22), _fit(draw, sub, f_small, col_w), font=f_small, fill=MUTED_RGB)
        rgb = Image.fromarray(fr.rgb8())
        if ts > 1:
            tile = rgb.resize((tw, th), Image.NEAREST)
        elif ts < 1:
            tile = rgb.resize((tw, th), Image.LANCZOS)
        else:
            tile = rgb
        ty = cy + label_h
        img.paste(tile, (cx, ty))
        bx0, by0 = cx + round(x0 * ts), ty + round(y0 * ts)
        bs = max(2, round(side * ts))
        draw.rectangle([bx0 - 1, by0 - 1, bx0 + bs, by0 + bs], outline=BOX_RGB, width=2)
        crop = rgb.crop((x0, y0, x0 + side, y0 + side)).resize((cw, ch), Image.NEAREST)
        cyy = ty + th + gap
        draw.text((cx, cyy), f"crop {zoom}x: pixels ({x0},{y0})-({x0 + side},{y0 + side})", font=f_small,
                  fill=MUTED_RGB)
        img.paste(crop, (cx, cyy + cap_h))
    return Grid(image=img, box=(x0, y0, x0 + side, y0 + side), tile_scale=ts, crop_scale=zoom,
                window_error=werr)


def _subtitle(m: dict, is_ref: bool) -> str:
    parts = []
    if is_ref:
        parts.append("reference")
    else:
        lv = m.get("level_max")
        if lv is not None:
            parts.append(f"max {lv:g} levels")
        a = m.get("angle_max_deg")
        if a is not None:
            parts.append(f"{a:.2f}°")
    t = m.get("frame_seconds")
    if t is not None:
        parts.append(f"{t * 1e3:.1f} ms")
    return " · ".join(parts)
