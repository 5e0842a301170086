"""Heat maps of per-pixel errors: one colouring (`HeatScale.colour`) for the report's PNGs and the
animations' error tiles, and `heatmap_png`, which draws those very colours with a labelled colour bar
(matplotlib, Agg canvas, no pyplot state).

    scale = HeatScale.linear(16)                 # 0..16 levels, inferno
    rgb = scale.colour(levels, outside=~mask)    # (H, W, 3) uint8: what the PNG and the video show
    png = heatmap_png(levels, "title", "8-bit levels", scale=scale, outside=~mask)

`HeatScale.log_degrees(top)` is the angle maps' logarithmic scale: 0.01 deg to a power of ten, so an error
of a tenth of a degree is two decades above the floor and 5 deg stands out from 0.5 deg.
"""
from __future__ import annotations

import functools
import io
import math
from dataclasses import dataclass

import numpy as np

#: Pixels that neither frame covers are drawn in this colour (not as zero error), so the silhouette shows.
OUTSIDE = "#d9dde3"
#: The logarithmic angle scale starts here (degrees); smaller errors, 0 included, take its lowest colour.
LOG_FLOOR_DEG = 0.01


@dataclass(frozen=True)
class HeatScale:
    """A colour map and a normalisation (linear 0..vmax, or logarithmic vmin..vmax)."""

    vmin: float
    vmax: float
    log: bool = False
    cmap: str = "inferno"

    @classmethod
    def linear(cls, vmax: float, cmap: str = "inferno") -> HeatScale:
        return cls(0.0, float(vmax), False, cmap)

    @classmethod
    def for_values(cls, values: np.ndarray, min_vmax: float = 1.0, cmap: str = "inferno") -> HeatScale:
        """Linear 0..largest finite value, but at least `min_vmax` (an all-zero map stays the lowest
        colour instead of being stretched)."""
        v = np.asarray(values, dtype=np.float64)
        fin = v[np.isfinite(v)]
        return cls.linear(max(float(fin.max()) if fin.size else 0.0, min_vmax), cmap)

    @classmethod
    def log_degrees(cls, top: float, cmap: str = "viridis") -> HeatScale:
        """Logarithmic from LOG_FLOOR_DEG to the power of ten at or above `top` (at least 1 deg)."""
        t = max(float(top) if math.isfinite(top) else 1.0, 1.0)
        return cls(LOG_FLOOR_DEG, 10.0 ** math.ceil(math.log10(t) - 1e-9), True, cmap)

    def norm(self):
        from matplotlib.colors import LogNorm, Normalize

        return LogNorm(self.vmin, self.vmax) if self.log else Normalize(self.vmin, self.vmax)

    def colormap(self):
        return _colormap(self.cmap)

    def colour(self, values: np.ndarray, outside: np.ndarray | None = None) -> np.ndarray:
        """(H, W, 3) uint8 colours of `values` (H, W); NaN and `outside` pixels light grey. Integer maps
        (8-bit levels) go through a table of the same colours, built once per call."""
        cm = self.colormap()
        v = np.asarray(values)
        if v.dtype.kind in "iu" and not self.log and v.size:
            lo = min(int(v.min()), 0)
            table = cm(self.norm()(np.arange(lo, int(v.max()) + 1, dtype=np.float64)), bytes=True)[:, :3]
            rgb = table[v.astype(np.int64) - lo]
        else:
            f = np.array(v, dtype=np.float64)
            if self.log:
                f = np.where(np.isfinite(f), np.maximum(f, self.vmin), f)  # 0 and tiny errors: lowest colour
            rgb = cm(self.norm()(np.ma.masked_invalid(f)), bytes=True)[..., :3]
        if outside is not None:
            rgb[outside] = _outside_rgb()
        return np.ascontiguousarray(rgb, dtype=np.uint8)

    def tick_labels(self) -> list[tuple[float, str]]:
        """(value, label) of the colour bar's ticks: each decade on a log scale."""
        if not self.log:
            return []
        out = []
        e = round(math.log10(self.vmin))
        while 10.0 ** e <= self.vmax * (1 + 1e-9):
            out.append((10.0 ** e, f"{10.0 ** e:g}°"))
            e += 1
        return out


@functools.lru_cache(maxsize=8)
def _colormap(name: str):
    """matplotlib's colour map `name`, NaN drawn as OUTSIDE (made once: an animation colours every frame)."""
    import matplotlib as mpl

    return mpl.colormaps[name].with_extremes(bad=OUTSIDE)


@functools.lru_cache(maxsize=1)
def _outside_rgb() -> np.ndarray:
    from matplotlib.colors import to_rgb

    return np.round(np.array(to_rgb(OUTSIDE)) * 255).astype(np.uint8)


def heatmap_rgb(values: np.ndarray, *, outside: np.ndarray | None = None, scale: HeatScale | None = None,
                min_vmax: float = 1.0, cmap: str = "inferno") -> tuple[np.ndarray, HeatScale]:
    """The (H, W, 3) uint8 colours `heatmap_png` draws for these arguments, and the scale they use
    (default `HeatScale.for_values` of the pixels not `outside`)."""
    v = np.asarray(values)
    if scale is None:
        scale = HeatScale.for_values(np.where(outside, np.nan, v) if outside is not None else v, min_vmax, cmap)
    return scale.colour(v, outside), scale


def heatmap_png(values: np.ndarray, title: str, unit: str, *, outside: np.ndarray | None = None,
                scale: HeatScale | None = None, min_vmax: float = 1.0, cmap: str = "inferno") -> bytes:
    """PNG bytes of `heatmap_rgb(values, ...)` with a colour bar labelled `unit` (each decade labelled on a
    log scale). NaN and `outside` pixels are drawn light grey."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.cm import ScalarMappable
    from matplotlib.figure import Figure

    rgb, scale = heatmap_rgb(values, outside=outside, scale=scale, min_vmax=min_vmax, cmap=cmap)
    h, w = rgb.shape[:2]
    fig = Figure(figsize=(5.4, max(2.5, 4.6 * h / max(w, 1))), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.imshow(rgb, interpolation="nearest")
    ax.set_xticks([])
    ax.set_yticks([])
    for s in ax.spines.values():
        s.set_visible(False)
    ax.set_title(title, fontsize=10, loc="left")
    sm = ScalarMappable(norm=scale.norm(), cmap=scale.colormap())
    cb = fig.colorbar(sm, ax=ax, fraction=0.046, pad=0.03, extend="min" if scale.log else "neither")
    ticks = scale.tick_labels()
    if ticks:
        cb.set_ticks([t for t, _ in ticks], labels=[s for _, s in ticks])
        cb.minorticks_off()
    cb.set_label(unit, fontsize=9)
    cb.ax.tick_params(labelsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()
