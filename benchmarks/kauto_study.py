"""binary:k=auto where the paper's method should shine: resolution from 256x256 up, on the bunny, the
armadillo and teapot-fill (`shadelab.bench.suites.MESH_SCENES`, framed square).

Per mesh and size, one frame of each method through one `Renderer` (one thread):
- phong (the reference), binary:k=auto (tail=exact, the default budget) and the fixed k = 1..8 (tail=exact):
  the largest normal-angle error and 8-bit error of each frame against phong (`shadelab.compare`);
- the spans the frame hands its method, recorded (`kauto_record.py`): on them the histogram of the k that
  k=auto chooses, the normalisations (segment ends normalised) per pixel, and the method's own time per
  pixel by the normalization suite's timing (`shadelab.bench.suites.time_span_methods`: the compiled batch loop
  the band kernel runs, N, L and V, no lighting, medians of interleaved rounds) on those very spans,
  against phong-scalar, phong and the fastest fixed k whose largest error is no larger than k=auto's.

    python benchmarks/kauto_study.py [--sizes 256,512,1024,2048,4096] [--meshes bunny,armadillo,teapot-fill]
                                     [-o benchmarks/results/kauto_study]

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
from shadelab.bench.suites import time_span_methods  # noqa: E402
from shadelab.paths import meshes_dir  # noqa: E402
from shadelab.renderer import Renderer  # noqa: E402
from shadelab.scene import Scene  # noqa: E402
from shadelab.spans.bound import chosen_k, segment_ends  # noqa: E402

AUTO = "binary:k=auto,tail=exact"
FIXED = [f"binary:k={k},tail=exact" for k in range(1, 9)]


def three_vectors(A0, DA):
    """N, the first point light's L and V (the last vector) of the recorded planes: the suite times 1 or 3."""
    C = A0.shape[1]
    cols = list(range(9)) if C == 9 else [0, 1, 2, 3, 4, 5, C - 3, C - 2, C - 1]
    return np.ascontiguousarray(A0[:, cols]), np.ascontiguousarray(DA[:, cols])


def one(name, mesh, path, size, rounds):
    ms = dataclasses.replace(mesh_scene(name), width=size, height=size)
    sc = Scene.from_dict(ms.scene_dict(path, mesh.bounds()))
    out = {"mesh": name, "size": size}
    with Renderer(sc, mesh=mesh, threads=1) as r:
        ref = r.render("phong")
        frame, ns, A0, DA = record(r)
        out["pixels_shaded"] = int(ref.mask.sum())
        err = {}
        for spec in [AUTO] + FIXED:
            c = shadelab.compare(r.render(spec), ref)
            err[spec] = {"angle_max_deg": c["angle_max_deg"], "level_max": c["level_max"]}
    out["errors"] = err
    a0, da = three_vectors(A0, DA)
    out["spans"], out["span_pixels"], out["planes_recorded"] = int(len(ns)), int(ns.sum()), int(A0.shape[1])
    ks = chosen_k(AUTO, ns, a0, da, 3)
    out["k_histogram"] = {int(k): int(v) for k, v in zip(*np.unique(ks, return_counts=True))}
    px = float(ns.sum())
    out["normalisations_per_px"] = {AUTO: segment_ends(ns, ks, True) / px, "phong": 1.0, "phong-scalar": 1.0}
    for k, spec in enumerate(FIXED, 1):
        out["normalisations_per_px"][spec] = segment_ends(ns, np.full(len(ns), k), True) / px
    worst = err[AUTO]["angle_max_deg"]
    equal = [s for s in FIXED if err[s]["angle_max_deg"] <= worst]
    out["fixed_at_equal_error"] = equal
    specs = ["phong-scalar", "phong", AUTO] + equal
    tm = time_span_methods(specs, ns, nvec=3, shade=False, rounds=rounds, inputs=(a0, da))
    out["ns_per_px"] = {s: tm[s]["ns_per_px"] for s in specs}
    out["best_fixed"] = min(equal, key=lambda s: tm[s]["ns_per_px"]) if equal else None
    return out


def _k(spec):
    return spec.split("k=")[1].split(",")[0]


def table(rows) -> list[str]:
    lines = []
    for name in dict.fromkeys(r["mesh"] for r in rows):
        lines += [f"### {name}", "",
                  "| size | shaded px | spans (mean px) | k chosen: % of spans | k=auto max error: ° / levels | "
                  "best fixed k at equal error (its error °) | normalisations/px: auto / best fixed | "
                  "ns/px: auto / best fixed / phong-scalar / phong |", "|---|---|---|---|---|---|---|---|"]
        for r in (r for r in rows if r["mesh"] == name):
            tot = sum(r["k_histogram"].values())
            hist = ", ".join(f"k={k}: {100 * v / tot:.0f}" for k, v in r["k_histogram"].items())
            b, e, t, nm = r["best_fixed"], r["errors"][AUTO], r["ns_per_px"], r["normalisations_per_px"]
            best = f"k={_k(b)} ({r['errors'][b]['angle_max_deg']:.3f})" if b else "none"
            lines.append(" | ".join([
                f"| {r['size']}", str(r["pixels_shaded"]), f"{r['spans']} ({r['span_pixels'] / r['spans']:.1f})",
                hist, f"{e['angle_max_deg']:.3f} / {e['level_max']}", best,
                f"{nm[AUTO]:.3f} / " + (f"{nm[b]:.3f}" if b else "-"),
                f"{t[AUTO]:.2f} / " + (f"{t[b]:.2f}" if b else "-") + f" / {t['phong-scalar']:.2f} / {t['phong']:.2f} |"]))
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
    for name in a.meshes.split(","):
        path = meshes_dir() / mesh_scene(name).rel
        mesh = load_mesh_file(path, "auto")
        for size in (int(s) for s in a.sizes.split(",")):
            t = time.time()
            rows.append(one(name, mesh, path, size, a.rounds))
            print(f"{name} {size}: {time.time() - t:.0f} s, load {os.getloadavg()[0]:.1f}", flush=True)
            print("\n".join(table(rows[-1:])[2:]), flush=True)
    import llvmlite.binding as llvm

    meta = {"cpu": llvm.get_host_cpu_name(), "machine": platform.machine(), "cores": os.cpu_count(),
            "loadavg_end": os.getloadavg(), "seconds": time.time() - t0, "auto": AUTO,
            "command": "python benchmarks/kauto_study.py " + " ".join(sys.argv[1:])}
    Path(a.out + ".json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    head = [f"# binary:k=auto against resolution ({meta['command']})", "",
            f"CPU {meta['cpu']}, {meta['cores']} cores shared with other jobs, load average at the end "
            f"{meta['loadavg_end'][0]:.1f}; {meta['seconds']:.0f} s. Errors are the frames' (all vectors) "
            "against phong; spans, k, normalisations and times are of the spans the frame handed its method, "
            "N, L and V (the first point light), no lighting. 'best fixed k': the fastest fixed k "
            "(tail=exact) whose largest error is <= k=auto's.", ""]
    Path(a.out + ".md").write_text("\n".join(head + table(rows)) + "\n")


if __name__ == "__main__":
    main()
