"""The comparison grid: every method's frame side by side, labelled, and below each two enlarged
(nearest-neighbour) crops of that method's own worst window: the method's, then the reference's."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .fonts import font, wrap_text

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
    boxes: dict              # {spec: crop window in frame pixels (x0, y0, x1, y1), exclusive} (not the reference)
    worst: dict              # {spec: (x, y, levels)}: the pixel of the method's largest error
    window_error: dict       # {spec: that method's error (levels) summed over its window}
    tile_scale: float        # frame pixels -> tile pixels (< 1 when large frames are shrunk)
    crop_scale: int          # frame pixels -> crop pixels
    captions: dict = None    # {spec: {"title"|"sub"|"crop"|"ref": [lines drawn]}}: every caption whole, wrapped
    column_width: int = 0    # pixels each caption line fits in


def worst_window(error: np.ndarray, mask: np.ndarray, side: int) -> tuple[int, int, float, tuple[int, int, float]]:
    """(x0, y0, summed error, (x, y, peak)) of the side x side window that holds a pixel of the largest
    error and, among those, the most error in all; centred on the covered pixels when there is no error.

    Holding the worst pixel is the point: the window of the largest sum alone can miss an isolated peak."""
    h, w = error.shape
    side = max(1, min(side, h, w))
    t = np.nan_to_num(error.astype(np.float64))
    peak = float(t.max()) if t.size else 0.0
    if peak <= 0:
        ys, xs = np.nonzero(mask)
        cy, cx = (int(ys.mean()), int(xs.mean())) if ys.size else (h // 2, w // 2)
        x0 = int(np.clip(cx - side // 2, 0, w - side))
        y0 = int(np.clip(cy - side // 2, 0, h - side))
        return x0, y0, 0.0, (cx, cy, 0.0)
    sums = _window_sums(t, side)
    holds_peak = _window_sums((t == peak).astype(np.float64), side) > 0
    sums[~holds_peak] = -np.inf
    y0, x0 = np.unravel_index(int(np.argmax(sums)), sums.shape)
    win = t[y0:y0 + side, x0:x0 + side]
    py, px = np.unravel_index(int(np.argmax(win)), win.shape)
    return int(x0), int(y0), float(sums[y0, x0]), (int(x0 + px), int(y0 + py), peak)


def _window_sums(t: np.ndarray, side: int) -> np.ndarray:
    """Sums of `t` over every side x side window, indexed by the window's top-left corner."""
    h, w = t.shape
    ii = np.zeros((h + 1, w + 1))
    ii[1:, 1:] = t.cumsum(0).cumsum(1)
    return ii[side:, side:] - ii[:-side, side:] - ii[side:, :-side] + ii[:-side, :-side]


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
    covered = np.zeros((H, W), bool)
    for fr in cmp.frames.values():
        covered |= fr.mask
    boxes, worst, werr = {}, {}, {}
    for s in specs:
        if s != cmp.reference:
            x0, y0, werr[s], worst[s] = worst_window(cmp.error_map(s), covered, side)
            boxes[s] = (x0, y0, x0 + side, y0 + side)
    cw = ch = side * zoom
    f_label, f_small = font(16, bold=True), font(12)
    col_w = max(tw, cw, MIN_COL)
    measure = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    texts = {}
    for s in specs:
        t = {"title": s + (" (reference)" if s == cmp.reference else ""),
             "sub": _subtitle(cmp.metrics.get(s, {}), s == cmp.reference)}
        if s in boxes:
            x0, y0, x1, y1 = boxes[s]
            px, py, peak = worst[s]
            where = f"max {peak:g} at ({px},{py})" if peak > 0 else "no error: the middle"
            t["crop"] = f"its worst window {zoom}x: ({x0},{y0})-({x1},{y1}), {where}"
            t["ref"] = f"{cmp.reference}, same window"
        elif boxes:
            t["crop"] = "crops of this frame: under each method"
        texts[s] = t
    lines = {s: {k: wrap_text(measure, v, f_label if k == "title" else f_small, col_w) for k, v in t.items()}
             for s, t in texts.items()}
    title_lh, small_lh = 20, 15

    def most(key: str) -> int:
        return max((len(ls.get(key, ())) for ls in lines.values()), default=0)

    # every cell of the grid has the height of the most lines any caption in its place needs
    label_h = most("title") * title_lh + most("sub") * small_lh + 5
    gap, cap_h, ref_h = 8, most("crop") * small_lh + 3, most("ref") * small_lh + 3
    n = len(specs)
    rows = math.ceil(n / MAX_COLS)
    per_row = math.ceil(n / rows)
    cell_h = label_h + th + (gap + cap_h + ch + ref_h + ch if boxes else 0)
    inner_w = per_row * col_w + (per_row - 1) * PAD
    inner_h = rows * cell_h + (rows - 1) * 2 * PAD
    Wg = inner_w + 2 * (PAD + FRAME_W)
    Hg = inner_h + 2 * (PAD + FRAME_W)
    img = Image.new("RGB", (Wg, Hg), FRAME_RGB)
    draw = ImageDraw.Draw(img)
    draw.rectangle([FRAME_W, FRAME_W, Wg - FRAME_W - 1, Hg - FRAME_W - 1], fill=BG_RGB)
    ref_rgb = Image.fromarray(ref.rgb8())

    def write(x: int, y: int, text_lines: list[str], f, fill, lh: int) -> None:
        for j, line in enumerate(text_lines):
            draw.text((x, y + j * lh), line, font=f, fill=fill)

    for i, s in enumerate(specs):
        fr = cmp.frames[s]
        ls = lines[s]
        r, c = divmod(i, per_row)
        cx = FRAME_W + PAD + c * (col_w + PAD)
        cy = FRAME_W + PAD + r * (cell_h + 2 * PAD)
        write(cx, cy, ls["title"], f_label, TEXT_RGB, title_lh)
        write(cx, cy + most("title") * title_lh + 2, ls["sub"], f_small, MUTED_RGB, small_lh)
        rgb = Image.fromarray(fr.rgb8())
        ty = cy + label_h
        img.paste(_tile(rgb, ts, tw, th), (cx, ty))
        cyy = ty + th + gap
        if s not in boxes:
            if boxes:
                write(cx, cyy, ls["crop"], f_small, MUTED_RGB, small_lh)
            continue
        x0, y0, x1, y1 = boxes[s]
        bx0, by0 = cx + round(x0 * ts), ty + round(y0 * ts)
        bs = max(2, round(side * ts))
        draw.rectangle([bx0 - 1, by0 - 1, bx0 + bs, by0 + bs], outline=BOX_RGB, width=2)
        write(cx, cyy, ls["crop"], f_small, MUTED_RGB, small_lh)
        img.paste(rgb.crop((x0, y0, x1, y1)).resize((cw, ch), Image.NEAREST), (cx, cyy + cap_h))
        ry = cyy + cap_h + ch
        write(cx, ry, ls["ref"], f_small, MUTED_RGB, small_lh)
        img.paste(ref_rgb.crop((x0, y0, x1, y1)).resize((cw, ch), Image.NEAREST), (cx, ry + ref_h))
    return Grid(image=img, boxes=boxes, worst=worst, window_error=werr, tile_scale=ts, crop_scale=zoom,
                captions=lines, column_width=col_w)


def _tile(rgb, ts: float, tw: int, th: int):
    from PIL import Image

    if ts > 1:
        return rgb.resize((tw, th), Image.NEAREST)
    if ts < 1:
        return rgb.resize((tw, th), Image.LANCZOS)
    return rgb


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
