"""One sweep task, as a worker runs it: the mesh loaded once, one Renderer, the reference and every
method rendered and compared with it, each method timed on a second, warm frame.

A task never raises: whatever goes wrong (a broken mesh, a scene its bounding box cannot frame, out of
memory) becomes one error row per method, with the message, and the sweep goes on.
"""
from __future__ import annotations

import datetime as dt
import hashlib
import os
import socket
import sys
import threading
import time

from .plan import PRIMITIVE, Task, parse_primitive

#: numba's workqueue threading layer must not be entered by two threads at once: a worker started with
#: several threads runs its tasks one at a time (the sweep's own workers have one thread each).
RENDER_LOCK = threading.Lock()


def file_sha256(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def view_scene(mesh_path: str, mesh, size: int, direction):
    """The scene of one view: the camera framing the mesh's bounding box from `direction`, the light
    fixed relative to the camera (`shadelab.scene.framing`), size x size pixels."""
    from ..scene import Scene
    from ..scene.framing import framed_scene_dict

    d = framed_scene_dict(mesh_path, size, size, mesh.bounds(), direction)
    if mesh_path.startswith(PRIMITIVE):
        name, params = parse_primitive(mesh_path)
        d["mesh"] = {"primitive": name, **params}
    return Scene.from_dict(d)


def worker_identity() -> dict:
    """Which worker ran the task: its address (or "local" outside Dask), pid and host."""
    address = "local"
    if "distributed" in sys.modules:
        from distributed import get_worker

        try:
            address = get_worker().address
        except ValueError:  # not inside a worker
            pass
    return {"worker": address, "worker_pid": os.getpid(), "host": socket.gethostname()}


def base_row(task: Task) -> dict:
    from .. import __version__

    x, y, z = task.direction
    return {"mesh": task.mesh, "mesh_name": os.path.basename(task.mesh), "views": task.views,
            "view": task.view, "view_x": x, "view_y": y, "view_z": z, "size": task.size,
            "reference": task.reference, "shadelab_version": __version__, **worker_identity()}


def error_text(exc: BaseException) -> str:
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return f"{type(exc).__name__}: {first}" if first else type(exc).__name__


def error_rows(task: Task, message: str, base: dict | None = None) -> list[dict]:
    """One row per method of `task`, carrying `message` and no measurements."""
    from .schema import method_columns

    base = base_row(task) if base is None else base
    now = dt.datetime.now(dt.timezone.utc)
    return [{**base, **method_columns(m), "error": message, "finished_at": now} for m in task.methods]


def measure(task: Task, base: dict) -> list[dict]:
    """The rows of a task that goes well (exceptions propagate to `run_task`)."""
    from ..mesh import load_mesh_file
    from ..metrics import compare
    from ..renderer import Renderer
    from .schema import method_columns

    t0, cpu0 = time.perf_counter(), time.process_time()
    primitive = task.mesh.startswith(PRIMITIVE)
    if primitive:  # a built-in primitive: its argument is its identity
        from ..mesh import make_primitive

        name, params = parse_primitive(task.mesh)
        base["mesh_hash"] = hashlib.sha256(task.mesh.encode()).hexdigest()
        mesh = make_primitive(name, params)
    else:
        base["mesh_hash"] = file_sha256(task.mesh)
        mesh = load_mesh_file(task.mesh)
    base["load_ms"] = (time.perf_counter() - t0) * 1e3
    base["faces"] = int(mesh.faces.shape[0])
    scene = view_scene(task.mesh, mesh, task.size, task.direction)
    rows = []
    with Renderer(scene, mesh=mesh, threads=1) as r:
        ref = r.render(task.reference)
        frame = None
        for spec in task.methods:
            frame = r.render(spec, out=frame)
            first_ms = frame.stats.seconds.total * 1e3
            acc = compare(frame, ref)
            frame = r.render(spec, out=frame)  # warm: the first frame may have compiled or loaded kernels
            warm_ms = frame.stats.seconds.total * 1e3
            px = frame.stats.pixels_shaded
            rows.append({**base, **method_columns(spec), **acc, "pixels_shaded": px, "empty": px == 0,
                         "warm_ms": warm_ms, "first_ms": first_ms, "ns_per_pixel": warm_ms * 1e6 / px if px else None,
                         "method_ns_per_pixel": frame.stats.method_ns_per_px})
    seconds, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    now = dt.datetime.now(dt.timezone.utc)
    for row in rows:
        row.update(task_seconds=seconds, task_cpu_seconds=cpu, finished_at=now, error=None)
    return rows


def run_task(task: Task) -> list[dict]:
    """The task's rows: one per method, measured, or carrying the error that stopped the task."""
    with RENDER_LOCK:
        base = base_row(task)
        try:
            return measure(task, base)
        except Exception as exc:  # noqa: BLE001  (any failure of one task is that task's error row)
            return error_rows(task, error_text(exc), base)
