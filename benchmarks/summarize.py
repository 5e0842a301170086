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
    """The frame's stages by elimination: a view in which nothing is visible (vertex stage, clears,
    writes), flat (the raster work without per-pixel lighting) and phong, on every frame scene."""
    out = ["| scene | empty view ms | flat ms | phong ms | phong − empty view ms |", "|---|---|---|---|---|"]
    by = defaultdict(dict)
    for c in suite.get("stages", []):
        by[c["group"]][c["label"]] = c
    for g, m in by.items():
        e, f, p = (m[k]["median"] if k in m else float("nan") for k in ("empty view", "flat", "phong"))
        out.append(f"| {g} | {e:.2f} | {f:.2f} | {p:.2f} | {p - e:.2f} |")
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
    agree = {a["scene"]: a for a in suite.get("agreement", [])}
    by = defaultdict(dict)
    for c in suite["cases"]:
        by[(c["scene"], c["size"])][c["backend"]] = c
    out = [f"GL_RENDERER: {suite.get('gl_renderer')}; threads: {suite.get('threads')}", "",
           "| scene | OpenGL ms | shadelab phong ms | shadelab fps / GL fps | PSNR dB | max diff |",
           "|---|---|---|---|---|---|"]
    for (scene, size), m in by.items():
        gl, sl = m.get("opengl"), m.get("shadelab")
        a = agree.get(scene, {})
        out.append(f"| {scene} {size} | {gl['median']:.1f} | {sl['median']:.1f} | {sl['ratio']:.2f}× | "
                   f"{a.get('psnr_db', float('nan')):.1f} | {a.get('max_diff', '-')} |")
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
