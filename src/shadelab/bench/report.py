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
        numba += f" (threads: {m['threading_layer']})"
    return (f"{m['cpu_model']} ({m['cores']} cores), {numba}, numpy {m['numpy_version']}, {m['date']}; "
            f"{cfg['rounds']} rounds{' (quick)' if cfg['quick'] else ''}")


def _grouped(title: str, caption: str | None, left, right, cases, group_cells, cells):
    """A table of `cases`: text columns `left`, then number columns `right` (right-aligned); the cells
    `group_cells(case)` only on the first row of a group, a blank line between groups."""
    t = table(title, caption=caption)
    for c in left:
        t.add_column(c)
    for c in right:
        t.add_column(c, justify="right")
    last = None
    for r in cases:
        first = r["group"] != last
        if first and last is not None:
            t.add_section()
        last = r["group"]
        g = group_cells(r)
        t.add_row(*(g if first else ("",) * len(g)), *cells(r))
    return t


def _scene(r: dict) -> tuple:
    return (f"{r['scene']} {r['size']}",)


def best_binary(cases: list[dict]) -> list[dict]:
    """Per normalization group (batch, vectors, lighting): phong-scalar, phong and the fastest binary of each
    layout measured (scalar: span by span in registers; soa: vectorised across segments), in that order."""
    groups: dict = {}
    for r in cases:
        groups.setdefault(r["group"], []).append(r)
    out = []
    for rows in groups.values():
        base = [r for r in rows if r["label"] in ("phong-scalar", "phong")]
        best = {}
        for r in rows:
            if str(r.get("method", "")).startswith("binary:") and r.get("valid", True):
                lay = (r.get("params") or {}).get("layout", "scalar")
                if lay not in best or r["median"] < best[lay]["median"]:
                    best[lay] = r
        out += sorted(base, key=lambda r: r["label"] != "phong-scalar") + [best[k] for k in sorted(best)]
    return out


def _extra(r: dict, key: str):
    """The median over the rounds of a per-round extra (None when the case did not record it)."""
    return (r.get("extras", {}).get(key) or {}).get("median")


def _stage_table(f: dict):
    """The frame's stages measured where they run: a row per stage, a column per method, per scene."""
    from ..clock import STAGES

    stages = f["stages"]
    methods = list(dict.fromkeys(r["label"] for r in stages))
    t = table(f"frame stages: thread ms per frame of each stage, measured where it runs (setup: wall ms of the "
              f"vertex stage, triangle setup and binning), {f['threads']} threads")
    t.add_column("scene")
    t.add_column("stage")
    for m in methods:
        t.add_column(method_label(m), justify="right")
    for i, group in enumerate(dict.fromkeys(r["group"] for r in stages)):
        if i:
            t.add_section()
        by = {r["label"]: r for r in stages if r["group"] == group}
        for j, k in enumerate(("setup", *STAGES, "method ns/px")):
            key = "method_ns_per_px" if k == "method ns/px" else f"thread_{k}_ms"
            t.add_row(group if j == 0 else "", k.replace("_", " "),
                      *(num(_extra(by[m], key)) if m in by else "-" for m in methods))
    return t


def tables(report: dict) -> list:
    out = []
    head = _head(report)
    S = report["suites"]
    if "normalization" in S:
        # the first call of each case is not shown: the unit check runs the kernels before the warm-up, so
        # it measures one warm call (first_call_s stays in the JSON)
        out.append(_grouped(
            "normalization: ns per pixel, median [min-max] of the rounds; speed-up vs phong-scalar and vs phong "
            "(paired per round)", head, ("batch, vectors", "method"),
            ("ns/px", "min-max", "vs phong-scalar", "vs phong"), S["normalization"]["cases"],
            lambda r: (f"{r['batch']} {r['vectors']}" + (" +shade" if r["shade"] else ""),),
            lambda r: (method_label(r["label"]) + ("" if r.get("valid", True)
                                                   else f" (!: |v|-1 = {r['unit_error']:.2g})"),
                       num(r["median"]), _range(r), _ratio(r, "phong-scalar"), _ratio(r, "phong"))))
        best = best_binary(S["normalization"]["cases"])
        if any(str(r.get("method", "")).startswith("binary:") for r in best):
            out.append(_grouped(
                "normalization, the paper's method at its best: the fastest binary of each layout measured "
                "(scalar: span by span; soa: vectorised across segments) against phong-scalar and phong", None,
                ("batch, vectors", "method"), ("ns/px", "vs phong-scalar", "vs phong"), best,
                lambda r: (f"{r['batch']} {r['vectors']}" + (" +shade" if r["shade"] else ""),),
                lambda r: (method_label(r["label"], keep=("layout",)), num(r["median"]),
                           _ratio(r, "phong-scalar"), _ratio(r, "phong"))))
    if "frame" in S:
        f = S["frame"]
        out.append(_grouped(
            f"frame: ms per frame, {f['threads']} threads, median [min-max]; speed-up vs phong-scalar and vs "
            f"phong", head, ("scene", "method"), ("ms", "min-max", "vs phong-scalar", "vs phong"), f["cases"],
            _scene, lambda r: (method_label(r["label"]), num(r["median"]), _range(r), _ratio(r, "phong-scalar"),
                               _ratio(r, "phong"))))
        out.append(_grouped(
            f"frame: the method's own time inside the frame (fill + normalise + light, thread ns per shaded "
            f"pixel, measured in the band kernel) and throughput, {f['threads']} threads", None,
            ("scene", "method"), ("method ns/px", "raster ns/px", "fps", "MPix/s", "Mtri/s"), f["cases"], _scene,
            lambda r: (method_label(r["label"]), num(_extra(r, "method_ns_per_px")),
                       num(_extra(r, "raster_ns_per_px")), num(r["fps"]),
                       num(r["mpix_per_s"]), num(r["triangles_per_s"] / 1e6))))
        if f.get("stages"):
            out.append(_stage_table(f))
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
        out.append(_grouped(
            "threads: ms per frame, median [min-max], and speed-up vs 1 thread", head, ("scene, method",),
            ("threads", "ms", "min-max", "fps", "speed-up"), S["threads"]["cases"],
            lambda r: (f"{r['scene']} {r['size']} {method_label(r['method'])}",),
            lambda r: (str(r["threads"]), num(r["median"]), _range(r), num(r["fps"]), _ratio(r, "t1"))))
    if "peer" in S:
        p = S["peer"]
        if p.get("skipped") and not p["cases"]:
            out.append(f"peer: skipped: {p['skipped']}")
        else:
            agree = {a["scene"]: a for a in p["agreement"]}
            sl = {r["group"]: r for r in p["cases"] if r.get("backend") == "shadelab"}
            gl = [dict(r, _sl=sl.get(r["group"])) for r in p["cases"] if r.get("backend") == "opengl"]
            out.append(_grouped(
                f"peer: OpenGL ({p['gl_renderer']}) against shadelab phong ({p['threads']} threads), each "
                f"shadelab frame against the GL frames with the same outputs (image: GL draws colour only into "
                f"the target named; image+normals: colour and normal RGBA32F): ms per frame, median", head,
                ("scene", "outputs", "GL target"), ("GL ms", "shadelab ms", "speed-up", "PSNR dB"), gl,
                lambda r: (f"{r['scene']} {r['size']}", r["label"].split(":")[0]),
                lambda r: (r["label"].split(": ", 1)[1].replace("opengl", "").strip() or "rgba32f+normal",
                           num(r["median"]), num(r["_sl"]["median"]) if r["_sl"] else "-",
                           _ratio(r["_sl"], r["label"]) if r["_sl"] else "-",
                           num(agree.get(r["scene"], {}).get("psnr_db")))))
    return out


#: A load average (1 minute) above this fraction of the cores, at the start or the end of the run, is a
#: busy machine: other work took turns on the cores the cases were timed on.
BUSY_LOAD = 0.5
#: A paired per-round ratio counts as contradicting itself when its rounds fall on both sides of 1 by more
#: than this (some rounds say "faster", others "slower" by 10 % or more).
DISAGREE = 0.10


def trust_warnings(report: dict) -> list[str]:
    """Why the figures of `report` may not hold, one line each (empty when nothing is wrong): the machine
    was busy (load average against the cores, at the start and the end), or the rounds of a comparison
    disagree (its paired ratio below 1 - DISAGREE in one round and above 1 + DISAGREE in another)."""
    out = []
    m = report.get("machine", {})
    cores = m.get("affinity_cores") or m.get("cores") or 1
    loads = [x[0] for x in (m.get("loadavg"), m.get("loadavg_end")) if x]
    if loads and max(loads) > BUSY_LOAD * cores:
        out.append(f"the machine was busy (load average {' then '.join(f'{x:.1f}' for x in loads)} on {cores} "
                   f"cores): other work shared the cores the cases were timed on, so the times and ratios "
                   f"may not hold; run it again on a quiet machine")
    split = []
    for suite, s in report.get("suites", {}).items():
        for r in s.get("cases", []):
            for base, x in (r.get("ratios") or {}).items():
                if base != r.get("label") and x and x["min"] < 1 - DISAGREE and x["max"] > 1 + DISAGREE:
                    split.append((x["max"] / max(x["min"], 1e-12), suite, r, base, x))
    if split:
        n = sum(b != r.get("label") for s in report.get("suites", {}).values() for r in s.get("cases", [])
                for b in (r.get("ratios") or {}))
        _, suite, r, base, x = max(split, key=lambda t: t[0])
        out.append(f"the rounds disagree: in {len(split)} of {n} comparisons some rounds say faster and others "
                   f"slower (the widest: {suite} {r['group']}, {r['label']} against {base}: "
                   f"{x['min']:.2f}x to {x['max']:.2f}x); give more --rounds or a quieter machine")
    return out
