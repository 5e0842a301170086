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
