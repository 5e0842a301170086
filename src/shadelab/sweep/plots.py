"""The sweep report's figures as PNG bytes (matplotlib, Agg canvas, no pyplot state):

- error against k per method family (a family: one method name with its other parameters fixed), the
  median over meshes and the spread from the best to the worst mesh; methods without k as dashed lines;
- speed against error, one point per method (its colour and marker named in the legend), the Pareto
  front marked;
- the worst meshes of each method.
"""
from __future__ import annotations

import io

import numpy as np

from ..tables import method_label
from .summary import SweepStats, median_error

COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
          "#7f7f7f", "#bcbd22"]

#: The Pareto front's line and the rings round its points: a colour no point has (COLORS holds a red,
#: which the front, then drawn dark orange, was mistaken for), named in the title and the report's caption.
FRONT_COLOR, FRONT_COLOR_NAME = "#000000", "black"
assert FRONT_COLOR not in COLORS

#: What the speed figure's x axis shows, for its label and the report's caption (one text, so they agree).
SPEED_QUANTITY = "the method's own time (fill, normalise, light) per shaded pixel inside the frame"

#: Axis labels of the error figures.
METRIC_LABELS = {
    "angle_max_deg": "largest normal angle error (°)", "angle_mean_deg": "mean normal angle error (°)",
    "angle_p99_deg": "99th percentile normal angle error (°)", "level_max": "largest 8-bit error (levels)",
    "level_mean": "mean 8-bit error (levels)", "level_p99": "99th percentile 8-bit error (levels)",
    "frac_over_1": "fraction of pixels > 1 level off", "frac_over_2": "fraction of pixels > 2 levels off",
    "frac_over_8": "fraction of pixels > 8 levels off",
}


def _figure(w: float, h: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    return buf.getvalue()


def families(stats: SweepStats) -> dict[str, list[tuple[int, str]]]:
    """Family label -> [(k, method)] sorted by k, for the methods with a parameter k."""
    out: dict[str, list[tuple[int, str]]] = {}
    for m in stats.methods:
        p = stats.params.get(m, {})
        if "k" not in p:
            continue
        rest = ",".join(f"{k}={v}" for k, v in p.items() if k not in ("name", "k"))
        out.setdefault(p["name"] + (f" {rest}" if rest else ""), []).append((int(p["k"]), m))
    return {f: sorted(v) for f, v in out.items()}


def error_vs_k_png(stats: SweepStats) -> bytes | None:
    """None when no method of the sweep has a k."""
    fig = error_vs_k_figure(stats)
    return None if fig is None else _png(fig)


def error_vs_k_figure(stats: SweepStats):
    """The figure of `error_vs_k_png`: its x ticks are exactly the sweep's k values (integers; with one k
    the axis spans k - 1 .. k + 1, not matplotlib's 1.9 .. 2.1)."""
    fams = families(stats)
    if not fams:
        return None
    fig = _figure(7.4, 4.6)
    ax = fig.add_subplot(1, 1, 1)
    for i, (fam, items) in enumerate(fams.items()):
        ks, med, lo, hi = [], [], [], []
        for k, m in items:
            v = np.asarray(list(stats.per_mesh.get(m, {}).values()), float)
            if v.size:
                ks.append(k)
                med.append(np.median(v))
                lo.append(v.min())
                hi.append(v.max())
        if not ks:
            continue
        c = COLORS[i % len(COLORS)]
        ax.plot(ks, med, "o-", color=c, label=fam, lw=1.6, ms=4)
        ax.fill_between(ks, lo, hi, color=c, alpha=0.15, lw=0)
    flat = [m for m in stats.methods if "k" not in stats.params.get(m, {}) and median_error(stats, m) is not None]
    for j, m in enumerate(flat):
        ax.axhline(median_error(stats, m), color=COLORS[(len(fams) + j) % len(COLORS)], ls="--", lw=1, label=m)
    ks = sorted({k for items in fams.values() for k, _ in items})
    ax.set_xticks(ks)
    ax.set_xlim(ks[0] - 0.5 if len(ks) > 1 else ks[0] - 1, ks[-1] + 0.5 if len(ks) > 1 else ks[0] + 1)
    ax.set_xlabel("k (segments of 2^k pixels)")
    ax.set_ylabel(METRIC_LABELS[stats.metric] + ", worst view of a mesh")
    ax.set_title("Error against k: median over meshes, band from best to worst mesh", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return fig


#: Marker shapes of the speed figure (with COLORS: a distinct look for up to 70 methods).
MARKERS = "osD^vP*"


def speed_vs_error_png(stats: SweepStats) -> bytes | None:
    """None when no method has both a speed and an error."""
    fig = speed_vs_error_figure(stats)
    return None if fig is None else _png(fig)


def speed_vs_error_figure(stats: SweepStats):
    """The figure of `speed_vs_error_png`. Each method has its own colour and marker, named in a legend
    below the axes: method names written beside their points ran past the plot area and over each other
    where points lie close (matplotlib has no label placement of its own). The speed is the method's own
    time inside the frame (`method_ns_per_pixel`), not the frame's, which mostly measures the rasterizer."""
    pts = {r["method"]: (r.get("method_ns_per_pixel"), median_error(stats, r["method"])) for r in stats.summary}
    pts = {m: v for m, v in pts.items() if v[0] is not None and v[1] is not None}
    if not pts:
        return None
    fig = _figure(7.4, 4.8)
    ax = fig.add_subplot(1, 1, 1)
    front = [pts[m] for m in stats.pareto if m in pts]
    if len(front) > 1:
        fx, fy = zip(*front)
        ax.step(fx, fy, where="post", color=FRONT_COLOR, lw=1.2, alpha=0.8, label="Pareto front", zorder=1)
    for i, (m, (x, y)) in enumerate(pts.items()):
        on = m in stats.pareto
        ax.plot([x], [y], MARKERS[(i // len(COLORS)) % len(MARKERS)], ms=8 if on else 6,
                color=COLORS[i % len(COLORS)], mec=FRONT_COLOR if on else "none", mew=1.6, ls="none",
                label=method_label(m) + (" (Pareto)" if on else ""), zorder=2)
    ax.set_xlabel(f"{SPEED_QUANTITY}, median (ns)")
    ax.set_ylabel(METRIC_LABELS[stats.metric] + ", median over meshes")
    ax.set_title(f"Speed against error (lower left is better; Pareto front in {FRONT_COLOR_NAME})", fontsize=10)
    ax.grid(alpha=0.3)
    ax.margins(0.08)
    wide = max(len(method_label(m)) for m in pts) > 36
    ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=1 if wide else 2, frameon=False)
    return fig


def worst_meshes_png(stats: SweepStats, top: int = 5) -> bytes | None:
    """Small multiples: each method's `top` worst meshes. None when no method has an error figure."""
    methods = [m for m in stats.methods if stats.per_mesh.get(m) and max(stats.per_mesh[m].values()) > 0]
    if not methods:
        return None
    cols = 2 if len(methods) > 1 else 1
    rows = (len(methods) + cols - 1) // cols
    fig = _figure(7.6, 1.0 + 1.55 * rows)
    for i, m in enumerate(methods):
        ax = fig.add_subplot(rows, cols, i + 1)
        worst = sorted(stats.per_mesh[m].items(), key=lambda kv: -kv[1])[:top]
        names = [n if len(n) <= 28 else "…" + n[-27:] for n, _ in worst][::-1]
        ax.barh(range(len(worst)), [v for _, v in worst][::-1], color=COLORS[i % len(COLORS)])
        ax.set_yticks(range(len(worst)))
        ax.set_yticklabels(names, fontsize=7)
        ax.set_title(m, fontsize=8.5)
        ax.tick_params(axis="x", labelsize=7)
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle(f"Worst meshes per method: {METRIC_LABELS[stats.metric]}, worst view", fontsize=10)
    fig.tight_layout()
    return _png(fig)
