"""`write_report`: a sweep's results as figures (PNG files) and one self-contained page (`index.html`).

The page is a Jinja2 template shipped with the package (`templates/report.html.j2`, autoescaped: mesh
paths and error messages come from the user's files); the figures are embedded as data URIs and also
written beside it. Styles and the table sort are the comparison report's.
"""
from __future__ import annotations

import datetime as dt
import math
from pathlib import Path

import pyarrow as pa

from ..errors import ShadelabError
from .summary import DEFAULT_METRIC, SUMMARY, SweepStats, check_metric, summarize

TEMPLATE = "report.html.j2"


def check_report_dir(path) -> Path:
    """ShadelabError unless `path` is, or can be made as, a folder (its parent exists)."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ShadelabError(f"report {p}: exists and is not a folder")
    if not p.parent.is_dir():
        raise ShadelabError(f"report {p}: folder {p.parent} does not exist")
    return p


def _cell(v, fmt: str) -> dict:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return {"v": "", "text": "—"}
    if isinstance(v, float) and math.isinf(v):
        return {"v": "1e308" if v > 0 else "-1e308", "text": "∞" if v > 0 else "-∞"}
    return {"v": v, "text": fmt.format(int(v) if "d}" in fmt else v)}


def page_table(stats: SweepStats) -> list[dict]:
    from markupsafe import Markup, escape

    return [{"method": r["method"], "method_html": Markup(escape(r["method"]).replace(",", Markup(",<wbr>"))),
             "rows": r["rows"], "meshes": r["meshes"], "failed": r["failed"],
             "reference": r["method"] in stats.references, "pareto": r["method"] in stats.pareto,
             "cells": [_cell(r[c], fmt) for c, _, _, fmt, _ in SUMMARY]} for r in stats.summary]


def figures(stats: SweepStats) -> list[dict]:
    """(id, title, file, caption, png) of each figure the results allow."""
    from . import plots

    m = stats.metric
    out = [
        ("error-vs-k", "Error against k", plots.error_vs_k_png(stats),
         f"Each line: one method family (a method with its other parameters fixed); the point at k is the "
         f"median over meshes of a mesh's worst {m} over its views and sizes, the band runs from the best to "
         f"the worst mesh. Dashed: methods without k (the same median)."),
        ("speed-vs-error", "Speed against error", plots.speed_vs_error_png(stats),
         f"One point per method: the median of {plots.SPEED_QUANTITY} (one numba thread per worker) against "
         f"the median over meshes of the worst {m}. The Pareto front: the {plots.FRONT_COLOR_NAME} step line, "
         f"its methods ringed in {plots.FRONT_COLOR_NAME}."),
        ("worst-meshes", "Worst meshes per method", plots.worst_meshes_png(stats),
         f"Each method's five meshes with the largest {m} (worst view and size)."),
    ]
    return [{"id": i, "title": t, "file": f"{i}.png", "caption": c, "png": png} for i, t, png, c in out
            if png is not None]


def write_report(results, directory, metric: str = DEFAULT_METRIC) -> Path:
    """Write the figures and index.html for `results` (a results folder or file, or a pyarrow Table)
    into `directory` (created); return the page's path."""
    import jinja2

    from ..report.html import CSS, JS, data_uri
    from .store import read_results

    check_metric(metric)
    table = results if isinstance(results, pa.Table) else read_results(results)
    stats = summarize(table, metric)
    d = check_report_dir(directory)
    d.mkdir(exist_ok=True)
    figs = figures(stats)
    for f in figs:
        (d / f["file"]).write_bytes(f["png"])
        f["uri"] = data_uri(f["png"])
    env = jinja2.Environment(loader=jinja2.PackageLoader("shadelab.sweep", "templates"),
                             autoescape=True, undefined=jinja2.StrictUndefined)
    html = env.get_template(TEMPLATE).render(
        source="table" if isinstance(results, pa.Table) else str(results), stats=stats,
        columns=[{"header": h, "tip": tip} for _, _, h, _, tip in SUMMARY], table=page_table(stats),
        figures=figs, css=CSS, js=JS, files=[f["file"] for f in figs],
        now=dt.datetime.now().strftime("%Y-%m-%d %H:%M"))
    page = d / "index.html"
    page.write_text(html, encoding="utf-8")
    return page
