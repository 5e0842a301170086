"""Warm frames of this checkout against another source tree (a commit checked out elsewhere), paired: the two
run in alternating processes, round after round, on the same bench scenes, so machine drift hits both.

    git worktree add --detach ../base 209cc81
    python benchmarks/frame_ab.py --base ../base/src                       # teapot-fill, armadillo, bunny
    python benchmarks/frame_ab.py --base ../base/src --scenes teapot-fill --methods phong --rounds 5 \
        --json benchmarks/results/frame_ab.json

Each process loads its tree's shadelab, renders every method once (compiled or loaded from its own kernel
cache: each tree has its own), then `--frames` frames per method into one reused frame, and reports per
method the median frame wall time and the median of the method's own in-frame time per shaded pixel
(fill + normalize + light, `FrameStats.method_ns_per_px`). Every frame draws everything: where the tree's
backend keeps the last visibility (`SoftwareBackend.visibility()`), it is dropped before each frame; the
frame that only shades again is reported apart ("reshade"). The ratio base / this is per round, then its
median: > 1 means this checkout is faster.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
CHILD = r"""
import json, sys, time
import numpy as np
sys.path.insert(0, sys.argv[1])
from shadelab.bench.suites import load_scenes
from shadelab.renderer import Renderer
names, methods, frames, threads = json.loads(sys.argv[2])
scenes, skipped = load_scenes(False, names=names)
out = {"skipped": skipped}
import inspect
whole = {"reuse_visibility": False} if "reuse_visibility" in inspect.signature(Renderer).parameters else {}
for bs in scenes:
    with Renderer(bs.scene, mesh=bs.mesh, threads=threads, **whole) as r:
        for m in methods:
            f = r.render(m)
            f = r.render(m, out=f)
            walls, method, reshade = [], [], []
            for _ in range(frames):
                t0 = time.perf_counter()
                r.render(m, out=f)
                walls.append(time.perf_counter() - t0)
                method.append(f.stats.method_ns_per_px)
                if whole:
                    r.backend.reuse_visibility = True
                    t0 = time.perf_counter()
                    r.render(m, out=f)
                    reshade.append(time.perf_counter() - t0)
                    r.backend.reuse_visibility = False
            out[f"{bs.name}/{m}"] = {"ms": 1e3 * float(np.median(walls)), "method_ns_px": float(np.median(method)),
                                     "reshade_ms": 1e3 * float(np.median(reshade)) if reshade else None}
print(json.dumps(out))
"""


def child(src: str, names, methods, frames: int, threads) -> dict:
    env = dict(os.environ)
    env.pop("SHADELAB_CACHE_DIR", None)  # each tree's own kernel cache folder (keyed by its sources)
    r = subprocess.run([sys.executable, "-c", CHILD, src, json.dumps([names, methods, frames, threads])],
                       capture_output=True, text=True, env=env)
    if r.returncode != 0:
        raise SystemExit(f"frame_ab: the child for {src} failed: {r.stderr[-3000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="the other tree's src folder")
    ap.add_argument("--this", default=str(HERE.parent / "src"), help="this tree's src folder (default: the checkout's)")
    ap.add_argument("--scenes", default="teapot-fill,armadillo,bunny")
    ap.add_argument("--methods", default="phong,gouraud,binary:k=2")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--frames", type=int, default=15)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    base = str(Path(a.base).resolve())
    this = str(Path(a.this).resolve())
    if not (Path(base) / "shadelab").is_dir():
        print(f"frame_ab: no shadelab package in {base}", file=sys.stderr)
        return 2
    names, methods = a.scenes.split(","), a.methods.split(",")
    load0 = os.getloadavg()
    runs = {"base": [], "this": []}
    for i in range(a.rounds):
        for which, src in (("base", base), ("this", this)) if i % 2 == 0 else (("this", this), ("base", base)):
            runs[which].append(child(src, names, methods, a.frames, a.threads))
    rows = []
    for key in runs["this"][0]:
        if key == "skipped":
            continue
        ratios = [b[key]["ms"] / t[key]["ms"] for b, t in zip(runs["base"], runs["this"])]
        mratios = [t[key]["method_ns_px"] / b[key]["method_ns_px"] for b, t in zip(runs["base"], runs["this"])
                   if b[key]["method_ns_px"] and t[key]["method_ns_px"]]
        rows.append({"case": key, "base_ms": statistics.median(b[key]["ms"] for b in runs["base"]),
                     "this_ms": statistics.median(t[key]["ms"] for t in runs["this"]),
                     "ratio_base_over_this": statistics.median(ratios),
                     "method_ns_px_this_over_base": statistics.median(mratios) if mratios else None,
                     "this_reshade_ms": statistics.median(t[key]["reshade_ms"] for t in runs["this"])
                     if runs["this"][0][key]["reshade_ms"] is not None else None})
    res = {"load_before": load0, "load_after": os.getloadavg(), "base": base.rsplit("/", 2)[-2],
           "rounds": a.rounds, "frames": a.frames, "threads": a.threads, "rows": rows}
    print(f"load {load0[0]:.1f} -> {res['load_after'][0]:.1f}; {a.rounds} alternating rounds of {a.frames} frames")
    print("| case | base ms | this ms | base/this (paired) | method ns/px this/base | this, shading only ms |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        m = r["method_ns_px_this_over_base"]
        rs = r["this_reshade_ms"]
        print(f"| {r['case']} | {r['base_ms']:.2f} | {r['this_ms']:.2f} | {r['ratio_base_over_this']:.3f} | "
              f"{'-' if m is None else f'{m:.3f}'} | {'-' if rs is None else f'{rs:.2f}'} |")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
