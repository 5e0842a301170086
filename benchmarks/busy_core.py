"""Frame time with one core held by another process, against the quiet machine, in one run.

    python benchmarks/busy_core.py [--scene teapot-fill] [--frames 15] [--json benchmarks/results/busy_core.json]

Users render beside a browser, an editor or a notebook kernel. This measures the pixel-bound teapot
(1600x1200, two point lights) through one `Renderer` (buffers reused, image only, as `render --repeat`
draws it) with the default thread count and with one thread, first on the quiet machine, then with a busy
loop pinned to the last core (a separate process, `os.sched_setaffinity`), and reports the medians, the
busy/quiet ratio and default/one-thread ratio. The issue's targets: busy <= 1.6x quiet, and the default
never slower than one thread. The method's own time (FrameStats.method_ns_per_px) is reported beside.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

from scenes import bench_scene

SPIN = "import os, sys\nos.sched_setaffinity(0, {int(sys.argv[1])})\nwhile True:\n    pass\n"


def frames(r, n: int):
    """(median ms, median method ns/px) of n frames, the first two left out."""
    f, ms, own = None, [], []
    for _ in range(n):
        f = r.render("phong", out=f, outputs=("color", "depth"))
        ms.append(f.stats.seconds.total * 1e3)
        own.append(f.stats.method_ns_per_px)
    known = [x for x in own[2:] if x is not None]
    return statistics.median(ms[2:]), statistics.median(known) if known else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="teapot-fill")
    ap.add_argument("--frames", type=int, default=15)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    from shadelab.bench.machine import machine_info
    from shadelab.renderer import Renderer

    bs = bench_scene(a.scene, "busy_core")
    ncpu = os.cpu_count() or 1
    rend = {t: Renderer(bs.scene, mesh=bs.mesh, threads=t, reuse_visibility=False) for t in (None, 1)}
    for r in rend.values():
        frames(r, 3)  # compile or load the kernels, first touch
    res = {("quiet", t): [] for t in rend} | {("busy", t): [] for t in rend}
    for _ in range(a.rounds):
        for t, r in rend.items():
            res[("quiet", t)].append(frames(r, a.frames))
        spin = subprocess.Popen([sys.executable, "-c", SPIN, str(ncpu - 1)])
        try:
            time.sleep(0.3)
            for t, r in rend.items():
                res[("busy", t)].append(frames(r, a.frames))
        finally:
            spin.kill()
            spin.wait()
        time.sleep(0.3)
    med = {k: statistics.median(v[0] for v in vals) for k, vals in res.items()}
    own = {k: statistics.median(v[1] for v in vals if v[1] is not None) for k, vals in res.items()}
    label = {None: f"default ({ncpu} threads)", 1: "1 thread"}
    print(f"{bs.name} {bs.size} phong, {a.rounds} rounds x {a.frames} frames, busy loop on core {ncpu - 1}")
    for cond in ("quiet", "busy"):
        for t in rend:
            print(f"  {cond:5s} {label[t]:20s} {med[(cond, t)]:7.2f} ms  (method {own[(cond, t)]:.2f} ns/px)")
    out = {"busy/quiet default": med[("busy", None)] / med[("quiet", None)],
           "busy/quiet 1 thread": med[("busy", 1)] / med[("quiet", 1)],
           "quiet default/1 thread": med[("quiet", None)] / med[("quiet", 1)],
           "busy default/1 thread": med[("busy", None)] / med[("busy", 1)]}
    for k, v in out.items():
        print(f"  {k}: {v:.2f}")
    if a.json:
        a.json.write_text(json.dumps({"machine": machine_info(), "scene": bs.name, "size": bs.size,
                                      "median_ms": {f"{c} {label[t]}": v for (c, t), v in med.items()},
                                      "method_ns_per_px": {f"{c} {label[t]}": v for (c, t), v in own.items()},
                                      "ratios": out, "rounds": {f"{c} {label[t]}": v for (c, t), v in res.items()}},
                                     indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
