"""`shadelab sweep`: every method's accuracy and speed over whole mesh collections, on Dask.

    from shadelab.sweep import run_sweep, read_results, write_report
    summary = run_sweep(["meshes/"], "gouraud,phong-scalar,binary:k=2", sizes="256,512", views=12,
                        output="results.parquet")
    table = read_results("results.parquet")      # a pyarrow Table, one row per mesh x view x size x method
    write_report(table, "report/")               # plots and index.html

Modules: `plan` (meshes, sizes, views -> tasks), `task` (one task on a worker), `cluster` (LocalCluster or
a scheduler address), `store` (the Parquet results folder, resume), `runner` (tasks through Dask into the
store), `schema` (the table's columns), `summary` (the table per method and mesh), `plots` (the figures),
`report` (the HTML page).
"""
from __future__ import annotations

_LAZY = {"run_sweep": "runner", "SweepSummary": "runner", "SweepInterrupted": "runner",
         "read_results": "store", "write_report": "report", "Task": "plan", "run_task": "task"}


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module 'shadelab.sweep' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)


__all__ = sorted(_LAZY)
