"""Heat maps of per-pixel errors as PNGs with a colour bar (matplotlib, Agg canvas, no pyplot state)."""
from __future__ import annotations

import io

import numpy as np

#: Pixels that neither frame covers are drawn in this colour (not as zero error), so the silhouette shows.
OUTSIDE = "#d9dde3"


def heatmap_png(values: np.ndarray, title: str, unit: str, *, outside: np.ndarray | None = None,
                vmax: float | None = None, min_vmax: float = 1.0, cmap: str = "inferno") -> bytes:
    """PNG bytes of `values` (H, W) with a colour bar labelled `unit`, scaled 0..vmax.

    vmax defaults to the largest finite value but at least `min_vmax` (so an all-zero map stays the
    bar's lowest colour instead of being stretched). NaN and `outside` pixels are drawn light grey.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    import matplotlib as mpl

    v = np.array(values, dtype=np.float64)
    if outside is not None:
        v[outside] = np.nan
    finite = v[np.isfinite(v)]
    top = float(finite.max()) if finite.size else 0.0
    if vmax is None:
        vmax = max(top, min_vmax)
    h, w = v.shape
    aspect = h / max(w, 1)
    fig = Figure(figsize=(5.4, max(2.5, 4.6 * aspect)), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    cm = mpl.colormaps[cmap].with_extremes(bad=OUTSIDE)
    im = ax.imshow(np.ma.masked_invalid(v), cmap=cm, vmin=0.0, vmax=vmax, interpolation="nearest")
    ax.set_xticks([])
    ax.set_yticks([])
    for s in ax.spines.values():
        s.set_visible(False)
    ax.set_title(title, fontsize=10, loc="left")
    cb = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03)
    cb.set_label(unit, fontsize=9)
    cb.ax.tick_params(labelsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()
