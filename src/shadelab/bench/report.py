"""Rich tables for a bench report (the dict `run_benchmarks` returns), each fitting 80 columns (`shadelab.tables`)."""
from __future__ import annotations

from ..tables import method_label, num, table


def _range(r: dict) -> str:
    return f"{num(r['min'])}-{num(r['max'])}"


def _ratio(r: dict, b: str) -> str:
    x = r.get("ratios", {}).get(b)
    return f"{x['median']:.2f}x" if x else "-"


def _head(report: dict) -> str:
    """The machine and run under each table (the threading layer only where numba has picked one)."""
    m, cfg = report["machine"], report["config"]
    numba = f"numba {m['numba_version']}"
    if m.get("threading_layer"):
        numba += f" ({m['threading_layer']} threading)"
    return (f"{m['cpu_model']} ({m['cores']} cores), {numba}, numpy {m['numpy_version']}, {m['date']}; "
            f"{cfg['rounds']} rounds{' (quick)' if cfg['quick'] else ''}")


def _group_cells(rows, first_cells, other_cells):
    """(group-start flag, cells) per case: the group's own columns only on its first row."""
    last = None
    for r in rows:
        start = r["group"] != last
        last = r["group"]
        yield start, r, (first_cells(r) if start else ("",) * len(first_cells(r))) + other_cells(r)


def tables(report: dict) -> list:
    out = []
    head = _head(report)
    S = report["suites"]
    if "normalization" in S:
        # the first call of each case is not shown: the unit check runs the kernels before the warm-up, so
        # it measures one warm call (first_call_s stays in the JSON)
        t = table("normalization: ns per pixel, median [min-max] of the rounds; speed-up vs phong-scalar and "
                  "vs phong (paired per round)", caption=head)
        t.add_column("batch, vectors")
        t.add_column("method")
        for c in ("ns/px", "min-max", "vs phong-scalar", "vs phong"):
            t.add_column(c, justify="right")
        for start, r, cells in _group_cells(
                S["normalization"]["cases"],
                lambda r: (f"{r['batch']} {r['vectors']}" + (" +shade" if r["shade"] else ""),),
                lambda r: (method_label(r["label"]) + ("" if r.get("valid", True)
                                                       else f" (!: |v|-1 = {r['unit_error']:.2g})"),
                           num(r["median"]), _range(r), _ratio(r, "phong-scalar"), _ratio(r, "phong"))):
            if start and t.row_count:
                t.add_section()
            t.add_row(*cells)
        out.append(t)
    if "frame" in S:
        f = S["frame"]
        t = table(f"frame: ms per frame, {f['threads']} threads, median [min-max]; speed-up vs phong-scalar "
                  f"and vs phong", caption=head)
        t.add_column("scene")
        t.add_column("method")
        for c in ("ms", "min-max", "vs phong-scalar", "vs phong"):
            t.add_column(c, justify="right")
        for start, r, cells in _group_cells(
                f["cases"], lambda r: (f"{r['scene']} {r['size']}",),
                lambda r: (method_label(r["label"]), num(r["median"]), _range(r), _ratio(r, "phong-scalar"),
                           _ratio(r, "phong"))):
            if start and t.row_count:
                t.add_section()
            t.add_row(*cells)
        out.append(t)
        t = table(f"frame: stages (median ms) and throughput, {f['threads']} threads")
        t.add_column("scene")
        t.add_column("method")
        for c in ("setup ms", "raster +shade ms", "fps", "MPix/s", "Mtri/s"):
            t.add_column(c, justify="right")
        for start, r, cells in _group_cells(
                f["cases"], lambda r: (f"{r['scene']} {r['size']}",),
                lambda r: (method_label(r["label"]), num(r.get("extras", {}).get("setup_ms", {}).get("median")),
                           num(r.get("extras", {}).get("raster_shade_ms", {}).get("median")), num(r["fps"]),
                           num(r["mpix_per_s"]), num(r["triangles_per_s"] / 1e6))):
            if start and t.row_count:
                t.add_section()
            t.add_row(*cells)
        out.append(t)
        if f.get("skipped"):
            out.append("skipped scenes: " + "; ".join(f["skipped"]))
        mem = f.get("memory_armadillo")
        line = f"frame suite peak RSS (this process): {f['peak_rss_bytes'] / 2**20:.0f} MiB"
        if mem and "error" not in mem:
            line += (f"; armadillo {mem['size']} in a fresh process: peak RSS {mem['peak_rss_bytes'] / 2**20:.0f} MiB"
                     f" = {mem['ratio']:.1f}x (mesh arrays {mem['mesh_array_bytes'] / 2**20:.1f} MiB + frame buffers "
                     f"{mem['frame_buffer_bytes'] / 2**20:.1f} MiB); above the {mem['baseline_rss_bytes'] / 2**20:.0f} MiB"
                     f" interpreter+numba baseline: {mem['ratio_above_baseline']:.1f}x")
        elif mem:
            line += f"; armadillo memory probe: {mem['error']}"
        out.append(line)
    if "threads" in S:
        t = table("threads: ms per frame, median [min-max], and speed-up vs 1 thread", caption=head)
        t.add_column("scene, method")
        for c in ("threads", "ms", "min-max", "fps", "speed-up"):
            t.add_column(c, justify="right")
        for start, r, cells in _group_cells(
                S["threads"]["cases"], lambda r: (r["group"],),
                lambda r: (str(r["threads"]), num(r["median"]), _range(r), num(r["fps"]), _ratio(r, "t1"))):
            if start and t.row_count:
                t.add_section()
            t.add_row(*cells)
        out.append(t)
    if "peer" in S:
        p = S["peer"]
        if p.get("skipped") and not p["cases"]:
            out.append(f"peer: skipped: {p['skipped']}")
        else:
            agree = {a["scene"]: a for a in p["agreement"]}
            t = table(f"peer: OpenGL ({p['gl_renderer']}) vs shadelab phong ({p['threads']} threads): ms per "
                      f"frame, median [min-max]", caption=head)
            t.add_column("scene")
            t.add_column("backend")
            for c in ("ms", "min-max", "fps", "shadelab / GL fps", "PSNR dB"):
                t.add_column(c, justify="right")
            for start, r, cells in _group_cells(
                    p["cases"], lambda r: (f"{r['scene']} {r['size']}",),
                    lambda r: (r["label"], num(r["median"]), _range(r), num(r["fps"]),
                               _ratio(r, "opengl:phong") if r["label"] != "opengl:phong" else "",
                               num(agree.get(r["scene"], {}).get("psnr_db")) if r["label"] != "opengl:phong"
                               else "")):
                t.add_row(*cells)
            out.append(t)
    return out
