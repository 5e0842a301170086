"""How fast llvmpipe draws the pixel-bound teapot into each render-target configuration, in one run.

    python benchmarks/gl_targets.py [--rounds 9] [--threads 2] [--json benchmarks/results/gl_targets.json]

The peer suite compares shadelab's image with OpenGL drawing colour only, in whichever colour format
llvmpipe draws faster; this is the measurement behind that choice (`backends.opengl.renderer.COLOR_ONLY_DTYPE`).
Configurations, each with a 32-bit float depth buffer, cleared and drawn with glFinish, upload and readback
excluded: RGBA8 colour; RGBA32F colour; RGBA32F colour + RGBA32F normal (what `shadelab compare` reads).
Rounds are interleaved in a shuffled order; medians and ratios paired per round (`shadelab.bench.runner`).
"""
from __future__ import annotations

import argparse
import json
import os
import random
import sys
from pathlib import Path

from scenes import bench_scene


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--scene", default="teapot-fill")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    os.environ.setdefault("LP_NUM_THREADS", str(a.threads))
    from shadelab.backends.opengl import GLRenderer, available
    from shadelab.bench.machine import machine_info
    from shadelab.bench.runner import Case, Group, measure_group

    ok, why = available()
    if not ok:
        print(f"gl_targets: OpenGL unavailable: {why}", file=sys.stderr)
        return 2
    bs = bench_scene(a.scene, "gl_targets")
    g = GLRenderer(bs.mesh, threads=a.threads)
    configs = (("rgba8", True, "f1"), ("rgba32f", True, "f4"), ("rgba32f+normal", False, "f4"))

    def case(label, color_only, dtype):
        return Case(label, label, lambda reps: float(sum(g.time_frames(bs.scene, "phong", reps, color_only=color_only,
                                                                       color_dtype=dtype))), "ms/frame", 1e3)

    res = measure_group(Group("gl_targets", f"{bs.name} {bs.size}", [case(*c) for c in configs], ("rgba8",)),
                        a.rounds, random.Random(0))
    g.release()
    print(f"{bs.name} {bs.size}, {g.device}, LP_NUM_THREADS={os.environ['LP_NUM_THREADS']}, {a.rounds} rounds, "
          f"load average {os.getloadavg()[0]:.2f} at the end")
    for r in res:
        print(f"  {r['label']:16s} {r['median']:7.2f} ms [{r['min']:.2f}-{r['max']:.2f}]  "
              f"rgba8 / this: {r['ratio']:.2f}")
    if a.json:
        a.json.write_text(json.dumps({"machine": machine_info(), "scene": bs.name, "size": bs.size,
                                      "device": g.device, "cases": res}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
