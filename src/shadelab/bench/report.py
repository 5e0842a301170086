"""Rich tables for a bench report (the dict `run_benchmarks` returns)."""
from __future__ import annotations


def _f(v, nd=2):
    if v is None:
        return "-"
    if isinstance(v, float):
        if v != v:
            return "nan"
        if abs(v) >= 1000:
            return f"{v:,.0f}"
        return f"{v:.{nd}f}"
    return str(v)


def _ratio(r: dict, b: str) -> str:
    x = r.get("ratios", {}).get(b)
    return _f(x["median"]) + "x" if x else "-"


def tables(report: dict) -> list:
    from rich.table import Table

    out = []
    m = report["machine"]
    cfg = report["config"]
    head = (f"{m['cpu_model']} ({m['cores']} cores), numba {m['numba_version']} "
            f"({m.get('threading_layer')} threading), numpy {m['numpy_version']}, {m['date']}; "
            f"{cfg['rounds']} rounds{' (quick)' if cfg['quick'] else ''}")
    S = report["suites"]
    if "normalization" in S:
        t = Table(title="normalization: ns/pixel (median [min-max]), speed-up vs phong-scalar / phong",
                  caption=head)
        for c in ("batch", "vectors", "method", "ns/px", "min-max", "vs phong-scalar", "vs phong", "1st call s"):
            t.add_column(c, justify="right" if c not in ("batch", "vectors", "method") else "left")
        last = None
        for r in S["normalization"]["cases"]:
            g = r["group"]
            if last is not None and g != last:
                t.add_section()
            last = g
            label = r["label"] if r.get("valid", True) else f"{r['label']} (!: |v|-1 = {r['unit_error']:.2g})"
            t.add_row(r["batch"], r["vectors"] + (" +shade" if r["shade"] else ""), label,
                      _f(r["median"]), f"{_f(r['min'])}-{_f(r['max'])}", _ratio(r, "phong-scalar"),
                      _ratio(r, "phong"), _f(r["first_call_s"], 3))
        out.append(t)
    if "frame" in S:
        f = S["frame"]
        t = Table(title=f"frame: {f['threads']} threads", caption=head)
        for c in ("scene", "method", "ms/frame", "min-max", "fps", "MPix/s", "Mtri/s", "setup ms",
                  "raster+shade ms", "vs phong-scalar", "vs phong"):
            t.add_column(c, justify="left" if c in ("scene", "method") else "right")
        last = None
        for r in f["cases"]:
            if last is not None and r["group"] != last:
                t.add_section()
            last = r["group"]
            ex = r.get("extras", {})
            t.add_row(f"{r['scene']} {r['size']}", r["label"], _f(r["median"]), f"{_f(r['min'])}-{_f(r['max'])}",
                      _f(r["fps"], 1), _f(r["mpix_per_s"], 1), _f(r["triangles_per_s"] / 1e6, 2),
                      _f(ex.get("setup_ms", {}).get("median")), _f(ex.get("raster_shade_ms", {}).get("median")),
                      _ratio(r, "phong-scalar"), _ratio(r, "phong"))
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
        t = Table(title="threads: ms/frame and speed-up vs 1 thread", caption=head)
        for c in ("scene / method", "threads", "ms/frame", "min-max", "fps", "speed-up"):
            t.add_column(c, justify="left" if c == "scene / method" else "right")
        last = None
        for r in S["threads"]["cases"]:
            if last is not None and r["group"] != last:
                t.add_section()
            last = r["group"]
            t.add_row(r["group"], str(r["threads"]), _f(r["median"]), f"{_f(r['min'])}-{_f(r['max'])}",
                      _f(r["fps"], 1), _ratio(r, "t1"))
        out.append(t)
    if "peer" in S:
        p = S["peer"]
        if p.get("skipped") and not p["cases"]:
            out.append(f"peer: skipped: {p['skipped']}")
        else:
            agree = {a["scene"]: a for a in p["agreement"]}
            t = Table(title=f"peer: OpenGL ({p['gl_renderer']}) vs shadelab phong, {p['threads']} threads",
                      caption=head)
            for c in ("scene", "backend", "threads", "ms/frame", "min-max", "fps", "shadelab / GL fps", "PSNR dB"):
                t.add_column(c, justify="left" if c in ("scene", "backend") else "right")
            for r in p["cases"]:
                a = agree.get(r["scene"], {})
                t.add_row(f"{r['scene']} {r['size']}", r["label"], str(r.get("threads")), _f(r["median"]),
                          f"{_f(r['min'])}-{_f(r['max'])}", _f(r["fps"], 1),
                          _ratio(r, "opengl:phong") if r["label"] != "opengl:phong" else "",
                          _f(a.get("psnr_db"), 1) if r["label"] != "opengl:phong" else "")
            out.append(t)
    return out
