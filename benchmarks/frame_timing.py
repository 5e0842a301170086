"""The in-frame stage timers checked against what they claim, in one run.

    python benchmarks/frame_timing.py [--scene teapot-fill] [--rounds 7] [--json benchmarks/results/frame_timing.json]

1. Their cost: frames of the scene with the timers on and off (`SoftwareBackend(timed=...)`), interleaved
   rounds, paired ratio (the target: timers cost at most 2 % of a frame).
2. Their meaning: phong-scalar / phong of the method's own time measured inside the frame
   (`FrameStats.method_ns_per_px`, fill + normalise + light) against the same ratio from the normalization
   suite's matching case (N+L+V +shade, short spans, in cache), in the same process (the target: within 15 %).
3. The frame's stages per method, thread ms per frame, as `shadelab bench --suite frame` shows them.
All on the default thread count unless --threads says otherwise.
"""
from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import sys
from pathlib import Path

from scenes import bench_scene


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="teapot-fill")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--frames", type=int, default=5, help="frames per sample")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)
    from shadelab.backends.software import SoftwareBackend
    from shadelab.bench.machine import machine_info
    from shadelab.bench.runner import Case, Group, measure_group, timed
    from shadelab.bench.spanbatch import SeededSpans
    from shadelab.bench.suites import BatchSpec, batch_lengths
    from shadelab.clock import STAGES
    from shadelab.mesh.order import draw_mesh
    from shadelab.spans.registry import parse_method

    bs = bench_scene(a.scene, "frame_timing")
    mesh = draw_mesh(bs.mesh)
    backends = {"timers on": SoftwareBackend(a.threads, timed=True, reuse_visibility=False),
                "timers off": SoftwareBackend(a.threads, timed=False, reuse_visibility=False)}
    state: dict = {}
    last: dict = {}

    def frame_case(label, backend, method):
        def run(reps):
            tot, own = 0.0, []
            for _ in range(reps * a.frames):
                f = state[label] = backend.render(bs.scene, method, mesh, out=state.get(label),
                                                  outputs=("color", "depth"))
                tot += f.stats.seconds.total
                if f.stats.method_ns_per_px is not None:
                    own.append(f.stats.method_ns_per_px)
            last[label] = f.stats
            return tot / a.frames, ({"method_ns_per_px": statistics.median(own)} if own else {})
        return Case(label, label, run, "ms/frame", 1e3)

    rng = random.Random(0)
    overhead = measure_group(Group("timers", bs.name, [frame_case(k, b, "phong") for k, b in backends.items()],
                                   ("timers off",)), a.rounds, rng)
    methods = ("phong", "phong-scalar", "gouraud", "flat")
    in_frame = measure_group(Group("in-frame", bs.name, [frame_case(m, backends["timers on"], m) for m in methods],
                                   ("phong",)), a.rounds, rng)
    stages = {m: {k: getattr(last[m].thread_seconds, k) * 1e3 for k in ("setup", *STAGES)} for m in methods}
    batch = SeededSpans("short_small", batch_lengths(BatchSpec("short_small", "short", 32768), 0), 3, seed=3)
    suite = measure_group(Group("suite", "short_small N+L+V +shade", [
        Case(m, m, timed(lambda m=m: batch.run(parse_method(m), True)), "ns/px", 1e9 / batch.pixels, 0.015)
        for m in ("phong", "phong-scalar")], ("phong",)), a.rounds, rng)

    def med(res, label, key=None):
        r = next(x for x in res if x["label"] == label)
        return r["median"] if key is None else r["extras"][key]["median"]

    on, off = med(overhead, "timers on"), med(overhead, "timers off")
    cost = next(x for x in overhead if x["label"] == "timers on")["ratios"]["timers off"]["median"]
    fr = med(in_frame, "phong-scalar", "method_ns_per_px") / med(in_frame, "phong", "method_ns_per_px")
    sr = med(suite, "phong-scalar") / med(suite, "phong")
    print(f"{bs.name} {bs.size}, threads={a.threads or 'all'}, {a.rounds} rounds, load average "
          f"{os.getloadavg()[0]:.2f} at the end")
    print(f"1. timers on {on:.2f} ms, off {off:.2f} ms a frame: on costs {(1 / cost - 1) * 100:+.1f} % "
          f"(paired per round)")
    print(f"2. phong-scalar / phong, method's own time: in frames {fr:.2f} "
          f"({med(in_frame, 'phong-scalar', 'method_ns_per_px'):.2f} / {med(in_frame, 'phong', 'method_ns_per_px'):.2f}"
          f" ns/px); normalization suite {sr:.2f} ({med(suite, 'phong-scalar'):.2f} / {med(suite, 'phong'):.2f} "
          f"ns/px); in-frame / suite = {fr / sr:.2f}")
    print("3. stages, thread ms per frame (last frame):")
    print("   " + " ".join(f"{k:>10s}" for k in ("method", "setup", *STAGES)))
    for m in methods:
        print("   " + f"{m:>10s} " + " ".join(f"{stages[m][k]:10.2f}" for k in ("setup", *STAGES)))
    if a.json:
        a.json.write_text(json.dumps({"machine": machine_info(), "scene": bs.name, "size": bs.size,
                                      "timers": overhead, "in_frame": in_frame, "suite": suite, "stages": stages,
                                      "timer_cost": 1 / cost - 1, "ratio_in_frame": fr, "ratio_suite": sr},
                                     indent=2, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
