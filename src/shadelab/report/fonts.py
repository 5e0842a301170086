"""The one font lookup for text drawn into images (the grid's labels, the animations' tile labels)."""
from __future__ import annotations

import functools


@functools.lru_cache(maxsize=16)
def font(size: int, bold: bool = False):
    """A Pillow font: matplotlib's DejaVu Sans (always installed with matplotlib), else Pillow's default."""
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


def fit_text(draw, text: str, font, width: int) -> str:
    """`text`, cut with an ellipsis so that it fits `width` pixels."""
    if draw.textlength(text, font=font) <= width:
        return text
    while text and draw.textlength(text + "…", font=font) > width:
        text = text[:-1]
    return text + "…"


def wrap_text(draw, text: str, font, width: int) -> list[str]:
    """`text` in lines that fit `width` pixels, broken at spaces; a word wider than a line is broken after
    a `,` `:` `-` or `)` where it can be, else between characters. Nothing is left out."""
    def fits(t: str) -> bool:
        return draw.textlength(t, font=font) <= width

    def pieces(word: str) -> list[str]:
        if fits(word):
            return [word]
        out, cur = [], ""
        for ch in word:  # the longest head that fits, preferring a break after punctuation
            if cur and not fits(cur + ch):
                cut = max(cur.rfind(p) for p in ",:-)")
                if 0 <= cut < len(cur) - 1:
                    out.append(cur[:cut + 1])
                    cur = cur[cut + 1:]
                else:
                    out.append(cur)
                    cur = ""
            cur += ch
        return out + [cur] if cur else out

    lines: list[str] = []
    cur = ""
    for word in text.split():
        first, *rest = pieces(word)
        if cur and fits(cur + " " + first):
            cur += " " + first
        else:
            if cur:
                lines.append(cur)
            cur = first
        for piece in rest:  # the rest of a word too wide for one line: each piece on a line of its own
            lines.append(cur)
            cur = piece
    if cur:
        lines.append(cur)
    return lines or [""]
