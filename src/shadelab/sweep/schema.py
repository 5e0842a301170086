"""The sweep's results table: its columns, their types and meanings, and the key that names a row.

One row per mesh x view x size x method. The schema is fixed (a method's parameters are columns
`param_<name>` for every parameter of every registered method), so every part file of a results folder,
ok rows and error rows alike, has the same columns and a later `--resume` can append to it.
"""
from __future__ import annotations

import pyarrow as pa

#: (name, type, meaning) of every column but the method parameters, in table order.
BASE_COLUMNS: tuple[tuple[str, pa.DataType, str], ...] = (
    ("mesh", pa.string(), "the mesh file, absolute path as the workers opened it"),
    ("mesh_name", pa.string(), "the mesh file's name"),
    ("mesh_hash", pa.string(), "SHA-256 of the mesh file's bytes"),
    ("faces", pa.int64(), "triangles after loading (degenerate ones dropped)"),
    ("views", pa.int32(), "views of the sweep (the directions depend on it)"),
    ("view", pa.int32(), "this view's index, 0..views-1"),
    ("view_x", pa.float64(), "view direction from the box centre towards the eye, x"),
    ("view_y", pa.float64(), "view direction, y (up)"),
    ("view_z", pa.float64(), "view direction, z"),
    ("size", pa.int32(), "image width = height, pixels"),
    ("method", pa.string(), "the method's full spec (every parameter written out)"),
    ("method_name", pa.string(), "the method's name"),
    ("reference", pa.string(), "the method it is compared against"),
    ("pixels_shaded", pa.int64(), "pixels the method's frame shaded"),
    ("empty", pa.bool_(), "true: nothing of the mesh was visible (0 pixels shaded), so the accuracy figures "
                          "cover no pixel (null: the task failed)"),
    ("pixels", pa.int64(), "pixels covered in both frames (shadelab.compare)"),
    ("coverage_mismatch", pa.int64(), "pixels covered in one frame only"),
    ("angle_max_deg", pa.float64(), "largest normal angle against the reference, degrees (null: no normals)"),
    ("angle_mean_deg", pa.float64(), "mean normal angle, degrees"),
    ("angle_p99_deg", pa.float64(), "99th percentile of the normal angle, degrees"),
    ("level_max", pa.int64(), "largest 8-bit channel difference, levels"),
    ("level_mean", pa.float64(), "mean 8-bit channel difference, levels"),
    ("level_p99", pa.float64(), "99th percentile of the per-pixel largest difference, levels"),
    ("frac_over_1", pa.float64(), "fraction of compared pixels more than 1 level off"),
    ("frac_over_2", pa.float64(), "fraction more than 2 levels off"),
    ("frac_over_8", pa.float64(), "fraction more than 8 levels off"),
    ("psnr_db", pa.float64(), "PSNR over the whole image, dB (inf: identical)"),
    ("warm_ms", pa.float64(), "a second frame of the method, warm kernels (stats.seconds.total), ms"),
    ("first_ms", pa.float64(), "the first frame (kernel compilation or cache loading in a fresh worker), ms"),
    ("ns_per_pixel", pa.float64(), "warm_ms per shaded pixel, ns"),
    ("method_ns_per_pixel", pa.float64(), "the method's own thread time in the warm frame (fill, normalisation, "
                                          "lighting; measured in the band kernel) per shaded pixel, ns"),
    ("load_ms", pa.float64(), "loading the mesh in this task, ms"),
    ("task_seconds", pa.float64(), "the whole task on its worker (load, every frame, comparisons), s"),
    ("task_cpu_seconds", pa.float64(), "the worker process's CPU time in the task (what other load on the "
                                       "machine does not add to), s"),
    ("worker", pa.string(), "the Dask worker's address"),
    ("worker_pid", pa.int64(), "the worker's process id"),
    ("host", pa.string(), "the worker's host name"),
    ("shadelab_version", pa.string(), "shadelab's version on the worker"),
    ("finished_at", pa.timestamp("ms", tz="UTC"), "when the task finished"),
    ("error", pa.string(), "why the task failed (null: it did not)"),
)

#: The columns that name a row: a row with the same key is the same measurement.
KEY = ("mesh", "views", "view", "size", "reference", "method")

#: The accuracy columns, exactly the keys of `shadelab.compare`.
ACCURACY = ("pixels", "coverage_mismatch", "angle_max_deg", "angle_mean_deg", "angle_p99_deg", "level_max",
            "level_mean", "level_p99", "frac_over_1", "frac_over_2", "frac_over_8", "psnr_db")


def param_columns() -> list[tuple[str, pa.DataType, str]]:
    """`param_<name>` for every parameter of every registered method: int64 for integers (null for a word
    such as k=auto: the method column has it), float64 for floats (binary's budget), string for choices (a
    name used by two methods with different kinds is a string)."""
    from ..spans import METHODS

    kinds: dict[str, set[str]] = {}
    for m in METHODS.values():
        for p in m.params:
            kinds.setdefault(p.name, set()).add(p.kind)
    return [(f"param_{name}", pa.int64() if k == {"int"} else pa.float64() if k == {"float"} else pa.string(),
             f"the method's parameter {name} (null: it has none)") for name, k in kinds.items()]


def columns() -> list[tuple[str, pa.DataType, str]]:
    """Every column, parameters after `method_name`."""
    cols = list(BASE_COLUMNS)
    at = [c[0] for c in cols].index("method_name") + 1
    return cols[:at] + param_columns() + cols[at:]


def results_schema() -> pa.Schema:
    return pa.schema([pa.field(name, typ) for name, typ, _ in columns()])


def method_columns(spec) -> dict:
    """The method columns of a row: `method`, `method_name` and its `param_<name>` values."""
    from ..spans.registry import parse_method

    s = parse_method(spec)
    kinds = {p.name: p.kind for p in s.info.params}
    return {"method": str(s), "method_name": s.name,
            **{f"param_{k}": None if kinds[k] == "int" and isinstance(v, str) else v for k, v in s.params.items()}}
