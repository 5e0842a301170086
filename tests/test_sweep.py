"""`shadelab sweep` and `shadelab sweep-report`: tasks on Dask, the Parquet results, resume, the report.

Small on purpose (48 px images, the cube, the low-poly sphere and a broken OBJ, two or three views): the
clusters are real (LocalCluster processes, a `dask scheduler` and `dask worker` started here), the
renders tiny. The kernels are loaded (compiled when the cache is cold) in this process first, so the
workers, which share its cache folder, load them instead of compiling.
"""
from __future__ import annotations

import datetime as dt
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

import shadelab
from shadelab.errors import ShadelabError
from shadelab.mesh import load_mesh_file
from shadelab.scene import Scene
from shadelab.scene.framing import framed_scene_dict, sphere_directions
from shadelab.sweep import plan, store
from shadelab.sweep.schema import ACCURACY, KEY, results_schema
from shadelab.sweep.summary import pareto_front

from conftest import chromium, mesh_path

SIZE = 48
METHODS = "gouraud,binary:k=2;binary:k=auto,budget=0.5"
SPECS = ["gouraud", "binary:k=2,tail=extend,divisor=per-point,layout=scalar",
         "binary:k=auto,tail=extend,divisor=per-point,layout=scalar,budget=0.5"]
BROKEN = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n"  # a face past the last vertex


def shadelab_cmd(*args) -> list[str]:
    return [sys.executable, "-m", "shadelab", *map(str, args)]


def run_cli(*args, timeout=180, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(shadelab_cmd(*args), capture_output=True, text=True, timeout=timeout, **kw)


def rows_of(path) -> list[dict]:
    return store.read_results(path).to_pylist()


def keys_of(rows) -> list[tuple]:
    return [tuple(r[k] for k in KEY) for r in rows]


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    """Three meshes, one of them broken: the cube, the low-poly sphere and an OBJ whose face is out of range."""
    d = tmp_path_factory.mktemp("meshes")
    (d / "broken.obj").write_text(BROKEN)
    cube, sphere = mesh_path("cube/cube.obj"), mesh_path("sphere/sphere-cylcoords-1k.obj")
    # the kernels the workers will need, in this process's cache (which they share)
    for m in ["phong"] + SPECS:
        shadelab.render(shadelab.default_scene().with_image_size(8, 8), m)
    return [cube, sphere, d / "broken.obj"]


@pytest.fixture(scope="module")
def cluster():
    from shadelab.sweep.cluster import local_cluster

    with local_cluster(2) as c:
        yield c


@pytest.fixture(scope="module")
def swept(meshes, cluster, tmp_path_factory):
    """A two-worker sweep over the three meshes, two views, one size (handed a plain distributed.Client)."""
    from shadelab.sweep import run_sweep

    out = tmp_path_factory.mktemp("swept") / "results.parquet"
    summary = run_sweep([str(m) for m in meshes], METHODS, sizes=str(SIZE), views=2, output=out,
                        cluster=cluster.client, progress=False)
    return summary, out


# --------------------------------------------------------------------------- arguments and tasks


def test_find_meshes_takes_files_folders_and_globs(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "x.obj").write_text(BROKEN)
    (tmp_path / "a" / "deep").mkdir()
    (tmp_path / "a" / "deep" / "y.PLY").write_text("ply")
    (tmp_path / "a" / "notes.txt").write_text("not a mesh")
    (tmp_path / "z.stl").write_text("solid")
    found = plan.find_meshes([tmp_path / "a", str(tmp_path / "*.stl"), tmp_path / "a" / "x.obj"])
    assert found == sorted([(tmp_path / "a" / "x.obj").resolve(), (tmp_path / "a" / "deep" / "y.PLY").resolve(),
                            (tmp_path / "z.stl").resolve()])
    assert plan.find_meshes([str(tmp_path / "**" / "*.obj")]) == [(tmp_path / "a" / "x.obj").resolve()]
    with pytest.raises(ShadelabError, match="no meshes found: .*nothing-here"):
        plan.find_meshes([tmp_path / "nothing-here"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(ShadelabError, match="holds no mesh file"):
        plan.find_meshes([tmp_path / "empty"])


def test_parse_sizes_checks_each_size():
    assert plan.parse_sizes("256,512,256") == [256, 512]
    for bad, msg in [("0", "positive"), ("64,abc", "'abc' is not an integer"), ("", "no size"),
                     ("40000", "40000: image: 40000 x 40000")]:
        with pytest.raises(ShadelabError, match=msg):
            plan.parse_sizes(bad)


def test_make_tasks_runs_only_the_missing_methods():
    specs, ref = plan.parse_specs("gouraud;binary:k=2,tail=exact;gouraud", "phong")
    assert specs == ["gouraud", "binary:k=2,tail=exact,divisor=per-point,layout=scalar"] and ref == "phong"
    meshes = [Path("/m/a.obj"), Path("/m/b.obj")]
    tasks, skipped = plan.make_tasks(meshes, [32, 64], 3, specs, ref)
    assert (len(tasks), skipped) == (12, 0)
    assert [t.direction for t in tasks[:3]] == [tuple(d) for d in sphere_directions(3).tolist()]
    done = {tasks[0].key(s) for s in specs} | {tasks[1].key("gouraud")}
    again, skipped = plan.make_tasks(meshes, [32, 64], 3, specs, ref, done)
    assert skipped == 1 and len(again) == 11
    assert again[0].view == 1 and again[0].methods == (specs[1],)


# --------------------------------------------------------------------------- the store


def _row(mesh="/m/a.obj", view=0, method="phong", at=0, error=None, **kw) -> dict:
    return {"mesh": mesh, "views": 2, "view": view, "size": 8, "reference": "phong", "method": method,
            "finished_at": dt.datetime(2026, 1, 1, tzinfo=dt.timezone.utc) + dt.timedelta(seconds=at),
            "error": error, **kw}


def test_store_parts_resume_keys_and_compaction(tmp_path):
    out = tmp_path / "r.parquet"
    w = store.ResultsWriter(out, flush_seconds=0)
    w.add([_row(view=0, level_max=3), _row(view=1, error="MeshError: broken")])
    w.add([_row(view=0, level_max=4, at=5)])  # the same key again, later (a merge cut short by a kill)
    w.close()
    assert len(store.part_files(out)) == 2 and not list(out.glob(".*"))
    t = store.read_results(out)
    assert t.schema.equals(results_schema())
    assert t.num_rows == 2 and sorted(t.column("level_max").to_pylist(), key=str) == [4, None]
    assert store.row_keys(t, failed=False) == {("/m/a.obj", 2, 0, 8, "phong", "phong")}
    assert store.row_keys(t, failed=True) == {("/m/a.obj", 2, 1, 8, "phong", "phong")}
    merged = store.compact(out, drop=store.row_keys(t, failed=True))
    assert len(store.part_files(out)) == 1 and merged.num_rows == 1
    assert pq.read_table(out).num_rows == 1  # any Parquet reader sees the folder as one table
    with pytest.raises(ShadelabError, match="already holds results"):
        store.check_output(out, resume=False)
    store.check_output(out, resume=True)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ShadelabError, match="is a file"):
        store.check_output(tmp_path / "file", resume=True)
    with pytest.raises(ShadelabError, match="does not exist"):
        store.check_output(tmp_path / "no" / "r.parquet", resume=False)


def test_sweep_modules_stay_out_of_the_kernels_cache_key():
    """shadelab hashes every module whose text imports numba into the kernels' cache folder name: were a
    sweep module one of them, each edit to it would make every user recompile every kernel."""
    import shadelab.cli.sweep as cli
    import shadelab.sweep as pkg

    files = list(Path(pkg.__file__).parent.glob("*.py")) + [Path(cli.__file__)]
    assert len(files) > 5
    for f in files:
        text = f.read_text()
        assert "import numba" not in text and "_jit import" not in text, f


def test_writer_flushes_on_time_while_no_task_finishes(tmp_path):
    w = store.ResultsWriter(tmp_path / "r.parquet", flush_seconds=0.2)
    try:
        w.add([_row(view=0)])  # buffered: only the writer's own thread can write it now
        t0 = time.monotonic()
        while not store.part_files(tmp_path / "r.parquet"):
            assert time.monotonic() - t0 < 5, "the buffered row was never written"
            time.sleep(0.02)
        w.add([_row(view=1)])
    finally:
        w.close()
    assert w.written == 2 and len(store.part_files(tmp_path / "r.parquet")) == 2


def test_mesh_labels_are_relative_to_the_shared_folder():
    from shadelab.sweep.summary import mesh_labels

    assert mesh_labels(["/d/m/a/x.obj", "/d/m/b/y.obj"]) == {"/d/m/a/x.obj": "a/x.obj", "/d/m/b/y.obj": "b/y.obj"}
    assert mesh_labels(["/d/x.obj"]) == {"/d/x.obj": "x.obj"}
    assert mesh_labels(["/d/x.obj", "/e/y.obj"]) == {"/d/x.obj": "/d/x.obj", "/e/y.obj": "/e/y.obj"}


def test_pareto_front():
    pts = {"fast-bad": (1.0, 9.0), "mid": (2.0, 3.0), "slow-good": (5.0, 0.0), "dominated": (3.0, 4.0),
           "tie": (2.0, 3.0), "nan": (float("nan"), 0.0)}
    assert pareto_front(pts) == ["fast-bad", "mid", "slow-good"]


# --------------------------------------------------------------------------- a sweep on a LocalCluster


def test_workers_run_one_numba_thread_on_the_parents_cache(cluster):
    from shadelab.sweep.cluster import worker_info

    info = cluster.info()
    here = worker_info()  # the same questions asked of this process
    assert len(info) == 2
    for w in info.values():
        assert w["numba_threads"] == 1
        assert w["cache_dir"] == here["cache_dir"] and w["pid"] != here["pid"]
        assert w["version"] == shadelab.__version__
        assert w["malloc_trim_threshold"] is None  # glibc's adaptive allocator, not Dask's 64 KiB trim


def test_sweep_writes_every_row_and_an_error_row_for_the_broken_mesh(swept, meshes, cluster):
    summary, out = swept
    rows = rows_of(out)
    assert summary.tasks == summary.run == 3 * 2 and summary.failed == 2
    assert summary.rows_total == summary.rows_written == len(rows) == 3 * 2 * len(SPECS)
    assert sorted(set(keys_of(rows))) == sorted(keys_of(rows))  # no key twice
    assert {(r["mesh"], r["view"], r["method"]) for r in rows} == {
        (str(m.resolve()), v, s) for m in meshes for v in range(2) for s in SPECS}
    broken = [r for r in rows if r["mesh_name"] == "broken.obj"]
    assert len(broken) == 2 * len(SPECS)
    for r in broken:
        assert r["error"].startswith("MeshError: ") and "broken.obj" in r["error"]
        assert r["level_max"] is None and r["warm_ms"] is None
    good = [r for r in rows if r["mesh_name"] != "broken.obj"]
    assert all(r["error"] is None for r in good)
    assert {r["worker_pid"] for r in rows} <= {w["pid"] for w in cluster.info().values()}
    for r in good:
        assert 0 < r["task_cpu_seconds"] and 0 < r["load_ms"] < r["task_seconds"] * 1e3
        assert r["warm_ms"] > 0 and r["ns_per_pixel"] == pytest.approx(r["warm_ms"] * 1e6 / r["pixels_shaded"])
        assert r["faces"] == {"cube.obj": 12, "sphere-cylcoords-1k.obj": 960}[r["mesh_name"]]
        assert r["shadelab_version"] == shadelab.__version__ and len(r["mesh_hash"]) == 64
    assert next(r for r in good if r["method"] == SPECS[1])["param_k"] == 2
    assert next(r for r in good if r["method"] == SPECS[1])["param_budget"] is None
    auto = next(r for r in good if r["method"] == SPECS[2])
    assert auto["param_budget"] == 0.5 and auto["param_k"] is None  # k=auto: the method column says it
    assert auto["angle_max_deg"] <= 0.5


def test_sweep_values_equal_shadelab_compare_run_directly(swept):
    _, out = swept
    rows = [r for r in rows_of(out) if r["error"] is None]
    by_mesh: dict = {}
    for r in rows:
        by_mesh.setdefault(r["mesh"], []).append(r)
    for path, mrows in by_mesh.items():
        mesh = load_mesh_file(path)
        for r in mrows:
            direction = (r["view_x"], r["view_y"], r["view_z"])
            assert direction == tuple(sphere_directions(r["views"])[r["view"]].tolist())
            scene = Scene.from_dict(framed_scene_dict(path, SIZE, SIZE, mesh.bounds(), direction))
            ref = shadelab.render(scene, "phong", mesh=mesh)
            frame = shadelab.render(scene, r["method"], mesh=mesh)
            want = shadelab.compare(frame, ref)
            # the worker compiled its kernels itself: numba's code for the same source differs at the ulp
            # level with the compile history (docs/design.md), measured 5e-6 relative in angle_mean_deg
            got = {k: r[k] for k in ACCURACY}
            exact = ("pixels", "coverage_mismatch", "level_max")
            assert {k: got[k] for k in exact} == {k: want[k] for k in exact}
            # figures a method has none of (gouraud's angles) are None on both sides; pytest.approx
            # rejects None (pytest 9.2), so those are compared as they are and the numbers approximately
            missing = {k for k in got if k not in exact and (got[k] is None or want[k] is None)}
            assert {k: got[k] for k in missing} == {k: want[k] for k in missing}
            assert {k: v for k, v in got.items() if k not in set(exact) | missing} == pytest.approx(
                {k: v for k, v in want.items() if k not in set(exact) | missing}, rel=1e-4, abs=1e-6)
            assert r["pixels_shaded"] == frame.stats.pixels_shaded


def test_report_from_a_results_table(swept, tmp_path):
    from shadelab.sweep import write_report

    _, out = swept
    page = write_report(out, tmp_path / "rep")
    html = page.read_text()
    for spec in SPECS:
        assert f"<code>{spec.replace(',', ',<wbr>')}</code>" in html
    assert "broken.obj" in html and "MeshError" in html
    assert html.count("data:image/png;base64,") == 3
    for f in ("error-vs-k.png", "speed-vs-error.png", "worst-meshes.png"):
        assert (tmp_path / "rep" / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # k=auto is a point of speed against error, so a candidate of the Pareto front, and keeps its budget
    from shadelab.sweep.summary import median_error, summarize

    stats = summarize(store.read_results(out))
    row = next(r for r in stats.summary if r["method"] == SPECS[2])
    assert row["ns_per_pixel"] > 0 and median_error(stats, SPECS[2]) is not None
    assert stats.params[SPECS[2]]["budget"] == 0.5
    with pytest.raises(ShadelabError, match="--metric"):
        write_report(out, tmp_path / "rep2", metric="psnr")


def _stats_of(methods: dict):
    """A SweepStats for the plots: method spec -> (the method's own ns per pixel, per-mesh worst errors)."""
    from shadelab.spans.registry import parse_method
    from shadelab.sweep.summary import SweepStats, pareto_front

    params = {m: {"name": parse_method(m).name, **parse_method(m).params} for m in methods}
    summary = [{"method": m, "ns_per_pixel": 3 * ns, "method_ns_per_pixel": ns} for m, (ns, _) in methods.items()]
    st = SweepStats(metric="level_max", rows=1, failed_rows=0, meshes=["a", "b"], methods=list(methods),
                    sizes=[48], views=[1], references=["phong"], summary=summary,
                    per_mesh={m: dict(zip("ab", errs)) for m, (_, errs) in methods.items()}, params=params)
    st.pareto = pareto_front({m: (ns, sorted(e)[len(e) // 2]) for m, (ns, e) in methods.items()})
    return st


def test_error_vs_k_has_integer_ticks_even_for_one_k():
    from shadelab.sweep.plots import error_vs_k_figure

    fig = error_vs_k_figure(_stats_of({"binary:k=2": (5.0, [3, 4]), "gouraud": (1.0, [9, 12])}))
    ax = fig.axes[0]
    assert list(ax.get_xticks()) == [2] and ax.get_xlim() == (1, 3)
    fig = error_vs_k_figure(_stats_of({f"binary:k={k}": (5.0, [k, k + 1]) for k in (1, 2, 4)}))
    assert list(fig.axes[0].get_xticks()) == [1, 2, 4]


def test_speed_vs_error_labels_stay_in_the_image_and_apart():
    """Methods of nearly the same speed and error (the labels written beside the points overlapped and ran
    past the axes): every text inside the saved image, none over another, none in the plot area."""
    from shadelab.sweep.plots import speed_vs_error_figure

    methods = {"phong": (2.0, [0, 0]), "phong-scalar": (2.01, [0, 0]), "gouraud": (1.0, [20, 30]),
               "slerp": (6.0, [0, 1]), "binary:k=2": (5.0, [7, 9]), "binary:k=2,tail=exact": (5.02, [1, 2]),
               "binary:k=5,tail=exact,divisor=shared,layout=soa": (5.03, [1, 2]),
               "binary:k=3,divisor=shared": (5.01, [7, 9]), "equal-angle:k=2": (6.1, [1, 1])}
    fig = speed_vs_error_figure(_stats_of(methods))
    canvas = fig.canvas
    canvas.draw()
    r = canvas.get_renderer()
    ax = fig.axes[0]
    legend = ax.get_legend()
    labels = [t.get_text() for t in legend.get_texts()]
    assert len(labels) == len(methods) + 1 and labels[0] == "Pareto front" and "gouraud (Pareto)" in labels
    assert not ax.texts  # nothing written into the plot area
    image = fig.get_tightbbox(r).transformed(fig.dpi_scale_trans)  # what savefig(bbox_inches="tight") keeps
    boxes = [t.get_window_extent(r) for t in legend.get_texts()]
    for i, b in enumerate(boxes):
        assert image.containsx(b.x0) and image.containsx(b.x1) and image.containsy(b.y0), labels[i]
        assert not b.overlaps(ax.get_window_extent(r)), labels[i]
        for j in range(i):
            assert not b.overlaps(boxes[j]), (labels[i], labels[j])


def test_speed_figure_caption_axis_and_colours_agree():
    """The caption said "median warm frame time per shaded pixel" while the axis is the method's own time,
    and "Pareto front in red" while the front was drawn #b4451f and the one red point, binary:k=2, was off
    it. Now: the caption names the axis' quantity; the front's line and rings are one colour, the one the
    title and caption name, and no point is drawn in it."""
    from matplotlib.colors import to_hex

    from shadelab.sweep import plots
    from shadelab.sweep.report import figures

    methods = {"phong": (2.0, [0, 0]), "gouraud": (1.0, [20, 30]), "binary:k=2": (5.0, [7, 9]),
               "slerp": (6.0, [0, 1]), "flat": (0.5, [40, 50])}
    st = _stats_of(methods)
    assert "binary:k=2" not in st.pareto and {"phong", "gouraud", "flat"} <= set(st.pareto)
    ax = plots.speed_vs_error_figure(st).axes[0]
    front, *points = ax.get_lines()
    assert front.get_label() == "Pareto front" and to_hex(front.get_color()) == plots.FRONT_COLOR
    for line, m in zip(points, methods):
        assert to_hex(line.get_color()) != plots.FRONT_COLOR, m  # no point looks like the front
        ring = line.get_markeredgecolor()
        assert (m in st.pareto) == (ring != "none" and to_hex(ring) == plots.FRONT_COLOR), (m, ring)
    assert f"Pareto front in {plots.FRONT_COLOR_NAME}" in ax.get_title()
    assert plots.SPEED_QUANTITY in ax.get_xlabel()
    caption = next(f["caption"] for f in figures(st) if f["id"] == "speed-vs-error")
    assert plots.SPEED_QUANTITY in caption and "frame time" not in caption, caption
    assert plots.FRONT_COLOR_NAME in caption and "red" not in caption.lower(), caption


def test_report_tables_fit_the_page_at_1280_and_1920_px(swept, tmp_path):
    from conftest import table_overflow
    from shadelab.sweep import write_report

    _, out = swept
    page = write_report(out, tmp_path / "rep")
    assert table_overflow(page, shots=tmp_path) == {1280: [], 1920: []}


def test_report_page_sorts_its_table_in_a_browser(swept, tmp_path):
    """The page as a user opens it: Chromium runs its script; a click on "level max" sorts the rows."""
    from shadelab.sweep import write_report

    exe = chromium()
    _, out = swept
    html = write_report(out, tmp_path / "rep").read_text()
    heads = re.findall(r"<th>([^<]*)</th>", html.split('id="summary-table"')[1].split("</tr>")[0])
    col = heads.index("level max")
    probe = (f"<script>var t = document.getElementById('summary-table'); t.tHead.rows[0].cells[{col}].click();"
             "document.body.setAttribute('data-order', Array.prototype.map.call(t.tBodies[0].rows, function (r) "
             f"{{ return r.cells[0].getAttribute('data-v') + '=' + r.cells[{col}].getAttribute('data-v'); }})"
             ".join('|'));</script></body>")
    page = tmp_path / "probe.html"
    page.write_text(html.replace("</body>", probe))
    dom = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--dump-dom", page.as_uri()],
                         capture_output=True, text=True, timeout=60).stdout
    order = re.search(r'data-order="([^"]*)"', dom).group(1).split("|")
    assert sorted(o.rsplit("=", 1)[0] for o in order) == sorted(SPECS)
    values = [int(o.rsplit("=", 1)[1]) for o in order]
    assert values == sorted(values) and values[0] < values[-1]


# --------------------------------------------------------------------------- the command line


def _wait_for_rows(proc, out: Path, n: int, timeout: float = 120) -> list[dict]:
    """Poll the results folder until it holds at least `n` rows (the sweep must still be running)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if store.part_files(out):
            rows = rows_of(out)
            if len(rows) >= n:
                return rows
        assert proc.poll() is None, f"the sweep ended before {n} rows were written: {proc.communicate()}"
        time.sleep(0.02)
    raise AssertionError(f"no {n} rows in {out} after {timeout} s")


def _sweep_args(meshes, out, views):
    return ["sweep", *meshes, "-m", METHODS, "--sizes", SIZE, "--views", views, "--workers", 2, "-o", out,
            "--flush-seconds", 0]


def test_compiles_are_planned_once_per_shared_cache_folder():
    from shadelab.sweep.cluster import plan_compiles

    cold = {"tcp://a:1": {"host": "a", "folder": "/c/numba-x", "cold": ["flat", "phong", "slerp"]},
            "tcp://a:2": {"host": "a", "folder": "/c/numba-x", "cold": ["flat", "phong", "slerp"]},
            "tcp://b:1": {"host": "b", "folder": None, "cold": ["phong"]},  # its own cache (memory)
            "tcp://c:1": {"host": "c", "folder": "/c/numba-x", "cold": []}}
    assert plan_compiles(cold) == [("tcp://a:1", "flat"), ("tcp://a:2", "phong"), ("tcp://a:1", "slerp"),
                                   ("tcp://b:1", "phong")]
    assert plan_compiles({"tcp://c:1": cold["tcp://c:1"]}) == []


@pytest.mark.slow
def test_cli_sweep_on_cold_workers_says_they_compile_and_they_use_the_clients_cache(meshes, tmp_path):
    """With fresh caches a sweep printed nothing on a non-terminal for minutes while each worker compiled
    every method. Now it says "workers compiling kernels (n of m)" as they go, each method once for the
    workers that share the client's folder (where the markers appear); a second sweep compiles nothing."""
    cache = tmp_path / "cache"
    env = {**os.environ, "SHADELAB_CACHE_DIR": str(cache)}
    args = ["sweep", meshes[0], "-m", "flat", "--reference", "gouraud", "--sizes", 16, "--views", 1,
            "--workers", 2, "--no-progress"]
    r = run_cli(*args, "-o", tmp_path / "a.parquet", env=env, timeout=900)
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if "workers compiling kernels" in ln]
    assert lines[0].startswith("shadelab: workers compiling kernels (0 of 2: ") and lines[1:] == [
        "shadelab: workers compiling kernels (1 of 2)", "shadelab: workers compiling kernels (2 of 2)"], r.stderr
    markers = {p.name.split("-")[1] for p in cache.glob("numba-*/compiled/software-*")}
    assert {"flat", "gouraud"} <= markers, markers
    r = run_cli(*args, "-o", tmp_path / "b.parquet", env=env, timeout=300)
    assert r.returncode == 0 and "compiling" not in r.stderr, r.stderr


def test_cli_sweep_survives_a_killed_worker(meshes, tmp_path):
    out = tmp_path / "r.parquet"
    views = 24
    proc = subprocess.Popen(shadelab_cmd(*_sweep_args(meshes[:2], out, views)), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        first = _wait_for_rows(proc, out, 1)
        victim = first[0]["worker_pid"]
        os.kill(victim, signal.SIGKILL)  # a worker of the sweep's LocalCluster, by the pid it wrote
        killed_at = dt.datetime.now(dt.timezone.utc)
        assert proc.poll() is None
        stdout, stderr = proc.communicate(timeout=180)
    finally:
        proc.kill()
    assert proc.returncode == 0, stderr
    rows = rows_of(out)
    n = 2 * views * len(SPECS)
    assert len(rows) == n and len(set(keys_of(rows))) == n, "a row lost or written twice"
    assert pq.read_table(out).num_rows == n  # the merged folder holds each row once for any reader
    assert all(r["error"] is None for r in rows)
    assert sum(r["finished_at"] > killed_at for r in rows) > 0, "the sweep had finished before the kill"
    assert f"{views * 2} of {views * 2} tasks run, 0 failed" in stdout


def test_cli_resume_after_an_interrupted_sweep_adds_only_the_missing_rows(meshes, tmp_path):
    out = tmp_path / "r.parquet"
    args = _sweep_args(meshes[:2], out, 16)
    # its own process group, signalled as a whole: what Ctrl-C in a terminal does (the workers get it too)
    proc = subprocess.Popen(shadelab_cmd(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        _wait_for_rows(proc, out, 1)
        os.killpg(proc.pid, signal.SIGINT)
        _, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130 and "run again with --resume" in stderr
    # only shadelab's own lines: no `distributed.worker.state_machine - WARNING ... CancelledError`
    assert stderr.strip() and all(line.startswith("shadelab: ") for line in stderr.strip().splitlines()), stderr
    before = {tuple(r[k] for k in KEY): r for r in rows_of(out)}
    n = 2 * 16 * len(SPECS)
    assert 0 < len(before) < n
    again = run_cli(*args)
    assert again.returncode == 2 and "already holds results" in again.stderr  # never overwritten by accident
    resumed = run_cli(*args, "--resume")
    assert resumed.returncode == 0, resumed.stderr
    rows = rows_of(out)
    assert len(rows) == n and len(set(keys_of(rows))) == n
    for r in rows:  # the rows of the first run are kept as they were
        k = tuple(r[c] for c in KEY)
        if k in before:
            assert r["finished_at"] == before[k]["finished_at"] and r["worker_pid"] == before[k]["worker_pid"]
    tasks_before = len({k[:4] for k in before})
    assert "already done" in resumed.stdout
    done = int(resumed.stdout.split(" already done")[0].rsplit(", ", 1)[1])
    assert done <= tasks_before  # a task interrupted half-way is run for its missing methods only
    assert sum(1 for k in keys_of(rows) if k not in before) == n - len(before)


@pytest.fixture()
def dask_cluster(tmp_path):
    """A `dask scheduler` and one `dask worker` (no nanny: its pid is the worker's) on localhost."""
    info = tmp_path / "scheduler.json"
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    sched = subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                              "--no-dashboard", "--scheduler-file", str(info)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    procs = [sched]
    try:
        t0 = time.monotonic()
        while not info.exists() or not info.read_text().strip():
            assert time.monotonic() - t0 < 60 and sched.poll() is None, "the scheduler did not start"
            time.sleep(0.05)
        address = json.loads(info.read_text())["address"]
        worker = subprocess.Popen([sys.executable, "-m", "dask", "worker", address, "--nthreads", "1",
                                   "--no-nanny", "--no-dashboard", "--name", "test-worker"], env=env,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        procs.append(worker)
        yield address, worker.pid
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_cli_sweep_on_a_running_scheduler_with_a_report(meshes, dask_cluster, tmp_path):
    address, worker_pid = dask_cluster
    out = tmp_path / "r.parquet"
    r = run_cli("sweep", *meshes, "-m", METHODS, "--sizes", SIZE, "--views", 1, "--scheduler", address,
                "-o", out, "--report", tmp_path / "rep")
    assert r.returncode == 1, r.stderr  # the broken mesh failed (named on stderr)
    assert "broken.obj: MeshError: " in r.stderr
    rows = rows_of(out)
    assert len(rows) == 3 * len(SPECS)
    assert {row["worker_pid"] for row in rows} == {worker_pid}
    assert all(row["worker"].startswith("tcp://127.0.0.1:") for row in rows)
    assert "3 of 3 tasks run, 1 failed" in r.stdout and (tmp_path / "rep" / "index.html").is_file()


def test_views_are_never_in_a_coordinate_plane():
    """A flat part lying in a coordinate plane is never seen edge-on: the plain Fibonacci lattice put a view
    in the horizontal plane for every odd count (`--views 1` gave 0 pixels on a plate)."""
    import numpy as np

    for n in range(1, 13):
        d = sphere_directions(n)
        assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
        assert np.abs(d).min() > 0.045, (n, d)  # more than 2.5 degrees out of every coordinate plane
    for n in range(13, 201):
        assert np.abs(sphere_directions(n)).min() > 1e-6, n
    d = sphere_directions(200)  # still spread evenly: about as much of them on either side of every plane
    assert (np.abs((d > 0).mean(axis=0) - 0.5) < 0.05).all()


def test_resume_refuses_rows_seen_from_the_old_directions(tmp_path):
    """Rows of a sweep made before the lattice was turned: resuming would mix two direction sets under one
    view index, so it is refused before any cluster starts."""
    from shadelab.sweep import run_sweep

    out = tmp_path / "r.parquet"
    cube = mesh_path("cube/cube.obj")
    w = store.ResultsWriter(out, flush_seconds=0)
    w.add([_row(mesh=str(cube), views=1, view=0, view_x=0.932, view_y=0.0, view_z=0.362)])  # the old view 0 of 1
    w.close()
    with pytest.raises(ShadelabError, match="--resume: .* holds views from other directions"):
        run_sweep([str(cube)], "gouraud", sizes="8", views=1, output=out, resume=True)
    from shadelab.sweep.runner import check_directions

    d = sphere_directions(1)[0]
    w = store.ResultsWriter(tmp_path / "new.parquet", flush_seconds=0)
    w.add([_row(mesh=str(cube), views=1, view=0, view_x=d[0], view_y=d[1], view_z=d[2])])
    w.close()
    check_directions(store.read_results(tmp_path / "new.parquet"), out)  # this version's directions: accepted


PLATE = "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nf 1 2 3\nf 1 3 4\n"  # a square in the plane y = 0
NEEDLE = "v 0 0 0\nv 1 0 0\nv 0 1e-7 0\nf 1 2 3\n"  # thinner than any pixel: covers no pixel centre


def test_cli_sweep_failures_exit_1_and_empty_views_are_flagged(tmp_path):
    d = tmp_path / "m"
    d.mkdir()
    (d / "plate.obj").write_text(PLATE)
    (d / "needle.obj").write_text(NEEDLE)
    (d / "broken.obj").write_text(BROKEN)
    out, rep = tmp_path / "r.parquet", tmp_path / "rep"
    args = ["sweep", d, "-m", "gouraud", "--sizes", SIZE, "--views", 1, "--workers", 1, "-o", out, "--report", rep]
    r = run_cli(*args)
    assert r.returncode == 1, r.stderr
    assert "3 of 3 tasks run, 1 failed" in r.stdout
    failed = [line for line in r.stderr.splitlines() if line.startswith("shadelab: failed: ")]
    assert len(failed) == 1 and str((d / "broken.obj").resolve()) in failed[0] and "MeshError: " in failed[0], \
        r.stderr
    assert "Traceback" not in r.stderr
    rows = {(row["mesh_name"], row["method"]): row for row in rows_of(out)}
    plate = rows[("plate.obj", "gouraud")]
    assert plate["pixels_shaded"] > 0 and plate["empty"] is False  # --views 1 sees the plate, not its edge
    needle = rows[("needle.obj", "gouraud")]
    assert needle["error"] is None and needle["pixels_shaded"] == 0 and needle["empty"] is True
    assert rows[("broken.obj", "gouraud")]["empty"] is None
    html = (rep / "index.html").read_text()
    empty = html.split('id="empty"')[1]
    assert "needle.obj" in empty and "plate.obj" not in empty and "1 view showed" in html
    # the old behaviour on request: the failed task runs again (--resume) and fails again, exit 0
    again = run_cli(*args, "--resume", "--allow-failures")
    assert again.returncode == 0, again.stderr
    assert "1 of 3 tasks run, 2 already done, 1 failed" in again.stdout
    assert "shadelab: failed: " in again.stderr


def test_cli_sweep_report(swept, tmp_path):
    _, out = swept
    r = run_cli("sweep-report", out, "-o", tmp_path / "rep", "--metric", "angle_max_deg")
    assert r.returncode == 0, r.stderr
    page = tmp_path / "rep" / "index.html"
    assert r.stdout.strip() == f"report -> {page}"
    assert "<code>angle_max_deg</code>" in page.read_text()


@pytest.mark.parametrize("args, message", [
    (["sweep", "{tmp}/nothing"], "no meshes found: {tmp}/nothing: no such file, folder or pattern"),
    (["sweep", "{cube}", "-m", "phong,bogus"], "method: unknown method 'bogus'"),
    (["sweep", "{cube}", "--reference", "binary:k=99"], "binary: k must be in"),
    (["sweep", "{cube}", "-m", "phong;binary:k=auto,budget=0"], "binary: budget must be a number in (0, 90], got 0"),
    (["sweep", "{cube}", "-m", "binary:k=2,budget=1"], "budget applies only with k=auto"),
    (["sweep", "{cube}", "--sizes", "256,big"], "--sizes: 'big' is not an integer"),
    (["sweep", "{cube}", "--views", "0"], "--views: must be an integer in 1..10000, got 0"),
    (["sweep", "{cube}", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "give one of them"),
    (["sweep", "{cube}", "-o", "{tmp}/no/r.parquet"], "does not exist"),
    (["sweep", "{cube}", "--flush-seconds", "inf"], "--flush-seconds: must be a number >= 0"),
    (["sweep-report", "{tmp}/missing.parquet"], "no such results file or folder"),
])
def test_cli_bad_arguments_exit_2_with_one_line(args, message, tmp_path):
    cube = mesh_path("cube/cube.obj")
    fill = [a.format(tmp=tmp_path, cube=cube) for a in args]
    r = run_cli(*fill, cwd=tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shadelab: error: "), r.stderr
    assert message.format(tmp=tmp_path) in lines[0]
    assert not list(tmp_path.glob("*.parquet"))
