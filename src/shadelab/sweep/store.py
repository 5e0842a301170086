"""The results on disk: a Parquet dataset folder (`results.parquet/part-*.parquet`, as Dask and Spark
write one), appended to while tasks finish.

Each flush writes one new, complete part file (to a hidden temporary name, then renamed), so the folder is
readable at every moment and a killed sweep loses at most the rows of its last `flush_seconds`; no part is
ever changed once written. pyarrow, pandas, polars and DuckDB read the folder as one table. When a sweep
completes, its parts are merged into one file (`compact`); `read_results` drops the duplicates a merge cut
short by a kill could leave, keeping the newest row of each key.
"""
from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from ..errors import ShadelabError
from .schema import KEY, results_schema

PART_GLOB = "part-*.parquet"


def part_files(path: Path) -> list[Path]:
    return sorted(Path(path).glob(PART_GLOB))


def check_output(path: Path, resume: bool) -> None:
    """ShadelabError unless `path` can take this sweep's results: a new folder in an existing one, or,
    with `resume`, an earlier sweep's results folder."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ShadelabError(f"-o {p}: is a file, not a results folder (sweep results are a folder of "
                            "Parquet parts)")
    if p.is_dir() and any(p.iterdir()):
        if not resume:
            raise ShadelabError(f"-o {p}: already holds results (pass --resume to add the missing rows, or "
                                "choose another name)")
        if not part_files(p):
            raise ShadelabError(f"-o {p}: is a folder with no sweep results in it (no {PART_GLOB})")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ShadelabError(f"-o {p}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK) or (p.is_dir() and not os.access(p, os.W_OK)):
        raise ShadelabError(f"-o {p}: not writable")


def read_results(path) -> pa.Table:
    """Every row of a results folder (or a single Parquet file), one per key, in the sweep's schema."""
    p = Path(path)
    if p.is_file():
        files = [p]
    elif p.is_dir():
        files = part_files(p)
        if not files:
            raise ShadelabError(f"{p}: no sweep results in this folder (no {PART_GLOB})")
    else:
        raise ShadelabError(f"{p}: no such results file or folder")
    schema = results_schema()
    tables = []
    for f in files:
        try:
            t = pq.read_table(f)
        except (OSError, pa.ArrowException) as e:
            raise ShadelabError(f"{f}: not a readable Parquet file ({str(e).splitlines()[0]})") from None
        missing = [n for n in KEY if n not in t.column_names]
        if missing:
            raise ShadelabError(f"{f}: not sweep results (no column {missing[0]!r})")
        try:
            tables.append(conform(t, schema))
        except pa.ArrowException as e:
            raise ShadelabError(f"{f}: not sweep results ({str(e).splitlines()[0]})") from None
    return unique_rows(pa.concat_tables(tables))


def conform(t: pa.Table, schema: pa.Schema) -> pa.Table:
    """`t` with the schema's columns in its order (absent ones null), then any extra ones it has."""
    cols, fields = [], []
    for f in schema:
        if f.name in t.column_names:
            col = t.column(f.name)
            cols.append(col if col.type == f.type else col.cast(f.type))
        else:
            cols.append(pa.nulls(t.num_rows, f.type))
        fields.append(f)
    for name in t.column_names:
        if name not in schema.names:
            cols.append(t.column(name))
            fields.append(t.schema.field(name))
    return pa.Table.from_arrays(cols, schema=pa.schema(fields))


def unique_rows(t: pa.Table) -> pa.Table:
    """One row per key: the last one finished (ties: the last in the table)."""
    if t.num_rows == 0:
        return t
    t = t.append_column("_row", pa.array(range(t.num_rows), pa.int64()))
    order = t.sort_by([("finished_at", "ascending"), ("_row", "ascending")])
    order = order.set_column(order.column_names.index("_row"), "_row",
                             pa.array(range(order.num_rows), pa.int64()))
    last = order.group_by(list(KEY), use_threads=False).aggregate([("_row", "max")])
    keep = pc.sort_indices(last.column("_row_max"))
    return order.take(pc.take(last.column("_row_max"), keep)).drop_columns(["_row"])


def sorted_rows(t: pa.Table) -> pa.Table:
    return t.sort_by([("mesh", "ascending"), ("size", "ascending"), ("view", "ascending"),
                      ("method", "ascending")])


def row_keys(t: pa.Table, failed: bool) -> set[tuple]:
    """Keys of the rows that hold measurements (`failed` False) or an error (True)."""
    err = pc.is_valid(t.column("error"))
    sel = t.filter(err if failed else pc.invert(err))
    return set(zip(*(sel.column(k).to_pylist() for k in KEY)))


class ResultsWriter:
    """Rows in, part files out: `add(rows)` buffers them and a background thread writes what is buffered
    every `flush_seconds` (0: `add` writes a part itself), so no finished row waits longer than that for
    the disk, however long the next task takes; `close()` writes what is left."""

    def __init__(self, path, flush_seconds: float = 1.0):
        self.path = Path(path)
        self.flush_seconds = float(flush_seconds)
        self.schema = results_schema()
        self.rows: list[dict] = []
        self.written = 0
        self.parts = 0
        self.run_id = time.strftime("%Y%m%dT%H%M%S") + f"-{os.getpid()}"
        self.path.mkdir(exist_ok=True)
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.thread = None
        if self.flush_seconds > 0:
            self.thread = threading.Thread(target=self._flush_every, name="shadelab-sweep-writer", daemon=True)
            self.thread.start()

    def _flush_every(self) -> None:
        while not self.stop.wait(self.flush_seconds):
            self.flush()

    def add(self, rows: list[dict]) -> None:
        with self.lock:
            self.rows.extend(rows)
        if self.thread is None:
            self.flush()

    def flush(self) -> None:
        with self.lock:
            if not self.rows:
                return
            table = pa.Table.from_pylist(self.rows, schema=self.schema)
            write_part(self.path, table, f"{self.run_id}-{self.parts:06d}")
            self.written += len(self.rows)
            self.parts += 1
            self.rows = []

    def close(self) -> None:
        self.stop.set()
        if self.thread is not None:
            self.thread.join()
        self.flush()


def write_part(folder: Path, table: pa.Table, name: str) -> Path:
    """Write `table` as `folder/part-<name>.parquet`, atomically (a hidden temporary file renamed)."""
    final = Path(folder) / f"part-{name}.parquet"
    tmp = Path(folder) / f".part-{name}.parquet.tmp"
    pq.write_table(table, tmp, compression="zstd")
    os.replace(tmp, final)
    return final


def compact(path, drop: set | None = None) -> pa.Table:
    """Merge a results folder's parts into one file, sorted, leaving out error rows whose key is in
    `drop` (they are about to be run again); return the merged table. A kill between writing the merged
    file and removing the old parts leaves duplicates, which `read_results` drops."""
    p = Path(path)
    old = part_files(p)
    table = read_results(p)
    if drop:
        failed = pc.is_valid(table.column("error")).to_pylist()
        keys = zip(*(table.column(k).to_pylist() for k in KEY))
        table = table.filter(pa.array([not (f and k in drop) for f, k in zip(failed, keys)]))
    if len(old) == 1 and not drop:
        return table
    write_part(p, sorted_rows(table), time.strftime("%Y%m%dT%H%M%S") + f"-{os.getpid()}-merged")
    for f in old:
        f.unlink()
    return table
