"""Markdown tables for benchmarks/README.md from a `shadelab bench --json` file.

    python benchmarks/summarize.py benchmarks/results/full.json > benchmarks/results/summary.md

Every figure printed here is read from the JSON of one run; nothing is typed in by hand.
"""
from __future__ import annotations

import json
import sys
from collections import defaultdict


def _x(case, ref):
    r = case.get("ratios", {}).get(ref)
    return f"{r['median']:.2f}×" if r else "-"


def normalization(suite):
    from shadelab.bench.report import best_binary  # the same pick as the bench's own "at its best" table

    rows = defaultdict(dict)
    groups = {}
    for c in suite["cases"]:
        key = (c["batch"], c["vectors"] + (" +shade" if c["shade"] else ""))
        rows[key][c["method"]] = c
        groups[key] = c["group"]
    fastest = {(r["group"], r["params"]["layout"]): r for r in best_binary(suite["cases"])
               if r["method"].startswith("binary:")}
    out = ["| batch | vectors | phong-scalar ns/px | phong ns/px (× scalar) | binary k=2 paper: extend, per-point "
           "(× scalar) | binary k=2 exact (× scalar) | best binary, scalar layout (× scalar) | best binary, "
           "soa layout (× scalar) | equal-angle k=0 (× scalar) | slerp (× scalar) |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for (batch, vec), m in rows.items():
        def cell(spec):
            c = m.get(spec)
            return f"{c['median']:.2f} ({_x(c, 'phong-scalar')})" if c else "-"

        def best(layout, group=groups[(batch, vec)]):
            b = fastest.get((group, layout))
            return f"{b['median']:.2f} ({_x(b, 'phong-scalar')}) `{b['method']}`" if b else "-"
        out.append(f"| {batch} | {vec} | {cell('phong-scalar')} | {cell('phong')} | "
                   f"{cell('binary:k=2,tail=extend,divisor=per-point,layout=scalar')} | "
                   f"{cell('binary:k=2,tail=exact,divisor=per-point,layout=scalar')} | {best('scalar')} | "
                   f"{best('soa')} | {cell('equal-angle:k=0')} | {cell('slerp')} |")
    return "\n".join(out)


def frame(suite):
    out = ["| scene | method | ms/frame | fps | MPix/s | Mtri/s | setup ms | raster+shade ms | × phong-scalar |",
           "|---|---|---|---|---|---|---|---|---|"]
    for c in suite["cases"]:
        ex = c.get("extras", {})
        out.append(f"| {c['group']} | {c['method']} | {c['median']:.1f} | {c['fps']:.1f} | {c['mpix_per_s']:.1f} | "
                   f"{c['triangles_per_s'] / 1e6:.2f} | {ex.get('setup_ms', {}).get('median', float('nan')):.1f} | "
                   f"{ex.get('raster_shade_ms', {}).get('median', float('nan')):.1f} | {_x(c, 'phong-scalar')} |")
    mem = suite.get("memory_armadillo")
    if mem:
        mib = 1 << 20
        out.append("")
        out.append(f"Memory, armadillo {mem['size']} {mem['method']} in a fresh process: peak RSS "
                   f"{mem['peak_rss_bytes'] / mib:.0f} MiB; mesh arrays {mem['mesh_array_bytes'] / mib:.1f} MiB + "
                   f"frame buffers {mem['frame_buffer_bytes'] / mib:.1f} MiB; peak / (mesh + frame) = "
                   f"{mem['ratio']:.1f}; before the mesh is loaded the process already holds "
                   f"{mem['baseline_rss_bytes'] / mib:.0f} MiB (interpreter, numpy, numba, LLVM), above that "
                   f"baseline the ratio is {mem['ratio_above_baseline']:.1f}.")
    return "\n".join(out)


def stages(suite):
    """The frame's stages measured where they run (the band kernel's cycle counter, thread ms per frame; setup
    is the wall time of the vertex stage, triangle setup and binning), per scene and method."""
    keys = ("setup", "visibility", "span_setup", "fill", "normalize", "light", "write")
    out = ["| scene | method | " + " | ".join(keys) + " | method ns/px | raster ns/px |",
           "|---|---|" + "---|" * (len(keys) + 2)]
    for c in suite.get("stages", []):
        ex = c.get("extras", {})
        cells = " | ".join(f"{ex.get(f'thread_{k}_ms', {}).get('median', float('nan')):.2f}" for k in keys)
        out.append(f"| {c['group']} | {c['label']} | {cells} | "
                   f"{ex.get('method_ns_per_px', {}).get('median', float('nan')):.2f} | "
                   f"{ex.get('raster_ns_per_px', {}).get('median', float('nan')):.2f} |")
    return "\n".join(out)


def threads(suite):
    by = defaultdict(dict)
    for c in suite["cases"]:
        by[c["group"]][c["threads"]] = c
    counts = sorted({c["threads"] for c in suite["cases"]})
    head = " | ".join(f"{n} thr ms" for n in counts)
    out = [f"| scene, method | {head} | speed-up at {counts[-1]} |", "|---|" + "---|" * (len(counts) + 1)]
    for g, m in by.items():
        cells = " | ".join(f"{m[n]['median']:.1f}" if n in m else "-" for n in counts)
        out.append(f"| {g} | {cells} | {m[counts[-1]]['ratio']:.2f}× |")
    return "\n".join(out)


def peer(suite):
    """Each shadelab frame against the OpenGL frames with the same outputs (the image alone: GL colour-only
    into RGBA8 and RGBA32F; image + normals: GL colour + normal RGBA32F), speed-ups paired per round."""
    agree = {a["scene"]: a for a in suite.get("agreement", [])}
    out = [f"GL_RENDERER: {suite.get('gl_renderer')}; threads: {suite.get('threads')}", "",
           "| scene | outputs | OpenGL frame | OpenGL ms | shadelab ms | shadelab speed-up | PSNR dB |",
           "|---|---|---|---|---|---|---|"]
    for c in suite["cases"]:
        if c.get("backend") != "shadelab":
            continue
        part = c["label"].split(":")[0]
        a = agree.get(c["scene"], {})
        for gl_label, r in c["ratios"].items():
            gl = next(d for d in suite["cases"] if d["group"] == c["group"] and d["label"] == gl_label)
            out.append(f"| {c['scene']} {c['size']} | {part} | {gl.get('targets', gl_label)} | {gl['median']:.1f} | "
                       f"{c['median']:.1f} | {r['median']:.2f}× | {a.get('psnr_db', float('nan')):.1f} |")
    return "\n".join(out)


def main(path):
    d = json.load(open(path))
    m = d["machine"]
    print(f"Run: {m['date']}, {m['cpu_model']} ({m.get('llvm_cpu')}), {m['cores']} cores, numba "
          f"{m['numba_version']} ({m['threading_layer']} threading), numpy {m['numpy_version']}, "
          f"load average at start {m['loadavg'][0]:.2f}; {d['config'].get('rounds')} rounds.\n")
    for name, fn in (("normalization", normalization), ("frame", frame), ("frame stages", stages),
                     ("threads", threads), ("peer", peer)):
        suite = d["suites"].get(name.split()[0])
        if suite is not None:
            print(f"### {name}\n")
            print(fn(suite))
            print()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "benchmarks/results/full.json")
