"""binary:k=auto where the paper's method should shine: resolution from 256x256 up, on the bunny, the
armadillo and teapot-fill (`shadelab.bench.suites.MESH_SCENES`, framed square), inside frames, at equal error.

Per mesh and size, through one `Renderer` (one thread):
- phong (the reference) and every method below, one frame each: the largest normal-angle error and 8-bit
  error against phong (`shadelab.compare`);
- the method's own thread time inside the frame (`FrameStats.method_ns_per_px`: fill, normalisation and
  lighting per shaded pixel, `shadelab.clock`), the median over `--rounds` frames of each method, the
  methods interleaved: phong-scalar, phong (vectorised), binary:k=auto (tail=exact, the default budget B),
  the fixed k = 1..8 (tail=exact) and equal-angle:k=auto;
- the spans the frame hands its method, recorded (`kauto_record.py`): on them the histogram of the k that
  k=auto chooses and the normalisations (segment ends normalised, per vector) per shaded pixel.
At each size the 'best fixed' configuration is the fastest fixed k whose largest error is <= B, or
phong-scalar (k = 0: every pixel normalised) when none is; k=auto is set beside it.

    python benchmarks/kauto_study.py [--sizes 256,512,1024,2048,4096] [--meshes bunny,armadillo,teapot-fill]
                                     [--rounds 3] [-o benchmarks/results/kauto_study]

Writes OUT.json (every figure) and OUT.md (the tables). The timings are of this machine at the time:
the file records the CPU and the load average.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import shadelab  # noqa: E402
from kauto_record import record  # noqa: E402
from shadelab.bench.suites import mesh_scene  # noqa: E402
from shadelab.mesh import load_mesh_file  # noqa: E402
from shadelab.paths import meshes_dir  # noqa: E402
from shadelab.renderer import Renderer  # noqa: E402
from shadelab.scene import Scene  # noqa: E402
from shadelab.spans.bound import chosen_k, segment_ends  # noqa: E402
from shadelab.spans.budget import DEFAULT_BUDGET  # noqa: E402

AUTO = "binary:k=auto,tail=exact"
FIXED = [f"binary:k={k},tail=exact" for k in range(1, 9)]
EQUAL_ANGLE = "equal-angle:k=auto"
TIMED = ["phong-scalar", "phong", AUTO, EQUAL_ANGLE] + FIXED


def one(name, mesh, path, size, rounds):
    ms = dataclasses.replace(mesh_scene(name), width=size, height=size)
    sc = Scene.from_dict(ms.scene_dict(path, mesh.bounds()))
    out = {"mesh": name, "size": size, "budget_deg": DEFAULT_BUDGET}
    with Renderer(sc, mesh=mesh, threads=1) as r:
        ref = r.render("phong")
        frame, ns, A0, DA = record(r)
        shaded = int(ref.mask.sum())
        out["pixels_shaded"] = shaded
        err, times, frames = {}, {s: [] for s in TIMED}, {}
        for i in range(rounds):  # the methods interleaved, each frame into its own buffers
            for spec in TIMED:
                f = frames[spec] = r.render(spec, out=frames.get(spec))
                times[spec].append(f.stats.method_ns_per_px)
                if i == 0:
                    c = shadelab.compare(f, ref)
                    err[spec] = {"angle_max_deg": c["angle_max_deg"], "level_max": c["level_max"]}
    out["errors"] = err
    out["ns_per_px_rounds"] = times
    out["ns_per_px"] = {s: float(np.median(v)) for s, v in times.items()}
    out["spans"], out["span_pixels"], out["planes_recorded"] = int(len(ns)), int(ns.sum()), int(A0.shape[1])
    nvec = A0.shape[1] // 3  # the frame's vectors: k=auto's bound takes them all
    ks = chosen_k(AUTO, ns, A0, DA, nvec)
    out["k_histogram"] = {int(k): int(v) for k, v in zip(*np.unique(ks, return_counts=True))}
    kea = chosen_k(EQUAL_ANGLE, ns, A0, DA, nvec)
    out["k_histogram_equal_angle"] = {int(k): int(v) for k, v in zip(*np.unique(kea, return_counts=True))}
    nm = {AUTO: segment_ends(ns, ks, True) / shaded, "phong": 1.0, "phong-scalar": 1.0}
    for k, spec in enumerate(FIXED, 1):
        nm[spec] = segment_ends(ns, np.full(len(ns), k), True) / shaded
    nm[EQUAL_ANGLE] = float(np.mean([period_ends(ns, kea[:, j]) for j in range(nvec)])) / shaded
    out["normalisations_per_px"] = nm
    within = [s for s in FIXED if err[s]["angle_max_deg"] <= DEFAULT_BUDGET]
    out["fixed_within_budget"] = within
    out["best_fixed"] = min(within, key=lambda s: out["ns_per_px"][s]) if within else "phong-scalar"
    return out


def period_ends(ns, ks) -> int:
    """Re-anchored (normalised) ends of equal-angle over spans of ns pixels at periods 2^ks."""
    last = np.maximum(np.asarray(ns) - 1, 0)
    S = np.left_shift(1, np.asarray(ks))
    return int(np.sum(1 + -(-last // S)))


def _k(spec):
    return spec.split("k=")[1].split(",")[0] if "k=" in spec else "0 (phong-scalar)"


def table(rows) -> list[str]:
    lines = []
    for name in dict.fromkeys(r["mesh"] for r in rows):
        lines += [f"### {name}", "",
                  "| size | shaded px | spans (mean px) | k chosen: % of spans | best fixed k within B | "
                  "normalisations/px: auto / best fixed | method ns/px: auto / best fixed / phong-scalar / phong | "
                  "largest error °: auto / best fixed | equal-angle:k=auto: ns/px, normalisations/px, error ° |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in (r for r in rows if r["mesh"] == name):
            tot = sum(r["k_histogram"].values())
            hist = ", ".join(f"k={k}: {100 * v / tot:.0f}" for k, v in r["k_histogram"].items())
            b, e, t, nm = r["best_fixed"], r["errors"], r["ns_per_px"], r["normalisations_per_px"]
            lines.append(" | ".join([
                f"| {r['size']}", str(r["pixels_shaded"]), f"{r['spans']} ({r['span_pixels'] / r['spans']:.1f})",
                hist, _k(b), f"{nm[AUTO]:.3f} / {nm[b]:.3f}",
                f"{t[AUTO]:.2f} / {t[b]:.2f} / {t['phong-scalar']:.2f} / {t['phong']:.2f}",
                f"{e[AUTO]['angle_max_deg']:.3f} / {e[b]['angle_max_deg']:.3f}",
                f"{t[EQUAL_ANGLE]:.2f}, {nm[EQUAL_ANGLE]:.3f}, {e[EQUAL_ANGLE]['angle_max_deg']:.3f} |"]))
        lines.append("")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="256,512,1024,2048,4096")
    ap.add_argument("--meshes", default="bunny,armadillo,teapot-fill")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("-o", "--out", default=str(Path(__file__).parent / "results" / "kauto_study"))
    a = ap.parse_args()
    rows = []
    t0 = time.time()
    load0 = os.getloadavg()[0]
    for name in a.meshes.split(","):
        path = meshes_dir() / mesh_scene(name).rel
        mesh = load_mesh_file(path, "auto")
        for size in (int(s) for s in a.sizes.split(",")):
            t = time.time()
            rows.append(one(name, mesh, path, size, a.rounds))
            print(f"{name} {size}: {time.time() - t:.0f} s, load {os.getloadavg()[0]:.1f}", flush=True)
            Path(a.out + ".partial.json").write_text(json.dumps(rows, indent=1))
            print("\n".join(table(rows[-1:])[2:]), flush=True)
    import llvmlite.binding as llvm

    meta = {"cpu": llvm.get_host_cpu_name(), "machine": platform.machine(), "cores": os.cpu_count(),
            "loadavg_start": load0, "loadavg_end": os.getloadavg(), "seconds": time.time() - t0, "auto": AUTO,
            "command": "python benchmarks/kauto_study.py " + " ".join(sys.argv[1:])}
    Path(a.out + ".json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    head = [f"# binary:k=auto against resolution ({meta['command']})", "",
            f"CPU {meta['cpu']}, {meta['cores']} cores shared with other jobs, load average at the end "
            f"{meta['loadavg_end'][0]:.1f}; {meta['seconds']:.0f} s. Errors are the frames' (all vectors) "
            f"against phong; method ns/px is the method's own thread time in the frame (fill, normalisation, "
            f"lighting) per shaded pixel, the median of the rounds; normalisations are per vector per shaded pixel "
            f"(the frame's vectors). 'best fixed k': the fastest fixed k (tail=exact) whose largest error is <= "
            f"B = {DEFAULT_BUDGET}°, phong-scalar (k = 0) where none is. Load average at the start "
            f"{meta['loadavg_start']:.1f}.", ""]
    Path(a.out + ".md").write_text("\n".join(head + table(rows)) + "\n")
    Path(a.out + ".partial.json").unlink(missing_ok=True)


if __name__ == "__main__":
    main()
