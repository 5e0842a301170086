"""A rendered frame: the numpy arrays a user gets back, and the 8-bit conversion of SCENE.md."""
from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

_F255 = np.float32(255.0)
_HALF = np.float32(0.5)


def to_rgb8(color: np.ndarray) -> np.ndarray:
    """round(clamp(c, 0, 1) * 255) per channel, in float32 as GL does (0.3 -> 77, not 76)."""
    c = np.clip(np.asarray(color, dtype=np.float32), np.float32(0.0), np.float32(1.0))
    return np.floor(c * _F255 + _HALF).astype(np.uint8)


@dataclass
class Frame:
    """One rendered image and what was measured while making it.

    color:  (H, W, 3) float32 linear RGB, clamped to [0, 1], background where nothing is drawn.
    depth:  (H, W) float32 window depth in [0, 1], 1.0 where empty.
    mask:   (H, W) bool, True where a triangle covers the pixel.
    normal: (H, W, 3) float32 unit normals used for shading (methods that interpolate normals), else 0.
    stats:  counts and per-stage seconds (see README).
    """

    color: np.ndarray
    depth: np.ndarray
    mask: np.ndarray
    normal: np.ndarray
    method: str = "phong"
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def width(self) -> int:
        return int(self.color.shape[1])

    @property
    def height(self) -> int:
        return int(self.color.shape[0])

    def rgb8(self) -> np.ndarray:
        """(H, W, 3) uint8 image by the 8-bit rule of SCENE.md."""
        return to_rgb8(self.color)

    def save(self, path: str | Path) -> Path:
        """Write the frame as an RGB PNG and return the path."""
        from PIL import Image

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(self.rgb8()).save(path, format="PNG")
        return path

    def _repr_png_(self) -> bytes:
        """Jupyter shows a Frame as its image."""
        from PIL import Image

        buf = io.BytesIO()
        Image.fromarray(self.rgb8()).save(buf, format="PNG")
        return buf.getvalue()

    def __repr__(self) -> str:
        return f"Frame(method={self.method!r}, size={self.width}x{self.height}, pixels={int(self.mask.sum())})"
