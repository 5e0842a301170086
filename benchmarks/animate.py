"""The animation's speed and memory targets (issue 15): `python benchmarks/animate.py [--json FILE]`.

Speed: three methods x 72 frames of the default scene at 512x512, rendered, measured and encoded to MP4
(`shadelab.animate`, warm: a short animation first loads the kernels), against rendering the same 216
frames alone with one Renderer and `out=` buffers, in the same process, in alternating rounds; the
difference is what the animation adds (8-bit conversion, temporal error, tiling, piping to ffmpeg).
Beside wall time, CPU time (this process and its children, ffmpeg included): on a machine shared with
other work, wall time measures the neighbours too, and CPU time / cores bounds what a quiet machine needs.

Memory: peak RSS of a fresh process that animates N frames to MP4 without keeping them, for two N: a
peak that does not grow with N is what "bounded by a few frames" means (T x H x W x 3 of three methods
would grow by 2.25 MiB a frame).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

METHODS = ("gouraud", "phong", "binary:k=2")
FRAMES = 72
SIZE = 512


def cpu_seconds() -> float:
    """User + system CPU seconds of this process and of its children that have ended (ffmpeg)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def render_only(frames: int) -> dict:
    """Wall and CPU seconds to render the animation's frames (every method, every angle), nothing else."""
    import shadelab
    from shadelab.animation.motion import frame_angles, scene_at

    sc = shadelab.default_scene().with_image_size(SIZE, SIZE)
    t0, c0 = time.perf_counter(), cpu_seconds()
    with shadelab.Renderer(sc) as r:
        bufs: dict = {}
        for angle in frame_angles(frames, 360.0):
            sc_t = scene_at(sc, "light", float(angle))
            for m in METHODS:
                bufs[m] = r.render(m, scene=sc_t, out=bufs.get(m))
    return {"render_only_s": time.perf_counter() - t0, "render_only_cpu_s": cpu_seconds() - c0}


def animation(frames: int, out: Path) -> dict:
    import shadelab

    t0, c0 = time.perf_counter(), cpu_seconds()
    a = shadelab.animate(shadelab.default_scene().with_image_size(SIZE, SIZE), METHODS, frames=frames,
                         keep_frames=False, output=out, progress=False)
    return {"wall_s": time.perf_counter() - t0, "cpu_s": cpu_seconds() - c0, "render_s": a.seconds["render"],
            "file_bytes": out.stat().st_size}


def memory_probe(frames: int) -> None:
    """(In a child process) warm up, then animate `frames` frames; print the peak RSS before and after."""
    from shadelab.bench.machine import peak_rss_bytes

    with tempfile.TemporaryDirectory() as d:
        animation(2, Path(d) / "warm.mp4")
        base = peak_rss_bytes()
        animation(frames, Path(d) / "a.mp4")
        print(json.dumps({"frames": frames, "baseline_rss_bytes": base, "peak_rss_bytes": peak_rss_bytes()}))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--memory-probe", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.memory_probe:
        memory_probe(args.memory_probe)
        return 0
    from shadelab.bench.machine import machine_info

    rounds = []
    with tempfile.TemporaryDirectory() as d:
        animation(2, Path(d) / "warm.mp4")  # kernels compiled or loaded, ffmpeg started once
        for _ in range(args.rounds):
            rounds.append({**render_only(FRAMES), **animation(FRAMES, Path(d) / "a.mp4")})
    mem = [json.loads(subprocess.run([sys.executable, __file__, "--memory-probe", str(n)], capture_output=True,
                                     text=True, check=True).stdout) for n in (24, 144)]
    med = {k: statistics.median(r[k] for r in rounds)
           for k in ("wall_s", "cpu_s", "render_only_s", "render_only_cpu_s", "render_s")}
    report = {"machine": machine_info(), "methods": METHODS, "frames": FRAMES, "size": SIZE, "rounds": rounds,
              "median": med, "memory": mem}
    print(f"{len(METHODS)} methods x {FRAMES} frames at {SIZE}x{SIZE} to MP4, median of {args.rounds} rounds:")
    print(f"  animation (render + measure + tile + encode): {med['wall_s']:.2f} s wall, {med['cpu_s']:.2f} s CPU"
          f"  (its renderer calls: {med['render_s']:.2f} s wall)")
    print(f"  the same frames rendered alone:               {med['render_only_s']:.2f} s wall, "
          f"{med['render_only_cpu_s']:.2f} s CPU")
    print(f"  -> the animation adds {(med['cpu_s'] - med['render_only_cpu_s']) / FRAMES * 1e3:.1f} ms of CPU a frame"
          f" (load average at the end: {os.getloadavg()[0]:.1f})")
    for m in mem:
        grow = (m["peak_rss_bytes"] - m["baseline_rss_bytes"]) / 2**20
        print(f"  peak RSS animating {m['frames']:4d} frames: {m['peak_rss_bytes'] / 2**20:.0f} MiB "
              f"({grow:+.1f} MiB over the warmed-up process)")
    if args.json:
        args.json.write_text(json.dumps(report, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
