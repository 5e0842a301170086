"""`--plot FILE.png`: one figure, one panel per suite (normalization gets two: N alone, and N+L+V shaded).

Horizontal bars (many methods), median with min-max whiskers, log scale where the values span a lot.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np


def _hbars(ax, rows: list[str], series: dict[str, dict[str, tuple[float, float, float]]], xlabel: str,
           title: str, log: bool = True):
    """rows: y labels (top to bottom); series: name -> {row: (median, min, max)}."""
    names = list(series)
    h = 0.8 / max(1, len(names))
    y = np.arange(len(rows))[::-1]
    cmap = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]
    vals = []
    for i, name in enumerate(names):
        med, lo, hi, yy = [], [], [], []
        for j, row in enumerate(rows):
            if row in series[name]:
                m, a, b = series[name][row]
                med.append(m); lo.append(m - a); hi.append(b - m); yy.append(y[j] + (len(names) / 2 - i - 0.5) * h)
        if med:
            ax.barh(yy, med, height=h, xerr=[lo, hi], color=cmap[i % len(cmap)], label=name,
                    error_kw={"elinewidth": 0.8, "capsize": 1.5, "ecolor": "#333"})
            vals += med
    ax.set_yticks(y)
    ax.set_yticklabels(rows, fontsize=7)
    ax.set_title(title, fontsize=9)
    if log and vals and max(vals) / max(min(vals), 1e-12) > 4:
        from matplotlib.ticker import FuncFormatter, LogLocator

        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _p: f"{v:g}"))
        ax.xaxis.set_minor_formatter(FuncFormatter(lambda v, _p: ""))
        xlabel += " (log scale)"
    ax.set_xlabel(xlabel)
    ax.grid(axis="x", which="both", alpha=0.3)
    if len(names) > 1:
        ax.legend(fontsize=7, loc="best")
    ax.set_ylim(-0.6, len(rows) - 0.4)


def _short(label: str) -> str:
    return (label.replace("binary:", "bin ").replace("equal-angle:", "eq-ang ").replace(",tail=", " ")
            .replace(",divisor=", " ").replace("per-point", "pp"))


def plot_report(report: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    S = report["suites"]
    panels = []
    if "normalization" in S and S["normalization"]["cases"]:
        cases = S["normalization"]["cases"]
        for nvec, shade, what in ((1, False, "N only, unit vectors"), (3, True, "N+L+V, unit vectors + lighting")):
            sel = [c for c in cases if c["nvec"] == nvec and c["shade"] == shade]
            if sel:
                panels.append(("norm", f"normalization: {what} (1 thread)", sel))
    for name in ("frame", "threads", "peer"):
        if name in S and S[name].get("cases"):
            panels.append((name, name, S[name]["cases"]))
    if not panels:
        fig, ax = plt.subplots(figsize=(6, 2))
        ax.text(0.5, 0.5, "no results", ha="center")
        fig.savefig(path, dpi=100)
        plt.close(fig)
        return Path(path)

    heights = []
    for kind, _t, sel in panels:
        nrows = len({c["label"] for c in sel}) if kind in ("norm", "frame") else len({c["group"] for c in sel})
        heights.append(max(2.2, 0.22 * nrows * (1.6 if kind == "norm" else 1.2) + 1.2))
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, sum(heights)),
                             gridspec_kw={"height_ratios": heights}, squeeze=False)
    for ax, (kind, title, sel) in zip(axes[:, 0], panels):
        if kind == "norm":
            rows = list(dict.fromkeys(_short(c["label"]) for c in sel))
            series: dict = {}
            for c in sel:
                series.setdefault(c["batch"], {})[_short(c["label"])] = (c["median"], c["min"], c["max"])
            _hbars(ax, rows, series, "ns per pixel", title)
        elif kind == "frame":
            rows = list(dict.fromkeys(c["label"] for c in sel))
            series = {}
            for c in sel:
                series.setdefault(f"{c['scene']} {c['size']}", {})[c["label"]] = (c["median"], c["min"], c["max"])
            _hbars(ax, rows, series, "ms per frame", "frame: all threads, whole render() minus mesh load")
        elif kind == "threads":
            rows = list(dict.fromkeys(c["group"] for c in sel))
            series = {}
            for c in sel:
                r = c["ratios"].get("t1")
                if r:
                    series.setdefault(f"{c['threads']} threads", {})[c["group"]] = (r["median"], r["min"], r["max"])
            _hbars(ax, rows, series, "speed-up vs 1 thread (paired per round)", "threads", log=False)
        else:
            rows = list(dict.fromkeys(f"{c['scene']} {c['size']}" for c in sel))
            series = {}
            for c in sel:
                series.setdefault(c["label"], {})[f"{c['scene']} {c['size']}"] = (c["median"], c["min"], c["max"])
            _hbars(ax, rows, series, "ms per frame", "peer: OpenGL llvmpipe vs shadelab phong, same threads")
    m = report["machine"]
    fig.suptitle(f"shadelab bench: {m['cpu_model']}, {m['cores']} cores, numba {m['numba_version']}, {m['date'][:10]}"
                 f"{' (quick)' if report['config']['quick'] else ''}", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
