"""A results table boiled down for the report: per method (the summary table, the Pareto front), per
method x mesh (the spread over meshes, the worst meshes) and the failures.

Group-bys are pyarrow's (imported on use: the CLI reads this module's constants at start-up); a mesh's
error under a method is its worst over the sweep's views and sizes.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ShadelabError

if TYPE_CHECKING:
    import pyarrow as pa

#: The error figure of the report's plots unless one is asked for (every method has it, Gouraud too).
DEFAULT_METRIC = "level_max"

#: Error figures a report may rank by (lower is better for each).
ERROR_METRICS = ("angle_max_deg", "angle_mean_deg", "angle_p99_deg", "level_max", "level_mean", "level_p99",
                 "frac_over_1", "frac_over_2", "frac_over_8")

#: The summary table: (column, aggregation over the method's rows, header, format, tooltip).
SUMMARY = (
    ("angle_max_deg", "max", "angle max °", "{:.3f}", "largest normal angle error over every row"),
    ("angle_mean_deg", "mean", "angle mean °", "{:.4f}", "mean of the rows' mean angle errors"),
    ("angle_p99_deg", "max", "angle p99 ° (worst)", "{:.3f}", "largest 99th percentile of a row"),
    ("level_max", "max", "level max", "{:d}", "largest 8-bit channel difference over every row"),
    ("level_p99", "mean", "level p99 (mean)", "{:.2f}", "mean of the rows' 99th percentiles"),
    ("frac_over_1", "mean", "> 1 level", "{:.3%}", "mean fraction of pixels more than 1 level off"),
    ("frac_over_8", "mean", "> 8 levels", "{:.3%}", "mean fraction of pixels more than 8 levels off"),
    ("psnr_db", "min", "PSNR min dB", "{:.2f}", "worst PSNR of a row (inf: identical everywhere)"),
    ("warm_ms", "approximate_median", "frame ms (median)", "{:.2f}", "median warm frame time"),
    ("ns_per_pixel", "approximate_median", "frame ns / px (median)", "{:.1f}", "median warm frame time per shaded pixel"),
    ("method_ns_per_pixel", "approximate_median", "method ns / px (median)", "{:.1f}",
     "median of the method's own thread time (fill, normalise, light) per shaded pixel, inside the frame"),
)


@dataclass
class SweepStats:
    metric: str
    rows: int
    failed_rows: int
    meshes: list[str]                                  # labels, relative to the meshes' common folder
    methods: list[str]                                 # in the order of first appearance
    sizes: list[int]
    views: list[int]
    references: list[str]
    summary: list[dict]                                # per method: SUMMARY columns, rows, meshes, failed
    per_mesh: dict[str, dict[str, float]] = field(default_factory=dict)  # method -> mesh label -> worst
    params: dict[str, dict] = field(default_factory=dict)                # method -> name and parameters
    failures: list[dict] = field(default_factory=list)                   # mesh, error, rows
    empty: list[dict] = field(default_factory=list)      # mesh, view, size, methods: views showing nothing
    pareto: list[str] = field(default_factory=list)


def check_metric(metric: str) -> str:
    if metric not in ERROR_METRICS:
        raise ShadelabError(f"--metric: must be one of {', '.join(ERROR_METRICS)}, got {metric!r}")
    return metric


def mesh_labels(paths: list[str]) -> dict[str, str]:
    """Each mesh path relative to the folder all of them share (their names when that is all they share)."""
    if not paths:
        return {}
    try:
        root = os.path.commonpath([os.path.dirname(p) for p in paths])
    except ValueError:
        root = ""
    if root == os.path.dirname(root):  # they share only the file system's root: keep whole paths
        root = ""
    return {p: os.path.relpath(p, root) if root else p for p in paths}


def column(t: "pa.Table", name: str) -> np.ndarray:
    return t.column(name).to_numpy(zero_copy_only=False)


def unique_in_order(values) -> list:
    return list(dict.fromkeys(values))


def pareto_front(points: dict[str, tuple[float, float]]) -> list[str]:
    """Names whose (cost, error) no other point beats in both (ties in both kept), cheapest first."""
    ok = {k: v for k, v in points.items() if all(math.isfinite(x) for x in v)}
    front = []
    best = math.inf
    for name, (cost, err) in sorted(ok.items(), key=lambda kv: (kv[1][0], kv[1][1])):
        if err < best:
            front.append(name)
            best = err
    return front


def summarize(table: "pa.Table", metric: str = DEFAULT_METRIC) -> SweepStats:
    import pyarrow.compute as pc

    check_metric(metric)
    if table.num_rows == 0:
        raise ShadelabError("results: the table has no rows")
    failed = pc.is_valid(table.column("error"))
    ok = table.filter(pc.invert(failed))
    bad = table.filter(failed)
    labels = mesh_labels(unique_in_order(column(table, "mesh").tolist()))
    methods = unique_in_order(column(table, "method").tolist())

    aggs = [(c, a) for c, a, *_ in SUMMARY] + [("mesh", "count_distinct"), ("method", "count")]
    by_method = {}
    if ok.num_rows:
        g = ok.group_by("method", use_threads=False).aggregate(aggs).to_pylist()
        by_method = {r["method"]: r for r in g}
    fails = {}
    if bad.num_rows:
        fails = {r["method"]: r["method_count"] for r in
                 bad.group_by("method", use_threads=False).aggregate([("method", "count")]).to_pylist()}
    summary = []
    for m in methods:
        r = by_method.get(m, {})
        row = {"method": m, "rows": r.get("method_count", 0), "meshes": r.get("mesh_count_distinct", 0),
               "failed": fails.get(m, 0)}
        for c, a, *_ in SUMMARY:
            row[c] = r.get(f"{c}_{a}")
        summary.append(row)

    per_mesh: dict[str, dict[str, float]] = {m: {} for m in methods}
    if ok.num_rows:
        worst = ok.group_by(["method", "mesh"], use_threads=False).aggregate([(metric, "max")])
        for m, mesh, v in zip(column(worst, "method"), column(worst, "mesh"), column(worst, f"{metric}_max")):
            if v is not None and not (isinstance(v, float) and math.isnan(v)):
                per_mesh[m][labels[mesh]] = float(v)

    params = {}
    pcols = [c for c in table.column_names if c.startswith("param_")]
    first = table.group_by("method", use_threads=False).aggregate(
        [("method_name", "first")] + [(c, "first") for c in pcols]).to_pylist()
    for r in first:
        params[r["method"]] = {"name": r["method_name_first"],
                               **{c[6:]: r[f"{c}_first"] for c in pcols if r[f"{c}_first"] is not None}}

    failures = []
    if bad.num_rows:
        g = bad.group_by(["mesh", "error"], use_threads=False).aggregate([("method", "count")]).to_pylist()
        failures = [{"mesh": labels[r["mesh"]], "error": r["error"], "rows": r["method_count"]} for r in g]

    empty = []
    if ok.num_rows:  # by pixels_shaded, not the `empty` column: results written before it have none
        blank = ok.filter(pc.equal(ok.column("pixels_shaded"), 0))
        if blank.num_rows:
            g = blank.group_by(["mesh", "view", "size"], use_threads=False).aggregate([("method", "count")])
            empty = sorted(({"mesh": labels[r["mesh"]], "view": r["view"], "size": r["size"],
                             "methods": r["method_count"]} for r in g.to_pylist()),
                           key=lambda r: (r["mesh"], r["size"], r["view"]))

    stats = SweepStats(
        metric=metric, rows=table.num_rows, failed_rows=bad.num_rows, meshes=list(labels.values()),
        methods=methods, sizes=sorted(set(column(table, "size").tolist())),
        views=sorted(set(column(table, "views").tolist())),
        references=unique_in_order(column(table, "reference").tolist()), summary=summary, per_mesh=per_mesh,
        params=params, failures=failures, empty=empty)
    stats.pareto = pareto_front({r["method"]: (r["method_ns_per_pixel"], median_error(stats, r["method"]))
                                 for r in summary if r.get("method_ns_per_pixel") is not None
                                 and median_error(stats, r["method"]) is not None})
    return stats


def median_error(stats: SweepStats, method: str) -> float | None:
    """The median over meshes of the mesh's worst `stats.metric` under `method`."""
    v = list(stats.per_mesh.get(method, {}).values())
    return float(np.median(v)) if v else None
